"""A sweep's result as an xarray Dataset, and the helpers that read it.

:func:`assemble` lays the finished runs out over the grid: ``amplitude`` over (swept
dims..., frequency), the per-run scalars over the swept dims, coordinates with units and
provenance in the attributes. :func:`reference_lines` gives the fault-line slopes and natural
frequencies a waterfall is drawn with; :func:`largest_near` finds the largest amplitude near
a frequency; :func:`summarise` gives a result's JSON-ready summary.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from millvib.errors import MillvibError
from millvib.io import JSON_KEYS, KIND_ATTR, PER_RUN_SCALARS
from millvib.io.kinds import sweep_file_kind
from millvib.parameters import CompoundFault, Parameters
from millvib.simulate import PointResult
from millvib.sweep.spec import AXES

if TYPE_CHECKING:
    import xarray as xr

    from millvib.sweep.plan import SweepPlan

_PER_RUN: dict[str, tuple[str, str]] = {
    **PER_RUN_SCALARS,
    "dt_s": ("s", "integration time step"),
    "n_steps": ("1", "number of integration steps from rest"),
}


def reference_lines(params: Parameters) -> dict[str, Any]:
    """Data for waterfall plots: the slopes of f_axis, BPFO and BPFI against speed
    [Hz per r/min] and the natural frequencies of the mill structure [Hz]."""
    from millvib.bearing.kinematics import line_slopes_hz_per_rpm
    from millvib.simulate import natural_frequencies

    return {
        "slopes_hz_per_rpm": line_slopes_hz_per_rpm(params.bearing),
        "natural_frequencies_hz": [float(f) for f in
                                   natural_frequencies(params)],
    }


def assemble(plan: SweepPlan, results: Sequence[PointResult]) -> xr.Dataset:
    """The sweep as a Dataset: ``amplitude`` over (swept dims..., frequency), the per-run
    scalars over the swept dims, coordinates with units, provenance in the attributes."""
    import xarray as xr

    from millvib.io import coordinate, provenance_attrs, variable

    spec = plan.spec
    if len(results) != spec.size:
        raise MillvibError(f"{len(results)} results for {spec.size} points")
    shape, dims = spec.shape, spec.dims
    amplitude = np.stack([np.asarray(r.amplitude, dtype=float) for r in results])
    columns: dict[str, Any] = {
        "x2_p2p": [r.x2_p2p_m for r in results],
        "x2_mean": [r.x2_mean_m for r in results],
        "a2_peak": [r.indicators.peak for r in results],
        "a2_rms": [r.indicators.rms for r in results],
        "a2_crest": [r.indicators.crest for r in results],
        "a2_kurtosis": [r.indicators.kurtosis for r in results],
        "dt_s": [r.dt_s for r in results],
        "n_steps": [r.n_steps for r in results],
    }
    data_vars: dict[str, Any] = {
        "amplitude": variable(
            (*dims, "frequency"), amplitude.reshape((*shape, plan.n_bins)),
            {"units": "m", "long_name": "work roll displacement amplitude spectrum (steady "
             "window, Hann, single-sided peak)"},
        ),
    }
    for name, values in columns.items():
        units, long_name = _PER_RUN[name]
        dtype = np.int64 if name == "n_steps" else np.float64
        data_vars[name] = variable(dims, np.asarray(values, dtype=dtype).reshape(shape),
                                   {"units": units, "long_name": long_name})
    coords: dict[str, Any] = {
        "frequency": coordinate("frequency", plan.frequency_hz,
                                {"units": "Hz", "long_name": "frequency"}),
    }
    for axis in spec.axes:
        info = AXES[axis.name]
        # Labels as variable-length strings (fixed-width ones have no zarr v3 spec).
        values = np.asarray(axis.coordinate(),
                            dtype=object if axis.name == "severity" else None)
        coords[axis.name] = coordinate(axis.name, values,
                                       {"units": info.units, "long_name": info.long_name})
        if axis.name == "severity":
            faults = [v for v in axis.values if isinstance(v, CompoundFault)]
            for field, units, long_name in (
                ("outer_width_mm", "mm", "outer pit width b"),
                ("inner_axial_mm", "mm", "inner pit semi-axis a (along the roller)"),
                ("inner_circumferential_mm", "mm", "inner pit semi-axis b (along the raceway)"),
            ):
                coords[field] = variable("severity",
                                         np.array([getattr(f, field) for f in faults]),
                                         {"units": units, "long_name": long_name})
            coords["inner_area_mm2"] = variable("severity",
                                                np.array([f.inner_area_mm2 for f in faults]),
                                                {"units": "mm^2", "long_name": "inner pit area S"})
    if "speed_rpm" not in dims:
        coords["speed_rpm"] = variable((), spec.base.operation.speed_rpm,
                                       {"units": "r/min", "long_name": "roll speed n"})
    ds = xr.Dataset(data_vars, coords=coords)
    attrs = _without_swept(provenance_attrs(spec.base, spec.settings), dims)
    lines = reference_lines(spec.base)
    attrs.update({
        "title": f"millvib {spec.kind} sweep over {', '.join(dims)}: vertical vibration of a "
                 "four-high strip mill with a compound work-roll bearing fault",
        "sweep_kind": spec.kind,
        KIND_ATTR: sweep_file_kind(spec.kind, ds["amplitude"].dims),
        "sweep_dims": " ".join(dims),
        "sweep_spec_json": spec.to_json(),
        "sweep_digest": spec.digest,
        "max_frequency_hz": spec.max_frequency_hz,
        "window_s": plan.window_s,
        "natural_frequencies_hz": np.asarray(lines["natural_frequencies_hz"]),
    })
    if not {"rollers", "contact_angle_deg"} & set(dims):
        for name, slope in lines["slopes_hz_per_rpm"].items():
            attrs[f"{name.lower()}_hz_per_rpm"] = slope
    ds.attrs.update(attrs)
    return ds


def _without_swept(attrs: dict[str, Any], dims: Sequence[str]) -> dict[str, Any]:
    """``attrs`` less the per-field attributes of the swept parameters (``operation.speed_rpm``
    in a speed sweep, every ``fault.*`` in a severity sweep): the base's value would be
    stale; the coordinates give the swept values. ``parameters_json`` keeps the base."""
    def swept(key: str) -> bool:
        group, _, field = key.partition(".")
        if group not in ("operation", "bearing", "fault"):
            return False
        return field in dims or (group == "fault" and "severity" in dims)

    return {k: v for k, v in attrs.items() if not swept(k)}


def largest_near(ds: xr.Dataset, frequency_hz: float, rel_width: float = 0.05
                 ) -> dict[str, Any] | None:
    """The largest amplitude within ``frequency_hz`` * (1 +- ``rel_width``) over the whole
    sweep: its amplitude [m], frequency [Hz] and swept coordinates; None when out of range."""
    f = ds["frequency"].values
    half = max(rel_width * frequency_hz, float(f[1] - f[0]) if f.size > 1 else 0.0)
    band = (f >= frequency_hz - half) & (f <= frequency_hz + half)
    if not band.any():
        return None
    # In numpy: indexing the Dataset would import dask (0.06-0.15 s of a command).
    amp = ds["amplitude"]
    axis = amp.dims.index("frequency")
    values = np.take(amp.values, np.flatnonzero(band), axis=axis)
    where = np.unravel_index(int(np.nanargmax(values)), values.shape)
    out: dict[str, Any] = {"amplitude_m": float(values[where])}
    for dim, k in zip(amp.dims, where, strict=True):
        # keys with units, as in JSON: the frequency dim is reported as frequency_hz
        if dim == "frequency":
            out["frequency_hz"] = f[band][int(k)].item()
        else:
            out[str(dim)] = ds[dim].values[int(k)].item()
    return out


#: The per-point results of :func:`summarise`: variable -> JSON key (with its unit).
_JSON_POINT = {**JSON_KEYS, "dt_s": "dt_s", "n_steps": "n_steps"}


def _plain(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value


def summarise(ds: xr.Dataset) -> dict[str, Any]:
    """A sweep result as JSON-ready data: kind, backend, dims and sizes, the swept
    coordinates, the time settings, and each point's scalar results (C order over the dims,
    keys with units)."""
    dims = [str(d) for d in ds["x2_p2p"].dims]
    points = []
    for index in np.ndindex(*ds["x2_p2p"].shape):
        point: dict[str, Any] = {d: _plain(ds[d].values[k]) for d, k in zip(dims, index,
                                                                               strict=True)}
        for name, key in _JSON_POINT.items():
            if name in ds:
                point[key] = _plain(ds[name].values[index])
        points.append(point)
    return {
        "kind": ds.attrs.get("sweep_kind"), "backend": ds.attrs.get("backend"),
        "dims": dims, "sizes": {str(k): int(v) for k, v in ds.sizes.items()},
        "coords": {d: [_plain(v) for v in ds[d].values] for d in dims},
        "duration_s": ds.attrs.get("settings.duration_s"),
        "settle_s": ds.attrs.get("settings.settle_s"), "window_s": ds.attrs.get("window_s"),
        "max_frequency_hz": ds.attrs.get("max_frequency_hz"),
        "points": points,
    }
