"""Result files: runs and sweeps as xarray Datasets in NetCDF (h5netcdf) or zarr, written
atomically, with a schema version checked on reading; figures saved atomically too."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from millvib import __version__
from millvib.errors import MillvibError

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

    from millvib.parameters import Parameters, SolverSettings
    from millvib.simulate import SimulationResult

#: Version of the layout of millvib's result files; bumped on incompatible changes.
SCHEMA_VERSION = 1
SUFFIXES = (".nc", ".zarr")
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
    """Attributes every result file carries: schema, version, backend and every parameter."""
    attrs: dict[str, Any] = {
        "millvib_schema_version": SCHEMA_VERSION,
        "millvib_version": __version__,
        "backend": settings.backend,
        "parameters_json": json.dumps(dataclasses.asdict(params)),
        "settings_json": json.dumps(dataclasses.asdict(settings)),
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


def result_to_dataset(result: SimulationResult) -> xr.Dataset:
    """A run as a Dataset: the whole time series from t = 0, the x2 spectrum of the steady
    window, the indicators, and every parameter in the attributes."""
    import xarray as xr

    t = result.time
    data_vars: dict[str, Any] = {}
    for name, (units, long_name) in _VARIABLES.items():
        data_vars[name] = ("time", result.signal(name), {"units": units, "long_name": long_name})
    f, amp = result.spectrum("x2")
    data_vars["amplitude"] = (
        "frequency", amp,
        {"units": "m", "long_name": "work roll displacement amplitude spectrum (steady window, "
         "Hann, single-sided peak)"},
    )
    data_vars["a2_amplitude"] = (
        "frequency", result.spectrum("a2")[1],
        {"units": "m/s^2", "long_name": "work roll acceleration amplitude spectrum (steady "
         "window, Hann, single-sided peak)"},
    )
    ds = xr.Dataset(
        data_vars,
        coords={
            "time": ("time", t, {"units": "s", "long_name": "time from rest"}),
            "frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"}),
        },
    )
    attrs = provenance_attrs(result.params, result.settings)
    plan = result.plan
    attrs.update({
        "dt_s": plan.dt_s, "n_steps": plan.n_steps, "settle_s": plan.settle_s,
        "duration_s": plan.duration_s, "window_s": plan.window_s, "dt_rule_s": plan.dt_rule_s,
        "dt_rule": plan.rule, "elapsed_s": result.elapsed_s,
    })
    for key, value in result.indicators().as_dict().items():
        attrs[f"a2_{key}"] = value
    disp = result.displacement()
    attrs["x2_mean_m"], attrs["x2_p2p_m"] = disp["mean_m"], disp["p2p_m"]
    fr = result.frequencies.as_dict()
    for key, value in fr.items():
        attrs[f"{key}_hz"] = value
    attrs["natural_frequencies_hz"] = np.asarray(result.natural_frequencies_hz)
    ds.attrs.update(attrs)
    return ds


def check_output_path(path: str | os.PathLike[str], option: str = "--out",
                      suffixes: tuple[str, ...] = SUFFIXES) -> Path:
    """Refuse, before any computing, an output path millvib cannot write or whose suffix is
    not one of ``suffixes`` (result files by default; :data:`FIGURE_SUFFIXES` for figures)."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise MillvibError(f"{option} = {str(p)!r}: unknown format; allowed suffixes: "
                           f"{', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} is not writable")
    return p


@contextmanager
def atomic_file(path: Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed over ``path``, on
    any error (or interruption) it is removed, so ``path`` is never half-written."""
    parent = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to NetCDF (.nc, h5netcdf) or zarr (.zarr) atomically: into a temporary
    file beside the target, then renamed over it."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.suffix == ".zarr":
        tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", dir=parent))
        try:
            ds.to_zarr(tmp, mode="w", consolidated=False)
            if p.exists():
                shutil.rmtree(p)
            os.replace(tmp, p)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return p
    with atomic_file(p) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return p


def read_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a millvib result file, refusing one of another schema version."""
    import xarray as xr

    p = Path(path)
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    ds = (xr.open_zarr(p, consolidated=False) if p.suffix == ".zarr"
          else xr.open_dataset(p, engine="h5netcdf"))
    version = ds.attrs.get("millvib_schema_version")
    if version != SCHEMA_VERSION:
        ds.close()
        raise MillvibError(
            f"{str(p)!r}: result schema version {version!r} is not supported by millvib "
            f"{__version__} (expects {SCHEMA_VERSION})"
        )
    return ds


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Save a figure atomically; the format follows the suffix (.png, .pdf, .svg)."""
    p = Path(path)
    with atomic_file(p, suffix=p.suffix) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return p


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write a text file atomically (temporary file beside it, then rename)."""
    p = Path(path)
    with atomic_file(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p
