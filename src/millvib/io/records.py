"""A run as a Dataset (:func:`result_to_dataset`) and the attributes every result file
carries (:func:`provenance_attrs`); the variable helpers the other result Datasets use."""

from __future__ import annotations

import dataclasses
import json
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from millvib.io.kinds import KIND_ATTR, SCHEMA_VERSION
from millvib.version import __version__

if TYPE_CHECKING:
    import xarray as xr

    from millvib.parameters import Parameters, SolverSettings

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
        KIND_ATTR: "run",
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
