"""The sweep spec: a base parameter set, one solver setting, and a grid of swept parameters.

Every point is built from the base with :func:`dataclasses.replace`, so it is exactly
traceable. All points share one total duration and settling time, hence one steady-window
length and one frequency grid of their spectra. Errors name the swept parameter
(``speed_rpm``, ``severity``, ...) in a :class:`SweepValueError`; the command line maps the
parameter to its flag.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import ValidationError

from millvib.errors import MillvibError, format_validation_error, require_type
from millvib.integrate.plan import NUMERICS_REVISION
from millvib.parameters import (
    INNER_SERIES,
    SEVERITIES,
    CompoundFault,
    FaultTextError,
    Parameters,
    SolverSettings,
    declared,
    parse_fault_text,
)
from millvib.simulate import DEFAULT_SETTLE_S
from millvib.version import __version__

#: Steady-window length of a sweep when no duration is given [s] (1 Hz spectral bins).
DEFAULT_WINDOW_S = 1.0
#: Upper end of the spectra a sweep keeps, unless the user sets another [Hz].
DEFAULT_MAX_FREQUENCY_HZ = 1000.0
#: Most values one swept parameter may take (a guard against typing mistakes).
MAX_AXIS_VALUES = 100_000
#: Layout version of the parts files; part of the spec digest.
PARTS_VERSION = 2

AxisName = Literal["speed_rpm", "severity", "rollers", "contact_angle_deg", "preload_y0_mm",
                   "preload_z0_mm"]
AxisValue = float | int | str | CompoundFault


class SweepValueError(MillvibError):
    """A bad value of a swept parameter or a sweep argument; ``parameter`` is its name (the
    message starts with it), so that a front end can show its own spelling (a flag)."""

    def __init__(self, parameter: str, message: str) -> None:
        super().__init__(f"{parameter}{message}", key=parameter)
        self.parameter = parameter
        self.rest = message

    def __reduce__(self) -> tuple[Any, ...]:  # may be raised in a worker process
        return (type(self), (self.parameter, self.rest))


@dataclass(frozen=True)
class AxisInfo:
    """What a swept parameter is: its unit, its long name, and the parameter it sets."""

    units: str
    long_name: str
    integer: bool = False


def _declared_axis(name: str, long_name: str) -> AxisInfo:
    """The axis of a declared parameter: unit and kind from its field's declaration."""
    d = declared(name)
    return AxisInfo(d.unit, long_name, integer=d.kind == "integer")


#: The parameters a sweep can vary, in the order they are documented; every one but
#: ``severity`` (a whole fault) is a declared parameter, whose bounds its values must keep.
AXES: dict[str, AxisInfo] = {
    "speed_rpm": _declared_axis("speed_rpm", "roll speed n"),
    "severity": AxisInfo("1", "compound fault (preset name, or outer width/inner semi-axes "
                              "a/b [mm])"),
    "rollers": _declared_axis("rollers", "number of rollers Z"),
    "contact_angle_deg": _declared_axis("contact_angle_deg", "contact angle alpha"),
    "preload_y0_mm": _declared_axis("preload_y0_mm", "initial horizontal contact deformation y0"),
    "preload_z0_mm": _declared_axis("preload_z0_mm", "initial axial contact deformation z0"),
}


def fault_label(fault: CompoundFault) -> str:
    """The coordinate value of a fault: its label, else its sizes ``outer/a/b`` [mm]."""
    if fault.label:
        return fault.label
    return f"{fault.outer_width_mm:g}/{fault.inner_axial_mm:g}/{fault.inner_circumferential_mm:g}"


def preset_level(name: str) -> tuple[str, int] | None:
    """(series, level) of a preset name such as ``"de3"`` or ``"in2"``; None otherwise."""
    key = name.strip().lower()
    if key in SEVERITIES or key in INNER_SERIES:
        return key[:2], int(key[2:])
    return None


def parse_fault(text: str, parameter: str = "severity") -> CompoundFault:
    """One fault from a preset name (``"de3"``, ``"healthy"``) or sizes ``"OUTER/A/B"``
    [mm]; the label is the preset name or the sizes. Errors name ``parameter``."""
    try:
        return parse_fault_text(text, parameter)
    except FaultTextError as exc:
        raise SweepValueError(parameter, str(exc)[len(parameter):]) from None


def _as_int(value: Any) -> int:
    return int(value)


