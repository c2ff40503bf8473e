"""NetCDF and zarr: millvib's own result files, and other files with one series picked.

- A ``millvib simulate`` file gives ``a2`` (or ``--column``) over its steady window, with its
  speed, bearing and mill. Its size is checked before it is loaded and verified.
- A ``millvib runup`` file holds a speed that varies: it is refused as a steady recording and
  read as a run-up with ``--speed-column speed_rpm``.
- Any other NetCDF (NetCDF-4/HDF5, or NetCDF-3 classic through scipy) or zarr store is not
  millvib's: ``--column NAME`` picks a 1-D variable; its sampling rate comes from its
  coordinate when that is a time in s or ms, else from ``--fs``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from millvib.diagnosis.readers.core import (
    Recording,
    check_count,
    check_file,
    check_fs_agrees,
    fs_from_time,
)
from millvib.errors import MillvibError, ParameterError

RESULT_SUFFIXES = (".nc", ".zarr")
_UNIT_QUANTITY = {"m/s^2": "acceleration", "m/s": "velocity", "m": "displacement"}
_HDF5 = b"\x89HDF\r\n\x1a\n"
_TIME_UNITS = {"s": 1.0, "second": 1.0, "seconds": 1.0, "sec": 1.0, "ms": 1e-3,
               "millisecond": 1e-3, "milliseconds": 1e-3}
#: Value of the ``millvib_kind`` attribute of a ``millvib runup`` file.
RUNUP_KIND = "runup"


def _open_lazily(p: Path) -> tuple[Any, str] | None:
    """The Dataset opened without loading (and the engine), or None when it cannot be
    opened (a damaged millvib file is then named by :func:`millvib.io.read_dataset`)."""
    import xarray as xr

    if p.suffix.lower() == ".zarr":
        if not p.is_dir():
            return None
        try:
            return xr.open_zarr(p, consolidated=False), "zarr"
        except Exception:  # not a store: read_dataset names it
            return None
    if p.is_dir():
        return None
    check_file(p)
    with p.open("rb") as fh:
        head = fh.read(1032)
    if not head:
        raise MillvibError(f"{p}: empty file; allowed: a NetCDF file")
    if head[:3] == b"CDF":
        if head[3:4] == b"\x05":
            raise MillvibError(f"{p}: a NetCDF-3 file in the 64-bit data format (CDF-5), which "
                               "millvib cannot read; convert it to NetCDF-4 (nccopy -k nc4 "
                               "IN OUT)")
        try:
            return xr.open_dataset(p, engine="scipy"), "netcdf3"
        except Exception as exc:  # a damaged classic file
            first = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
            raise MillvibError(f"{p}: a NetCDF-3 (classic) file that cannot be read "
                               f"({first})") from None
    if not any(head[k:k + 8] == _HDF5 for k in (0, 512, 1024)):
        raise MillvibError(f"{p}: not a NetCDF file (neither the NetCDF-3 nor the "
                           "NetCDF-4/HDF5 signature at its start)")
    try:
        return xr.open_dataset(p, engine="h5netcdf"), "netcdf4"
    except Exception:  # damaged: read_dataset names it
        return None


def _is_millvib(attrs: Any) -> bool:
    return attrs.get("millvib_file") == "millvib result file" or \
        "millvib_schema_version" in attrs


def _series_listing(ds: Any) -> str:
    items = [f"{name} ({', '.join(str(d) for d in ds[name].dims)}: "
             f"{'x'.join(str(s) for s in ds[name].shape)})"
             for name in ds.variables if ds[name].ndim == 1 and ds[name].dtype.kind in "iuf"]
    return ", ".join(items) or "none"


def read_result(path: Path, column: str | None, fs_hz: float | None, skip: tuple[str, ...],
                max_samples: int, names: dict[str, str]) -> Recording:
    """A result file of millvib, or one series of another NetCDF/zarr file."""
    from millvib.io import read_dataset

    col_flag = names.get("column", "column")
    opened = _open_lazily(path)
    if opened is None:
        read_dataset(path)  # raises, naming what is wrong with the file
        raise MillvibError(f"{path}: cannot be opened")  # pragma: no cover
    ds, engine = opened
    try:
        attrs = dict(ds.attrs)
        if not _is_millvib(attrs):
            return _read_foreign(path, ds, engine, column, fs_hz, max_samples, names)
        kind = attrs.get("millvib_kind")
        if kind == RUNUP_KIND and not skip:
            profile = np.asarray(attrs.get("profile_speed_rpm", [np.nan]), dtype=float)
            raise MillvibError(
                f"{path}: a run-up ('millvib runup --out'; speed {np.nanmin(profile):.0f}-"
                f"{np.nanmax(profile):.0f} r/min), not a steady run; analyse it as a run-up "
                f"with --speed-column speed_rpm (its speed at every sample)")
        if "time" in ds.sizes:
            check_count(int(ds.sizes["time"]), max_samples, str(path),
                        names.get("max_samples", "max_samples"))
    finally:
        ds.close()
    ds = read_dataset(path)
    try:
        if "time" not in ds.dims:
            raise MillvibError(f"{path}: holds no time series (a sweep or an analysis?); "
                               f"allowed: a file written by 'millvib simulate --out'")
        name = "a2" if column is None else column
        series = [str(v) for v in ds.data_vars if ds[v].dims == ("time",) and v not in skip]
        if name not in series:
            raise ParameterError(f"{col_flag} = {name!r}: no such time series in {path}; "
                                 f"allowed: {', '.join(series)}", "column")
        t = np.asarray(ds["time"].values, dtype=float)
        fs = fs_from_time(t, f"{path}, time coordinate")
        start = 0.0 if kind == RUNUP_KIND else float(ds.attrs.get("settle_s", 0.0))
        keep = t >= start - 0.5 / fs
        x = np.asarray(ds[name].values, dtype=float)[keep]
        quantity = _UNIT_QUANTITY.get(str(ds[name].attrs.get("units", "")))
        params = json.loads(ds.attrs["parameters_json"]) if "parameters_json" in ds.attrs \
            else None
        speed = float(ds.attrs["operation.speed_rpm"]) if "operation.speed_rpm" in ds.attrs \
            and kind != RUNUP_KIND else None
        band = float(ds.attrs["bandwidth_hz"]) if "bandwidth_hz" in ds.attrs else None
    finally:
        ds.close()
    notes = (f"steady window from {start:.4g} s (the settling part of the run is left out)",) \
        if start > 0 else ()
    fs_flag = names.get("fs", "fs")
    check_fs_agrees(fs_hz, fs, fs_flag, f"the time coordinate of {path}")
    return Recording(x, fs, f"{path}, variable {name!r}", name, f"time coordinate of {path}",
                     quantity=quantity, speed_rpm=speed, parameters=params, start_s=start,
                     notes=notes, bandwidth_hz=band)


def _read_foreign(path: Path, ds: Any, engine: str, column: str | None, fs_hz: float | None,
                  max_samples: int, names: dict[str, str]) -> Recording:
    col_flag, fs_flag = names.get("column", "column"), names.get("fs", "fs")
    what = {"zarr": "zarr store", "netcdf3": "NetCDF-3 (classic) file",
            "netcdf4": "NetCDF-4 file"}[engine]
    listing = _series_listing(ds)
    if column is None:
        raise MillvibError(f"{path}: a {what} that millvib did not write (no millvib "
                           f"attributes); its 1-D variables: {listing}; read one with "
                           f"{col_flag} NAME (and {fs_flag} HZ unless its coordinate is a "
                           "time in s)")
    if column not in ds.variables:
        raise ParameterError(f"{col_flag} = {column!r}: no such variable in {path}; 1-D "
                             f"variables: {listing}", "column")
    var = ds[column]
    if var.dtype.kind == "c":
        raise ParameterError(f"{col_flag} = {column!r}: holds complex numbers; a vibration "
                             "signal is real", "column")
    if var.ndim != 1 or var.dtype.kind not in "iuf":
        raise ParameterError(f"{col_flag} = {column!r}: has dims {var.dims} and type "
                             f"{var.dtype}; allowed: a 1-D numeric variable ({listing})", "column")
    check_count(int(var.size), max_samples, f"{path}, variable {column!r}",
                names.get("max_samples", "max_samples"))
    dim = var.dims[0]
    fs_source = fs_flag
    if dim in ds.coords and dim != column:
        coord = ds.coords[dim]
        units = str(coord.attrs.get("units", "")).strip().lower()
        factor = _TIME_UNITS.get(units.split(" since ")[0]) if units else None
        if factor is not None and coord.dtype.kind in "iuf":
            t = np.asarray(coord.values, dtype=float) * factor
            fs_file = fs_from_time(t, f"{path}, coordinate {dim!r}")
            check_fs_agrees(fs_hz, fs_file, fs_flag, f"coordinate {dim!r} of {path}")
            fs_hz, fs_source = fs_file, f"coordinate {dim!r} of {path}"
    if fs_hz is None:
        raise MillvibError(f"{path}, variable {column!r}: no time coordinate in s or ms; give "
                           f"the sampling rate with {fs_flag} HZ")
    x = np.asarray(var.values, dtype=float)
    quantity = _UNIT_QUANTITY.get(str(var.attrs.get("units", "")))
    return Recording(x, float(fs_hz), f"{path}, variable {column!r}", column, fs_source,
                     quantity=quantity, notes=(f"{path} is a {what} millvib did not write",))


def read_runup_channel(path: Path, name: str, flag: str) -> np.ndarray:
    """Variable ``name`` (e.g. ``speed_rpm``) over ``time`` of a ``millvib runup`` file."""
    from millvib.io import read_dataset

    opened = _open_lazily(path)
    if opened is None:
        read_dataset(path)
        raise MillvibError(f"{path}: cannot be opened")  # pragma: no cover
    ds, _ = opened
    try:
        runup = _is_millvib(ds.attrs) and ds.attrs.get("millvib_kind") == RUNUP_KIND
    finally:
        ds.close()
    if not runup:
        raise MillvibError(f"{flag} = {name!r}: allowed only with a CSV/TSV recording or a "
                           f"'millvib runup' file; {path} is not a run-up")
    ds = read_dataset(path)
    try:
        series = [str(v) for v in ds.data_vars if ds[v].dims == ("time",)]
        if name not in series:
            raise MillvibError(f"{flag} = {name!r}: no such time series in {path}; allowed: "
                               f"{', '.join(series)}")
        return np.asarray(ds[name].values, dtype=float)
    finally:
        ds.close()
