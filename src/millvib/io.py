"""Result files: runs and sweeps as xarray Datasets in NetCDF (h5netcdf) or zarr.

* The suffix decides the format, compared without case: ``.nc`` is NetCDF (h5netcdf),
  ``.zarr`` a zarr store; any other suffix is refused (:func:`file_format`).
* Every result file carries the marker attribute ``millvib_file`` and a manifest of its
  variables (dims, shape, dtype) with a SHA-256 over their values (``millvib_checksum``).
  An existing ``--out`` that is not a millvib result of the same format is refused, never
  replaced (:func:`check_output_path`), and reading verifies the file
  (:func:`read_dataset`): a missing chunk, a flipped byte, a truncated file or a missing
  variable is refused naming the file.
* Writes are atomic (:mod:`millvib.files`): the new file or store is written and synced
  under a temporary name in the target folder, then renamed in; free space is checked
  first, and a full disk is one line naming the path, the old file kept.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
from numbers import Number
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from millvib.errors import MillvibError
from millvib.files import atomic_folder, atomic_path, recover_folder
from millvib.version import __version__

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

    from millvib.parameters import Parameters, SolverSettings

#: Version of the layout of millvib's result files; bumped on incompatible changes.
SCHEMA_VERSION = 3
#: The per-run scalars, under one name in run and sweep files: name -> (units, long_name).
#: Version 2 called them p2p, mean, peak, rms, crest, kurtosis in sweep files and kept them
#: as attributes (x2_p2p_m, x2_mean_m, a2_peak, ...) in run files.
PER_RUN_SCALARS: dict[str, tuple[str, str]] = {
    "x2_p2p": ("m", "peak-to-peak of the steady work roll displacement x2"),
    "x2_mean": ("m", "mean of the steady work roll displacement x2"),
    "a2_peak": ("m/s^2", "peak of the steady work roll acceleration, max|a2 - mean|"),
    "a2_rms": ("m/s^2", "RMS of the steady work roll acceleration (mean removed)"),
    "a2_crest": ("1", "crest factor of the steady work roll acceleration, peak/RMS"),
    "a2_kurtosis": ("1", "kurtosis (Pearson, normal = 3) of the steady work roll "
                    "acceleration"),
}
#: The same scalars in JSON output (``simulate --json``, ``sweep --json``): file name -> key
#: with its unit.
JSON_KEYS: dict[str, str] = {
    "x2_p2p": "x2_p2p_m", "x2_mean": "x2_mean_m", "a2_peak": "a2_peak_m_s2",
    "a2_rms": "a2_rms_m_s2", "a2_crest": "a2_crest", "a2_kurtosis": "a2_kurtosis",
}
SUFFIXES = (".nc", ".zarr")
#: Value of the ``millvib_file`` attribute that marks a file millvib wrote.
MARKER = "millvib result file"
#: Free space kept beyond a file's estimated size [bytes], and the estimate's factor.
SPACE_MARGIN_BYTES = 1 << 20
SPACE_FACTOR = 1.25
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def flat_attrs(prefix: str, obj: Any) -> dict[str, Any]:
    """Flatten a (nested) dataclass into netCDF-safe attributes ``prefix.field``; None
    becomes the string "none", booleans become 0/1."""
    out: dict[str, Any] = {}
    data = (dataclasses.asdict(obj)
            if dataclasses.is_dataclass(obj) and not isinstance(obj, type) else obj)
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(flat_attrs(name, value))
        elif value is None:
            out[name] = "none"
        elif isinstance(value, bool):
            out[name] = int(value)
        else:
            out[name] = value
    return out


def provenance_attrs(params: Parameters, settings: SolverSettings) -> dict[str, Any]:
    """Attributes every result file carries: the CF global attributes (``Conventions``,
    ``title``, ``source`` with the millvib version, ``history``), schema, version, backend
    and every parameter, and the simulated accelerometer's ``sample_rate_hz`` and
    ``bandwidth_hz``."""
    attrs: dict[str, Any] = {
        "Conventions": "CF-1.10",
        "title": "millvib run: vertical vibration of a four-high strip mill with a compound "
                 "work-roll bearing fault",
        "source": f"millvib {__version__}",
        "history": f"created by millvib {__version__}",
        "millvib_schema_version": SCHEMA_VERSION,
        "millvib_version": __version__,
        "backend": settings.backend,
        "parameters_json": json.dumps(dataclasses.asdict(params)),
        "settings_json": json.dumps(dataclasses.asdict(settings)),
        # the simulated accelerometer: output sample rate and faithful band [Hz]
        "sample_rate_hz": float(settings.sample_rate_hz),
        "bandwidth_hz": float(settings.bandwidth_hz),
    }
    attrs.update(flat_attrs("", params))
    attrs.update(flat_attrs("settings", settings))
    return attrs


_VARIABLES = {
    "x1": ("m", "back-up roll displacement"),
    "x2": ("m", "work roll displacement"),
    "x3": ("m", "bearing chock displacement"),
    "v1": ("m/s", "back-up roll velocity"),
    "v2": ("m/s", "work roll velocity"),
    "v3": ("m/s", "bearing chock velocity"),
    "a2": ("m/s^2", "work roll acceleration (from the equations of motion)"),
    "bearing_force": ("N", "vertical bearing force F_b"),
}


class RunRecord(Protocol):
    """What :func:`result_to_dataset` reads of a run; :class:`millvib.SimulationResult` is
    one. (Described here, not imported: result files sit below the code that makes runs.)"""

    @property
    def params(self) -> Parameters: ...
    @property
    def settings(self) -> SolverSettings: ...
    @property
    def plan(self) -> Any: ...  # the run's millvib.integrate.plan.RunPlan
    @property
    def elapsed_s(self) -> float: ...
    @property
    def time(self) -> Any: ...
    @property
    def frequencies(self) -> Any: ...
    @property
    def natural_frequencies_hz(self) -> Any: ...
    def signal(self, name: str) -> Any: ...
    def spectrum(self, name: str = ..., max_frequency_hz: float | None = ...) -> Any: ...
    def indicators(self, name: str = ...) -> Any: ...
    def displacement(self, name: str = ...) -> dict[str, float]: ...


def variable(dims: str | tuple[str, ...], data: Any, attrs: dict[str, Any] | None = None
             ) -> xr.Variable:
    """An xarray Variable holding ``data`` as a numpy array (``dtype=object`` arrays of
    strings stay so). Made directly from the array: xarray's conversion of other array types
    imports dask.array, when dask is installed, for every Variable it converts (0.2 s of a
    command's start), which millvib's own numpy data never need."""
    import xarray as xr

    return xr.Variable(dims, np.asarray(data), attrs, fastpath=True)


def coordinate(name: str, values: Any, attrs: dict[str, Any] | None = None) -> xr.Variable:
    """The dimension coordinate ``name`` over ``values``, with the pandas index xarray would
    make of them (``dtype=object`` for labels) made here: xarray's own conversion asks
    whether the values are a dask array, which imports dask (0.06-0.15 s of a command)."""
    import pandas as pd
    import xarray as xr

    data = np.asarray(values)
    index = pd.Index(data, dtype=object if data.dtype.kind == "O" else None)
    return xr.IndexVariable((name,), index, attrs, fastpath=True)


def result_to_dataset(result: RunRecord) -> xr.Dataset:
    """A run as a Dataset: the whole time series from t = 0, the x2 spectrum of the steady
    window, the per-run scalars as 0-d variables, and every parameter in the attributes."""
    import xarray as xr

    t = result.time
    data_vars: dict[str, Any] = {}
    for name, (units, long_name) in _VARIABLES.items():
        data_vars[name] = variable("time", result.signal(name),
                                   {"units": units, "long_name": long_name})
    f, amp = result.spectrum("x2")
    data_vars["amplitude"] = variable(
        "frequency", amp,
        {"units": "m", "long_name": "work roll displacement amplitude spectrum (steady window, "
         "Hann, single-sided peak)"},
    )
    data_vars["a2_amplitude"] = variable(
        "frequency", result.spectrum("a2")[1],
        {"units": "m/s^2", "long_name": "work roll acceleration amplitude spectrum (steady "
         "window, Hann, single-sided peak)"},
    )
    ds = xr.Dataset(
        data_vars,
        coords={
            "time": coordinate("time", t, {"units": "s", "long_name": "time from rest"}),
            "frequency": coordinate("frequency", f, {"units": "Hz", "long_name": "frequency"}),
        },
    )
    disp = result.displacement()
    values = {"x2_p2p": disp["p2p_m"], "x2_mean": disp["mean_m"],
              **{f"a2_{k}": v for k, v in result.indicators().as_dict().items()}}
    for name, (units, long_name) in PER_RUN_SCALARS.items():
        ds[name] = variable((), float(values[name]), {"units": units, "long_name": long_name})
    attrs = provenance_attrs(result.params, result.settings)
    plan = result.plan
    attrs.update({
        "dt_s": plan.dt_s, "n_steps": plan.n_steps, "settle_s": plan.settle_s,
        "duration_s": plan.duration_s, "window_s": plan.window_s, "dt_rule_s": plan.dt_rule_s,
        "dt_rule": plan.rule, "elapsed_s": result.elapsed_s,
    })
    fr = result.frequencies.as_dict()
    for key, value in fr.items():
        attrs[f"{key}_hz"] = value
    attrs["natural_frequencies_hz"] = np.asarray(result.natural_frequencies_hz)
    ds.attrs.update(attrs)
    return ds


def _maker(attrs: Any) -> str:
    """The millvib command that writes a file with these global attributes."""
    kind = attrs.get("sweep_kind")
    if kind in ("waterfall", "indicators", "design"):
        return str(kind)
    if attrs.get("millvib_kind") == "runup":
        return "runup"
    return "analyze" if attrs.get("kind") == "analysis" else "simulate"


def file_format(path: str | os.PathLike[str], option: str = "path") -> str:
    """``"netcdf"`` for a ``.nc`` path, ``"zarr"`` for ``.zarr`` (either case); any other
    suffix is refused naming the path and the allowed suffixes."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".nc":
        return "netcdf"
    if suffix == ".zarr":
        return "zarr"
    raise MillvibError(f"{option} = {str(p)!r}: unknown format; allowed suffixes: "
                       f"{', '.join(SUFFIXES)} (NetCDF or zarr, any case)")


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _stored_attrs(path: Path) -> dict[str, Any] | None:
    """The global attributes of an existing result file or store, None if unreadable."""
    try:
        if path.is_dir():
            meta = path / "zarr.json"
            if meta.is_file():
                return dict(json.loads(meta.read_text(encoding="utf-8")).get("attributes", {}))
            legacy = path / ".zattrs"
            return dict(json.loads(legacy.read_text(encoding="utf-8"))) if legacy.is_file() \
                else None
        import h5netcdf

        with h5netcdf.File(path, "r") as fh:
            return dict(fh.attrs)
    except Exception:  # anything unreadable is not a millvib file
        return None


def is_millvib_output(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a result file or store millvib wrote, of the format its suffix
    says (it carries the marker, or the schema version of older files)."""
    p = Path(path)
    attrs = _stored_attrs(p)
    if attrs is None or p.is_dir() != (file_format(p) == "zarr"):
        return False
    # Files of schema version 1 carry no marker but their schema version, also written
    # at write time.
    return attrs.get("millvib_file") == MARKER or "millvib_schema_version" in attrs


def check_output_path(path: str | os.PathLike[str], option: str = "--out",
                      suffixes: tuple[str, ...] = SUFFIXES, *, parts: bool = False) -> Path:
    """Refuse, before any computing, an output path millvib cannot or must not write: a
    suffix not in ``suffixes`` (result files by default; :data:`FIGURE_SUFFIXES` for
    figures), a missing or unwritable folder, a name too long for the file system (with the
    ``.parts`` suffix of a sweep's folder when ``parts``), or an existing file or folder
    that is not a millvib result of that format (it is never replaced)."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise MillvibError(f"{option} = {str(p)!r}: unknown format; allowed suffixes: "
                           f"{', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        why = "is not a folder" if parent.exists() else "does not exist"
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} {why}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} is not writable")
    longest = len(p.name.encode()) + (len(".parts") if parts else 0)
    limit = _name_max(parent)
    if longest > limit:
        extra = " with the '.parts' suffix of its folder of finished runs" if parts else ""
        raise MillvibError(f"{option} = {str(p)!r}: the name is {longest} bytes long{extra}; "
                           f"allowed: at most {limit} bytes; choose a shorter name")
    if suffixes == SUFFIXES:
        recover_folder(p)
        if p.exists() or p.is_symlink():
            kind = "folder" if p.is_dir() else "file"
            if not is_millvib_output(p):
                raise MillvibError(f"{option} = {str(p)!r}: an existing {kind} that is not a "
                                   f"{'zarr store' if file_format(p) == 'zarr' else 'NetCDF file'}"
                                   " millvib wrote; it is left untouched; choose another name "
                                   "or remove it yourself")
    elif p.is_dir():
        raise MillvibError(f"{option} = {str(p)!r}: an existing folder; it is left "
                           "untouched; choose a file name")
    return p


def _canonical(values: np.ndarray) -> bytes:
    if values.dtype.kind in "OUST":
        return "\x1f".join(str(v) for v in values.ravel()).encode("utf-8")
    return np.ascontiguousarray(values).tobytes()


def content_manifest(ds: xr.Dataset) -> tuple[dict[str, Any], str]:
    """Every variable's dims, shape and dtype kind, and a SHA-256 over their values, in the
    form stored in the ``millvib_variables_json`` and ``millvib_checksum`` attributes."""
    manifest: dict[str, Any] = {}
    h = hashlib.sha256()
    for name in sorted(str(n) for n in ds.variables):
        var = ds.variables[name]
        values = np.asarray(var.values)
        kind = "str" if values.dtype.kind in "OUST" else values.dtype.str.lstrip("<>=|")
        manifest[name] = {"dims": list(var.dims), "shape": list(values.shape), "dtype": kind}
        h.update(f"{name}|{kind}|{values.shape}|".encode())
        if kind != "str":
            values = values.astype(values.dtype.newbyteorder("<"), copy=False)
        h.update(_canonical(values))
    return manifest, h.hexdigest()


def estimated_size(ds: xr.Dataset) -> int:
    """Bytes a file of ``ds`` may take on disk (data, attributes, a margin)."""
    data = sum(int(np.asarray(v.values).nbytes) for v in ds.variables.values())
    attrs = len(json.dumps({k: str(v) for k, v in ds.attrs.items()}))
    return int(SPACE_FACTOR * (data + attrs)) + 64 * 1024


def _check_space(ds: xr.Dataset, p: Path, parent: Path) -> None:
    need = estimated_size(ds)
    try:
        free = shutil.disk_usage(parent).free
    except OSError:
        return
    if free < need + SPACE_MARGIN_BYTES:
        raise MillvibError(f"cannot write {str(p)!r}: about {need / 2**20:.3g} MiB needed but "
                           f"{free / 2**20:.3g} MiB free in {str(parent)!r}; nothing was "
                           "written; free some space")


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to NetCDF (.nc, h5netcdf) or zarr (.zarr), either case, atomically: a
    temporary file or store in the target folder, synced, then renamed in (a zarr store is
    swapped: old one aside, new one in, old one removed). The marker, the manifest and the
    checksum are added to the attributes of what is written. An existing target that is not
    a millvib result is refused; so is a write that would not fit on the disk."""
    p = Path(path)
    fmt = file_format(p, "path")
    parent = p.parent if str(p.parent) else Path(".")
    check_output_path(p, "path")
    ds = ds.copy(deep=False)
    for key in _INTEGRITY:
        ds.attrs.pop(key, None)
    manifest, checksum = content_manifest(ds)
    ds.attrs.update({"millvib_file": MARKER, "millvib_variables_json": json.dumps(manifest),
                     "millvib_checksum": checksum})
    _check_space(ds, p, parent)
    if fmt == "zarr":
        with atomic_folder(p) as tmp:
            ds.to_zarr(tmp, mode="w", consolidated=False)
        return p
    with atomic_path(p) as tmp:
        write_netcdf(ds, tmp)
    return p


class _ArrayWriter:
    """Writes each variable's values as xarray's writer does for numpy data (``target[...] =
    source``), without asking whether they are dask arrays (which imports dask)."""

    def add(self, source: Any, target: Any, region: Any = None) -> None:
        target[region if region else ...] = source

    def sync(self) -> None:
        pass


#: Attribute values NetCDF can store (what ``to_netcdf`` accepts; bool is a Number).
_ATTR_TYPES = (str, Number, np.ndarray, np.number, list, tuple, bytes)


def _check_netcdf_names(ds: xr.Dataset) -> None:
    """Refuse, as ``to_netcdf`` does, variable and attribute names that are not non-empty
    strings and attribute values NetCDF cannot store (a programming error, not the user's)."""
    owners = [("the Dataset", ds.attrs)]
    for name, var in ds.variables.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"variable name {name!r}: NetCDF needs a non-empty string")
        owners.append((f"variable {name!r}", var.attrs))
    for owner, attrs in owners:
        for key, value in attrs.items():
            if not isinstance(key, str) or not key:
                raise TypeError(f"attribute {key!r} of {owner}: NetCDF needs a non-empty "
                                "string name")
            if not isinstance(value, _ATTR_TYPES):
                raise TypeError(f"attribute {key!r} of {owner} = {value!r}: NetCDF stores "
                                "numbers, strings, bytes, arrays and lists of them")


def _plain_variables(variables: Any) -> list[tuple[str, Any, Any, Any, dict[str, Any], Any]]:
    """Each variable as ``(name, dims, dtype, fill value, attributes, values)`` the way
    ``to_netcdf`` encodes it, for numpy variables of the kinds millvib makes: floats (NaN as
    ``_FillValue``, xarray's default), integers, and ``dtype=object`` arrays of strings
    (variable-length UTF-8). An empty list when any variable needs more of xarray's encoders
    (an encoding of its own, a fill value or missing value of its own, times, booleans,
    fixed-width strings, missing strings, another byte order)."""
    import h5py

    out: list[tuple[str, Any, Any, Any, dict[str, Any], Any]] = []
    for name, var in variables.items():
        attrs = dict(var.attrs)
        if var.encoding or "_FillValue" in attrs or "missing_value" in attrs:
            return []
        data = np.asarray(var.values)
        kind = data.dtype.kind
        if kind in "fiu" and data.dtype.isnative:
            fill = data.dtype.type(np.nan) if kind == "f" else None
            out.append((str(name), var.dims, data.dtype, fill, attrs, data))
        elif kind == "O" and data.size and all(type(v) is str for v in data.flat):
            out.append((str(name), var.dims, h5py.string_dtype(), None, attrs, data))
        else:
            return []
    return out


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> None:
    """Write ``ds`` to the NetCDF-4 file ``path``, byte for byte the file
    ``ds.to_netcdf(path, engine="h5netcdf")`` writes, without importing dask.array or
    dask.distributed (0.4-0.6 s of a command's start), which ``to_netcdf`` does for numpy
    data too: it asks dask which scheduler is active to pick a lock (that imports both), and
    its encoders make variables the way that imports dask.array.

    Variables of the kinds millvib makes (see :func:`_plain_variables`) are encoded as
    ``to_netcdf`` encodes them (xarray's ``coordinates`` attributes, NaN as the fill value of
    floats, strings of variable length) and written with h5netcdf in the order xarray writes
    them; ``tests/unit/test_io_netcdf.py`` holds the two byte-identical. Anything else goes
    through xarray's h5netcdf store (its encoders, HDF5's lock, no scheduler query), a
    Dataset of dask arrays through ``to_netcdf``."""
    if any(v.chunks is not None for v in ds.variables.values()):
        ds.to_netcdf(path, engine="h5netcdf")
        return
    _check_netcdf_names(ds)
    from xarray.conventions import encode_dataset_coordinates

    unlimited = ds.encoding.get("unlimited_dims")
    unlimited = [unlimited] if isinstance(unlimited, str) else list(unlimited or ())
    variables, attrs = encode_dataset_coordinates(ds)
    plain = [] if unlimited else _plain_variables(variables)
    if not plain and variables:
        from xarray.backends import H5NetCDFStore
        from xarray.backends.locks import HDF5_LOCK

        # The lock to_netcdf takes without dask: HDF5's library-wide one (its per-file
        # lock only matters to parallel writers of one file).
        store = H5NetCDFStore.open(os.fspath(path), mode="w", lock=HDF5_LOCK)
        try:
            store.store(variables, attrs, frozenset(), _ArrayWriter(), unlimited_dims=unlimited)
        finally:
            store.close()
        return
    import h5netcdf

    with h5netcdf.File(os.fspath(path), "w") as fh:
        for key, value in attrs.items():
            fh.attrs[key] = value
        sizes: dict[Any, int] = {}
        for var in variables.values():
            sizes.update(var.sizes)
        for dim, length in sizes.items():
            fh.dimensions[dim] = length
        for name, dims, dtype, fill, var_attrs, data in plain:
            nc_var = fh.create_variable(name, dimensions=dims, dtype=dtype, fillvalue=fill)
            for key, value in var_attrs.items():
                nc_var.attrs[key] = value
            nc_var[...] = data


#: Attributes that make a file verifiable; added on writing, removed after reading.
_INTEGRITY = ("millvib_file", "millvib_variables_json", "millvib_checksum")


def _damaged(p: Path, why: str) -> MillvibError:
    return MillvibError(f"{str(p)!r}: damaged or incomplete result file ({why}); write it "
                        "again with the command that made it")


def verify_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> None:
    """Check a loaded Dataset against the manifest and checksum recorded at write time."""
    p = Path(path)
    try:
        expected = json.loads(str(ds.attrs.get("millvib_variables_json", "")))
    except ValueError:
        raise _damaged(p, "no readable manifest of its variables") from None
    manifest, checksum = content_manifest(ds)
    for name, info in expected.items():
        if name not in manifest:
            raise _damaged(p, f"variable {name!r} is missing")
        if manifest[name]["shape"] != info["shape"] or manifest[name]["dims"] != info["dims"]:
            raise _damaged(p, f"variable {name!r} has shape {tuple(manifest[name]['shape'])}, "
                           f"expected {tuple(info['shape'])}")
    if checksum != ds.attrs.get("millvib_checksum"):
        raise _damaged(p, "its data do not match the checksum recorded when it was written")


def read_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a millvib result file, load it and verify it (see :func:`verify_dataset`);
    refuse one of another schema version, another format than its suffix says, or a
    damaged one, naming the file (:class:`~millvib.errors.MillvibError`)."""
    import xarray as xr

    p = Path(path)
    fmt = file_format(p, "file")
    if fmt == "zarr":
        recover_folder(p)  # a swap killed between its two renames
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    try:
        if fmt == "zarr":
            if not p.is_dir():
                raise _damaged(p, "a .zarr name but not a zarr store (folder)")
            ds = xr.open_zarr(p, consolidated=False)
        else:
            if p.is_dir():
                raise _damaged(p, "a .nc name but a folder")
            with p.open("rb") as fh:
                if fh.read(3) == b"CDF":
                    raise MillvibError(f"{str(p)!r}: a NetCDF-3 (classic) file, not a result "
                                       "file millvib wrote (millvib writes NetCDF-4)")
            ds = xr.open_dataset(p, engine="h5netcdf")
    except MillvibError:
        raise
    except Exception as exc:  # any failure to open is a damaged file
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _damaged(p, f"cannot be opened: {first[:120]}") from None
    version = ds.attrs.get("millvib_schema_version")
    if version is None and ds.attrs.get("millvib_file") != MARKER:
        listing = ", ".join(f"{n} ({', '.join(str(d) for d in ds[n].dims)})"
                            for n in ds.data_vars) or "none"
        ds.close()
        raise MillvibError(f"{str(p)!r}: not a result file millvib wrote (no millvib "
                           f"attributes); its variables: {listing}")
    if version != SCHEMA_VERSION:
        ds.close()
        shown = version.item() if isinstance(version, np.generic) else version
        command = f"millvib {_maker(ds.attrs)} ... --out"
        how = (f"; it was written by an older millvib: write it again with the command that "
               f"made it ({command})"
               if isinstance(version, int | np.integer) and version < SCHEMA_VERSION else "")
        raise MillvibError(
            f"{str(p)!r}: result schema version {shown!r} is not supported by millvib "
            f"{__version__} (expects {SCHEMA_VERSION}){how}"
        )
    try:
        loaded = ds.load()
    except Exception as exc:  # a chunk that cannot be read
        ds.close()
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _damaged(p, f"data cannot be read: {first[:120]}") from None
    ds.close()
    verify_dataset(loaded, p)
    for key in _INTEGRITY:  # recorded for the file, not part of its content
        loaded.attrs.pop(key, None)
    return loaded


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Save a figure atomically; the format follows the suffix (.png, .pdf, .svg)."""
    p = Path(path)
    with atomic_path(p, suffix=p.suffix) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return p


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write a text file atomically (temporary file beside it, then rename)."""
    p = Path(path)
    with atomic_path(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p