def _as_float(value: Any) -> float:
    return float(value)


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its name (a key of :data:`AXES`) and its values in sweep order.
    Severity values are :class:`~millvib.parameters.CompoundFault` objects or the text
    :func:`parse_fault` reads (``"de3"``, ``"2/2.5/3.5"``). Errors name the parameter."""

    name: str
    values: tuple[AxisValue, ...]

    def __post_init__(self) -> None:
        if self.name not in AXES:
            raise SweepValueError("sweep axis", f" {self.name!r}: unknown; allowed: "
                                  f"{', '.join(AXES)}")
        if not self.values:
            raise SweepValueError(self.name, ": no values to sweep")
        if self.name == "severity":
            faults: list[CompoundFault] = []
            for v in self.values:
                if isinstance(v, str):
                    faults.append(parse_fault(v, self.name))
                elif isinstance(v, CompoundFault):
                    faults.append(v)
                else:
                    raise SweepValueError(self.name, ": values must be preset names, sizes "
                                          "OUTER/A/B or CompoundFault objects")
            object.__setattr__(self, "values", tuple(faults))
        elif AXES[self.name].integer:
            if not all(isinstance(v, int | np.integer) and not isinstance(v, bool)
                       for v in self.values):
                raise SweepValueError(self.name, ": values must be integers")
            # One spelling of every value, so that equal grids give equal digests.
            object.__setattr__(self, "values", tuple(_as_int(v) for v in self.values))
        else:
            if not all(isinstance(v, int | float | np.integer | np.floating)
                       and not isinstance(v, bool) and math.isfinite(_as_float(v))
                       for v in self.values):
                raise SweepValueError(self.name, ": values must be finite numbers")
            object.__setattr__(self, "values", tuple(_as_float(v) for v in self.values))
        if self.name != "severity":
            bounds = declared(self.name)
            for v in self.values:
                try:
                    bounds.check(v, self.name)
                except MillvibError as exc:
                    raise SweepValueError(self.name, f" value {v:g}: {exc}") from None
        if len(self.values) > MAX_AXIS_VALUES:
            raise SweepValueError(self.name, f": {len(self.values)} values, more than "
                                  f"{MAX_AXIS_VALUES}")
        coords = self.coordinate()
        if len(set(coords)) != len(coords):
            raise SweepValueError(self.name, ": values must not repeat")

    def coordinate(self) -> list[Any]:
        """Coordinate values: fault labels for ``severity``, numbers otherwise."""
        if self.name == "severity":
            return [fault_label(v) for v in self.values if isinstance(v, CompoundFault)]
        if AXES[self.name].integer:
            return [int(v) for v in self.values if not isinstance(v, CompoundFault)]
        return [float(v) for v in self.values if not isinstance(v, CompoundFault)]

    def to_dict(self) -> dict[str, Any]:
        values = [dataclasses.asdict(v) if isinstance(v, CompoundFault) else v
                  for v in self.values]
        return {"name": self.name, "values": values}


def _apply(params: Parameters, name: str, value: AxisValue) -> Parameters:
    """``params`` with one swept parameter set (:meth:`Parameters.with_values`)."""
    if name == "severity":
        assert isinstance(value, CompoundFault)
        return params.with_fault(value)
    if name not in AXES:
        raise SweepValueError("sweep axis", f" {name!r}: unknown; allowed: {', '.join(AXES)}")
    return params.with_values({name: value})


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: base parameters, settings (with a fixed ``duration_s``), the grid, and the
    upper end of the stored spectra [Hz]. Points run over the grid in C order (the last axis
    fastest). ``kind`` names the figure family (waterfall, indicators, design) for files."""

    base: Parameters
    settings: SolverSettings
    axes: tuple[Axis, ...]
    max_frequency_hz: float = DEFAULT_MAX_FREQUENCY_HZ
    kind: str = "sweep"

    def __post_init__(self) -> None:
        names = [a.name for a in self.axes]
        if not names:
            raise MillvibError("a sweep needs at least one swept parameter")
        if len(set(names)) != len(names):
            raise MillvibError(f"sweep axes {names}: a parameter is swept twice")
        if self.settings.duration_s is None:
            raise MillvibError("sweep settings need a fixed duration_s, so that all spectra "
                               "share one frequency grid (see sweep_settings)")
        if not (math.isfinite(self.max_frequency_hz) and self.max_frequency_hz > 0):
            raise SweepValueError("max_frequency_hz", f" = {self.max_frequency_hz:g}: must "
                                  "be a positive finite frequency in Hz")

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def coordinates(self, index: int) -> dict[str, Any]:
        """The swept values of point ``index``: ``{parameter: value}`` (fault labels)."""
        where = np.unravel_index(index, self.shape)
        return {axis.name: axis.coordinate()[int(k)]
                for axis, k in zip(self.axes, where, strict=True)}

    def describe_point(self, index: int) -> str:
        """Point ``index`` in words: ``speed_rpm = 1200, severity = de3``."""
        return ", ".join(f"{name} = {value:g}" if isinstance(value, float)
                         else f"{name} = {value}"
                         for name, value in self.coordinates(index).items())

    def point(self, index: int) -> Parameters:
        """The exact parameters of point ``index`` (C order over the grid)."""
        params = self.base
        for axis, k in zip(self.axes, np.unravel_index(index, self.shape), strict=True):
            value = axis.values[int(k)]
            try:
                params = _apply(params, axis.name, value)
            except (ValidationError, MillvibError) as exc:
                shown = fault_label(value) if isinstance(value, CompoundFault) else f"{value:g}"
                text = format_validation_error(exc) if isinstance(exc, ValidationError) else (
                    str(exc))
                raise SweepValueError(axis.name, f" value {shown}: {text}") from None
        return params

    def points(self) -> list[Parameters]:
        return [self.point(i) for i in range(self.size)]

    def to_dict(self) -> dict[str, Any]:
        """Everything that determines the results (not ``kind``), as JSON-ready data."""
        return {
            "parts_version": PARTS_VERSION,
            "numerics_revision": NUMERICS_REVISION,
            "millvib_version": __version__,
            "base": dataclasses.asdict(self.base),
            "settings": dataclasses.asdict(self.settings),
            "axes": [a.to_dict() for a in self.axes],
            "max_frequency_hz": self.max_frequency_hz,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @property
    def digest(self) -> str:
        """SHA-256 of :meth:`to_json`: equal digests mean bit-identical results."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()


def sweep_settings(settings: SolverSettings, duration_s: float | None = None,
                   settle_s: float | None = None) -> SolverSettings:
    """``settings`` with a fixed settling time and duration [s]: the given ones, else those
    already set, else settle 0.3 s and a 1.0 s steady window."""
    settle = settle_s if settle_s is not None else settings.settle_s
    settle = DEFAULT_SETTLE_S if settle is None else settle
    duration = duration_s if duration_s is not None else settings.duration_s
    duration = settle + DEFAULT_WINDOW_S if duration is None else duration
    try:
        return dataclasses.replace(settings, duration_s=float(duration), settle_s=float(settle))
    except ValidationError as exc:
        raise MillvibError(format_validation_error(exc)) from None


def make_spec(base: Parameters, settings: SolverSettings,
              grid: Mapping[str, Sequence[AxisValue]] | Sequence[Axis],
              max_frequency_hz: float = DEFAULT_MAX_FREQUENCY_HZ, *, kind: str = "sweep",
              duration_s: float | None = None, settle_s: float | None = None) -> SweepSpec:
    """A spec from a grid ``{name: values}`` (or :class:`Axis` objects), forcing one
    duration and settling time on the settings (see :func:`sweep_settings`); without a given
    or configured settling time, the longest over the grid (:func:`grid_settling_time`)."""
    require_type(base, Parameters, "base", "a millvib.Parameters")
    require_type(settings, SolverSettings, "settings", "a millvib.SolverSettings")
    if not isinstance(grid, Mapping) and not (
            isinstance(grid, Sequence) and not isinstance(grid, str)
            and all(isinstance(a, Axis) for a in grid)):
        raise TypeError(f"grid: expected {{name: values}} (e.g. {{'speed_rpm': [500.0, "
                        f"1000.0]}}) or a list of Axis, got {type(grid).__name__}")
    axes = (tuple(grid) if not isinstance(grid, Mapping)
            else tuple(Axis(name, tuple(values)) for name, values in grid.items()))
    if settle_s is None and settings.settle_s is None:
        settle_s = grid_settling_time(base, axes)
    return SweepSpec(base=base, settings=sweep_settings(settings, duration_s, settle_s),
                     axes=axes, max_frequency_hz=max_frequency_hz, kind=kind)


#: Axes along which the settling time of :func:`millvib.simulate.settling_time` does not
#: change: it depends on the mill, the bearing and the preloads (the operating point under
#: the mean healthy bearing force), not on the speed or the pits.
_SETTLE_INDEPENDENT = ("speed_rpm", "severity")
#: Most grid points :func:`grid_settling_time` evaluates; beyond, the axes' end values.
MAX_SETTLE_PROBES = 256


def grid_settling_time(base: Parameters, axes: Sequence[Axis]) -> float:
    """The longest settling time [s] over the grid, so that every point's steady window
    starts after its preload transient (0.3 s where no point carries a static load)."""
    from millvib.simulate import settling_time

    y0_axis = [a for a in axes if a.name == "preload_y0_mm"]
    if base.operation.preload_y0_mm == 0.0 and not any(
            float(v) != 0.0 for a in y0_axis for v in a.values):  # type: ignore[arg-type]
        return DEFAULT_SETTLE_S  # no point carries a static load: nothing to compute
    reduced = tuple(Axis(a.name, a.values[:1]) if a.name in _SETTLE_INDEPENDENT else a
                    for a in axes)
    if math.prod(len(a.values) for a in reduced) > MAX_SETTLE_PROBES:
        # a large grid (checked against the sweep limits only later): its axes' end values
        reduced = tuple(Axis(a.name, tuple(dict.fromkeys((a.values[0], a.values[-1]))))
                        for a in reduced)
    probe = SweepSpec(base=base, settings=sweep_settings(SolverSettings()), axes=reduced,
                      max_frequency_hz=DEFAULT_MAX_FREQUENCY_HZ)
    return max(settling_time(p) for p in probe.points())
