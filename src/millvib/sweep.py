"""Parameter sweeps: a spec, its execution with resume, and the result as an xarray Dataset.

A :class:`SweepSpec` is a base :class:`~millvib.parameters.Parameters`, one
:class:`~millvib.parameters.SolverSettings` and a grid over any of ``speed_rpm``,
``severity``, ``rollers``, ``contact_angle_deg``, ``preload_y0_mm`` and ``preload_z0_mm``.
Every point is built from the base with :func:`dataclasses.replace`, so it is exactly
traceable. All points share one total duration and settling time, hence one steady-window
length and one frequency grid of their spectra.

:func:`run_sweep` hands chunks of points to :func:`millvib.simulate.run_many`: locally (a
process pool over points for the reference backend, in-process batches for the fast
backend) or on an existing dask.distributed cluster. With a parts folder each finished run is
stored durably (one ``.npz`` per point, written atomically and keyed by the point's index and
the spec's digest) before it is reported done, so a sweep killed at any moment resumes where
it stopped and gives bit-identical arrays.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import re
import threading
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import scipy.fft
from numpy.typing import NDArray
from pydantic import ValidationError

from millvib import __version__
from millvib.analysis import Indicators
from millvib.errors import MillvibError, format_validation_error
from millvib.parameters import (
    INNER_SERIES,
    PRESETS,
    SEVERITIES,
    CompoundFault,
    Parameters,
    SolverSettings,
)
from millvib.simulate import (
    DEFAULT_SETTLE_S,
    PointResult,
    ResolutionWarning,
    RunPlan,
    plan_run,
    run_many,
)

if TYPE_CHECKING:
    import xarray as xr

Array = NDArray[np.float64]

#: Steady-window length of a sweep when no duration is given [s] (1 Hz spectral bins).
DEFAULT_WINDOW_S = 1.0
#: Upper end of the spectra a sweep keeps, unless the user sets another [Hz].
DEFAULT_MAX_FREQUENCY_HZ = 1000.0
#: Most values one swept parameter may take (a guard against typing mistakes).
MAX_AXIS_VALUES = 100_000
#: Layout version of the parts files; part of the spec digest.
PARTS_VERSION = 1

AxisName = Literal["speed_rpm", "severity", "rollers", "contact_angle_deg", "preload_y0_mm",
                   "preload_z0_mm"]
AxisValue = float | int | str | CompoundFault


@dataclass(frozen=True)
class AxisInfo:
    """What a swept parameter is: its unit, its long name, and the parameter it sets."""

    units: str
    long_name: str
    integer: bool = False


#: The parameters a sweep can vary, in the order they are documented.
AXES: dict[str, AxisInfo] = {
    "speed_rpm": AxisInfo("r/min", "roll speed n"),
    "severity": AxisInfo("1", "compound fault (preset name, or outer width/inner semi-axes "
                              "a/b [mm])"),
    "rollers": AxisInfo("1", "number of rollers Z", integer=True),
    "contact_angle_deg": AxisInfo("deg", "contact angle alpha"),
    "preload_y0_mm": AxisInfo("mm", "initial horizontal contact deformation y0"),
    "preload_z0_mm": AxisInfo("mm", "initial axial contact deformation z0"),
}

_RANGE_FORMS = ("START:STOP:STEP or START:STOP (STOP included, START <= STOP, STEP > 0, "
                "default 1), "
                "a single value, or a comma-separated list of these")


# --------------------------------------------------------------------------- range parsing


def _refuse(flag: str, text: str, why: str, allowed: str) -> MillvibError:
    return MillvibError(f"{flag} = {text!r}: {why}; allowed: {allowed}")


def _number(part: str, flag: str, text: str, allowed: str) -> Decimal:
    try:
        value = Decimal(part.strip())
    except InvalidOperation:
        raise _refuse(flag, text, f"{part.strip()!r} is not a number", allowed) from None
    if not value.is_finite():
        raise _refuse(flag, text, f"{part.strip()!r} is not a finite number", allowed)
    return value


def _decimal_range(item: str, flag: str, text: str, allowed: str) -> list[Decimal]:
    parts = item.split(":")
    if len(parts) > 3:
        raise _refuse(flag, text, f"{item!r} has more than two ':'", allowed)
    nums = [_number(p, flag, text, allowed) for p in parts]
    if len(nums) == 1:
        return nums
    start, stop = nums[0], nums[1]
    step = nums[2] if len(nums) == 3 else Decimal(1)
    if step <= 0:
        raise _refuse(flag, text, f"step {parts[2].strip()} must be > 0", allowed)
    if stop < start:
        raise _refuse(flag, text, f"stop {parts[1].strip()} is below start {parts[0].strip()}",
                      allowed)
    count = int((stop - start) / step) + 1
    if count > MAX_AXIS_VALUES:
        raise _refuse(flag, text, f"{count} values, more than {MAX_AXIS_VALUES}", allowed)
    return [start + k * step for k in range(count)]


def _items(text: str, flag: str, allowed: str) -> list[str]:
    if not text.strip():
        raise _refuse(flag, text, "empty", allowed)
    items = [item.strip() for item in text.split(",")]
    if any(not item for item in items):
        raise _refuse(flag, text, "empty item in the list", allowed)
    return items


def _no_repeats(values: Sequence[Any], shown: Sequence[str], flag: str, text: str,
                allowed: str) -> None:
    seen: set[Any] = set()
    for value, name in zip(values, shown, strict=True):
        if value in seen:
            raise _refuse(flag, text, f"{name} appears twice", allowed)
        seen.add(value)
    if len(values) > MAX_AXIS_VALUES:
        raise _refuse(flag, text, f"{len(values)} values, more than {MAX_AXIS_VALUES}", allowed)


def parse_range(text: str, flag: str = "--values", integer: bool = False,
                example: str = "100:2300:10") -> tuple[float, ...] | tuple[int, ...]:
    """Values from ``"start:stop:step"`` (stop included), ``"start:stop"`` (step 1), a single
    value, or a comma-separated list of these, computed exactly in decimal arithmetic
    (``"10:14:0.5"`` gives 10.0, 10.5, ..., 14.0). ``integer`` refuses non-integers.
    Malformed text raises a one-line :class:`MillvibError` naming ``flag``."""
    kind = "integers" if integer else "numbers"
    allowed = f"{kind} as {_RANGE_FORMS}, e.g. {example}"
    values: list[Decimal] = []
    for item in _items(text, flag, allowed):
        values.extend(_decimal_range(item, flag, text, allowed))
    if integer:
        for v in values:
            if v != v.to_integral_value():
                raise _refuse(flag, text, f"{v} is not an integer", allowed)
        ints = tuple(int(v) for v in values)
        _no_repeats(ints, [str(v) for v in ints], flag, text, allowed)
        return ints
    floats = tuple(float(v) for v in values)
    _no_repeats(floats, [f"{v:g}" for v in floats], flag, text, allowed)
    return floats


_SEVERITY_FORMS = (f"presets {', '.join(PRESETS)}; ranges of one series such as de1:de6, "
                   "in1:in6 or de1:de6:2; explicit sizes OUTER/A/B in mm (outer pit width, "
                   "inner semi-axes along the roller and the raceway), e.g. 2/2.5/3.5; or a "
                   "comma-separated list of these")


def _fault_from_sizes(item: str, flag: str, text: str) -> CompoundFault:
    parts = item.split("/")
    if len(parts) != 3:
        raise _refuse(flag, text, f"{item!r} must give three sizes OUTER/A/B", _SEVERITY_FORMS)
    sizes = [float(_number(p, flag, text, _SEVERITY_FORMS)) for p in parts]
    try:
        return CompoundFault(outer_width_mm=sizes[0], inner_axial_mm=sizes[1],
                             inner_circumferential_mm=sizes[2],
                             label="/".join(f"{s:g}" for s in sizes))
    except ValidationError as exc:
        raise MillvibError(f"{flag} = {text!r}: {format_validation_error(exc)}") from None


def _preset_level(name: str, flag: str, text: str) -> tuple[str, int]:
    key = name.strip().lower()
    if key in SEVERITIES or key in INNER_SERIES:
        return key[:2], int(key[2:])
    raise _refuse(flag, text, f"unknown severity {name.strip()!r}", _SEVERITY_FORMS)


def parse_severities(text: str, flag: str = "--severities") -> tuple[CompoundFault, ...]:
    """Faults from presets (``"de3"``), ranges within one series (``"de1:de6"``,
    ``"in2:in6:2"``), explicit sizes ``"OUTER/A/B"`` [mm], or a comma-separated list of these.
    Each fault's label is its preset name or its sizes; labels must not repeat."""
    faults: list[CompoundFault] = []
    for item in _items(text, flag, _SEVERITY_FORMS):
        if "/" in item:
            faults.append(_fault_from_sizes(item, flag, text))
            continue
        if item.strip().lower() == "healthy":
            faults.append(CompoundFault.preset("healthy"))
            continue
        parts = item.split(":")
        if len(parts) > 3:
            raise _refuse(flag, text, f"{item!r} has more than two ':'", _SEVERITY_FORMS)
        if len(parts) == 1:
            series, level = _preset_level(parts[0], flag, text)
            faults.append(CompoundFault.preset(f"{series}{level}"))
            continue
        series, first = _preset_level(parts[0], flag, text)
        series_stop, last = _preset_level(parts[1], flag, text)
        if series_stop != series:
            raise _refuse(flag, text, f"{item!r} mixes the {series} and {series_stop} series",
                          _SEVERITY_FORMS)
        step = 1
        if len(parts) == 3:
            step_text = parts[2].strip()
            if not step_text.isdigit() or int(step_text) <= 0:
                raise _refuse(flag, text, f"step {step_text!r} must be an integer > 0",
                              _SEVERITY_FORMS)
            step = int(step_text)
        if last < first:
            raise _refuse(flag, text, f"stop {parts[1].strip()} is below start "
                          f"{parts[0].strip()}", _SEVERITY_FORMS)
        faults.extend(CompoundFault.preset(f"{series}{k}") for k in range(first, last + 1, step))
    labels = [fault_label(f) for f in faults]
    _no_repeats(labels, labels, flag, text, _SEVERITY_FORMS)
    return tuple(faults)


def fault_label(fault: CompoundFault) -> str:
    """The coordinate value of a fault: its label, else its sizes ``outer/a/b`` [mm]."""
    if fault.label:
        return fault.label
    return f"{fault.outer_width_mm:g}/{fault.inner_axial_mm:g}/{fault.inner_circumferential_mm:g}"


# --------------------------------------------------------------------------- the spec


def _as_int(value: Any) -> int:
    return int(value)


def _as_float(value: Any) -> float:
    return float(value)


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its name (a key of :data:`AXES`), its values in sweep order, and
    the command-line flag they came from (named in error messages). Severity values are
    :class:`~millvib.parameters.CompoundFault` objects or the text :func:`parse_severities`
    reads (``"de3"``, ``"2/2.5/3.5"``)."""

    name: str
    values: tuple[AxisValue, ...]
    flag: str | None = None

    def __post_init__(self) -> None:
        if self.name not in AXES:
            raise MillvibError(f"sweep axis {self.name!r}: unknown; allowed: {', '.join(AXES)}")
        if not self.values:
            raise MillvibError(f"{self.label}: no values to sweep")
        if self.name == "severity":
            faults: list[CompoundFault] = []
            for v in self.values:
                if isinstance(v, str):  # a preset name or sizes OUTER/A/B
                    faults.extend(parse_severities(v, self.label))
                elif isinstance(v, CompoundFault):
                    faults.append(v)
                else:
                    raise MillvibError(f"{self.label}: severity values must be preset names "
                                       "or CompoundFault objects")
            object.__setattr__(self, "values", tuple(faults))
        elif AXES[self.name].integer:
            if not all(isinstance(v, int | np.integer) and not isinstance(v, bool)
                       for v in self.values):
                raise MillvibError(f"{self.label}: values must be integers")
            # One spelling of every value, so that equal grids give equal digests.
            object.__setattr__(self, "values", tuple(_as_int(v) for v in self.values))
        else:
            if not all(isinstance(v, int | float | np.integer | np.floating)
                       and not isinstance(v, bool) and math.isfinite(_as_float(v))
                       for v in self.values):
                raise MillvibError(f"{self.label}: values must be finite numbers")
            object.__setattr__(self, "values", tuple(_as_float(v) for v in self.values))
        coords = self.coordinate()
        if len(set(coords)) != len(coords):
            raise MillvibError(f"{self.label}: values must not repeat")

    @property
    def label(self) -> str:
        """The flag if known, else the axis name (for messages)."""
        return self.flag or self.name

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
    """``params`` with one swept parameter set, via :func:`dataclasses.replace`."""
    op, bearing = params.operation, params.bearing
    if name == "severity":
        assert isinstance(value, CompoundFault)
        return dataclasses.replace(params, fault=value)
    assert not isinstance(value, CompoundFault)
    if name == "speed_rpm":
        return dataclasses.replace(
            params, operation=dataclasses.replace(op, speed_rpm=float(value)))
    if name == "preload_y0_mm":
        return dataclasses.replace(
            params, operation=dataclasses.replace(op, preload_y0_mm=float(value)))
    if name == "preload_z0_mm":
        return dataclasses.replace(
            params, operation=dataclasses.replace(op, preload_z0_mm=float(value)))
    if name == "rollers":
        return dataclasses.replace(params, bearing=dataclasses.replace(bearing, rollers=int(value)))
    if name == "contact_angle_deg":
        return dataclasses.replace(
            params, bearing=dataclasses.replace(bearing, contact_angle_deg=float(value)))
    raise MillvibError(f"sweep axis {name!r}: unknown; allowed: {', '.join(AXES)}")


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
            raise MillvibError(f"--max-frequency = {self.max_frequency_hz:g}: must be a "
                               "positive finite frequency in Hz")

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def point(self, index: int) -> Parameters:
        """The exact parameters of point ``index`` (C order over the grid)."""
        params = self.base
        for axis, k in zip(self.axes, np.unravel_index(index, self.shape), strict=True):
            value = axis.values[int(k)]
            try:
                params = _apply(params, axis.name, value)
            except ValidationError as exc:
                shown = fault_label(value) if isinstance(value, CompoundFault) else f"{value:g}"
                raise MillvibError(f"{axis.label} value {shown}: "
                                   f"{format_validation_error(exc)}") from None
        return params

    def points(self) -> list[Parameters]:
        return [self.point(i) for i in range(self.size)]

    def to_dict(self) -> dict[str, Any]:
        """Everything that determines the results (not ``kind``), as JSON-ready data."""
        return {
            "parts_version": PARTS_VERSION,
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
    duration and settling time on the settings (see :func:`sweep_settings`)."""
    axes = (tuple(grid) if not isinstance(grid, Mapping)
            else tuple(Axis(name, tuple(values)) for name, values in grid.items()))
    return SweepSpec(base=base, settings=sweep_settings(settings, duration_s, settle_s),
                     axes=axes, max_frequency_hz=max_frequency_hz, kind=kind)


# --------------------------------------------------------------------------- planning


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """Every point's parameters and time grid, and the shared frequency grid [Hz]."""

    spec: SweepSpec
    points: tuple[Parameters, ...]
    plans: tuple[RunPlan, ...]
    frequency_hz: Array
    request_max_hz: float  #: the frequency handed to run_many: half a bin above the last kept

    @property
    def n_bins(self) -> int:
        return int(self.frequency_hz.size)

    @property
    def window_s(self) -> float:
        return self.plans[0].window_s

    @property
    def steps(self) -> list[int]:
        return [p.n_steps for p in self.plans]


def plan_sweep(spec: SweepSpec) -> SweepPlan:
    """Build and plan every point (which validates them all before anything runs) and fix
    the shared frequency grid: bins k/window_s up to ``spec.max_frequency_hz``."""
    points = spec.points()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ResolutionWarning)
        plans = tuple(plan_run(p, spec.settings) for p in points)
    coarse = [w for w in caught if issubclass(w.category, ResolutionWarning)]
    for w in caught:
        if not issubclass(w.category, ResolutionWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if coarse:
        more = f" (and {len(coarse) - 1} more points)" if len(coarse) > 1 else ""
        warnings.warn(f"{coarse[0].message}{more}", ResolutionWarning, stacklevel=2)
    first = plans[0]
    for plan in plans:
        if not math.isclose(plan.window_s, first.window_s, rel_tol=1e-9):
            raise MillvibError(  # pragma: no cover - the fixed duration rules this out
                f"steady windows differ ({plan.window_s:g} s and {first.window_s:g} s)")
    df = 1.0 / first.window_s
    n_bins = math.floor(spec.max_frequency_hz / df + 1e-6) + 1
    if n_bins < 2:
        raise MillvibError(f"--max-frequency = {spec.max_frequency_hz:g}: below the first "
                           f"bin {df:g} Hz of the {first.window_s:g} s steady window; allowed: "
                           f">= {df:g}")
    nyquist = min(0.5 / p.dt_s for p in plans)
    if any(p.n_window // 2 + 1 < n_bins for p in plans):
        raise MillvibError(f"--max-frequency = {spec.max_frequency_hz:g}: above the Nyquist "
                           f"frequency {nyquist:.6g} Hz of the coarsest time step; allowed: "
                           f"<= {nyquist:.6g}")
    freq = scipy.fft.rfftfreq(first.n_window, first.dt_s)
    return SweepPlan(spec=spec, points=tuple(points), plans=plans,
                     frequency_hz=np.asarray(freq[:n_bins], dtype=float),
                     request_max_hz=(n_bins - 0.5) * df)


def _run_chunk(points: list[Parameters], settings: SolverSettings, max_frequency_hz: float,
               threads: int | None = None) -> list[PointResult]:
    """Run one chunk of points (in a worker process, on a dask worker, or here); ``threads``
    bounds the fast backend's threads (1 on dask, whose workers run tasks side by side)."""
    with warnings.catch_warnings():
        # Reported once for the whole sweep by plan_sweep.
        warnings.simplefilter("ignore", ResolutionWarning)
        return run_many(points, settings, max_frequency_hz, threads=threads)


def _conform(result: PointResult, plan: SweepPlan, index: int) -> PointResult:
    """Check a run's spectrum against the shared grid and keep its first ``n_bins`` bins."""
    n = plan.n_bins
    f = np.asarray(result.frequency_hz)
    if f.size < n or not np.allclose(f[:n], plan.frequency_hz, rtol=1e-9, atol=0.0):
        raise MillvibError(  # pragma: no cover - guarded by plan_sweep
            f"run {index}: its spectrum does not share the sweep's frequency grid")
    return dataclasses.replace(result, frequency_hz=plan.frequency_hz,
                               amplitude=np.asarray(result.amplitude[:n], dtype=float))


# --------------------------------------------------------------------------- parts (resume)

_PART_NAME = re.compile(r"[0-9a-f]{16}-[0-9]{7,}\.npz")
_SCALARS = ("x2_mean", "p2p", "peak", "rms", "crest", "kurtosis", "dt_s")


def parts_folder(out: str | os.PathLike[str]) -> Path:
    """The folder of finished runs beside an output file: ``<out>.parts``."""
    return Path(f"{os.fspath(out)}.parts")


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not every file system can sync a folder
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(path: Path, write: Callable[[Any], None]) -> None:
    """Write through ``write(file)`` into a temporary file beside ``path``, flush it to disk,
    then rename it over ``path`` and sync the folder."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


class PartStore:
    """Finished runs of one sweep, one ``<digest16>-<index>.npz`` each, in ``folder``.

    ``open`` takes an exclusive lock (one sweep writes a folder at a time), removes parts of
    any other spec (reporting how many) and returns the finished runs of this one.
    """

    MANIFEST = "sweep.json"
    LOCK = ".lock"

    def __init__(self, folder: str | os.PathLike[str], spec: SweepSpec, n_bins: int) -> None:
        self.folder = Path(folder)
        self.spec = spec
        self.digest = spec.digest
        self.n_bins = n_bins
        self._lock: Any = None

    def _name(self, index: int) -> str:
        return f"{self.digest[:16]}-{index:07d}.npz"

    def finished(self) -> list[Path]:
        """Part files of this spec."""
        prefix = self._name(0).rsplit("-", 1)[0] + "-"
        return [p for p in self._ours() if p.name.startswith(prefix)]

    def _ours(self) -> list[Path]:
        """Part files of any spec (``<16 hex digits>-<index>.npz``)."""
        return sorted(p for p in self.folder.glob("*.npz") if _PART_NAME.fullmatch(p.name))

    def open(self, notify: Callable[[str], None] | None = None) -> dict[int, PointResult]:
        """Create or lock the folder and load this spec's finished runs."""
        say = notify or (lambda _msg: None)
        if self.folder.exists() and not self.folder.is_dir():
            raise MillvibError(f"parts folder {str(self.folder)!r} exists and is not a folder")
        self.folder.mkdir(exist_ok=True)
        self._acquire()
        for tmp in self.folder.glob(".*.tmp"):  # left by a run killed while writing
            tmp.unlink(missing_ok=True)
        manifest = self.folder / self.MANIFEST
        previous = None
        if manifest.exists():
            try:
                previous = json.loads(manifest.read_text(encoding="utf-8")).get("digest")
            except (OSError, ValueError, AttributeError):
                previous = None
        stale = [p for p in self._ours() if not p.name.startswith(self.digest[:16] + "-")]
        if stale or (previous is not None and previous != self.digest):
            for p in stale:
                p.unlink(missing_ok=True)
            say(f"{self.folder}: discarded {len(stale)} finished run"
                f"{'s' if len(stale) != 1 else ''} of a different sweep (parameters, settings "
                "or grid changed); starting fresh")
        self._write_manifest()
        done: dict[int, PointResult] = {}
        bad = 0
        for path in self._ours():
            index = int(path.stem.split("-")[1])
            result = self._load(path, index)
            if result is None:
                path.unlink(missing_ok=True)
                bad += 1
            else:
                done[index] = result
        if bad:
            say(f"{self.folder}: removed {bad} unreadable part file{'s' if bad != 1 else ''}")
        return done

    def _acquire(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return
        fh = open(self.folder / self.LOCK, "a+b")  # held until close()
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise MillvibError(f"{str(self.folder)!r} is in use by another running millvib "
                               "sweep; wait for it or stop it") from None
        self._lock = fh

    def _load(self, path: Path, index: int) -> PointResult | None:
        try:
            with np.load(path, allow_pickle=False) as data:
                if str(data["digest"]) != self.digest or int(data["index"]) != index:
                    return None
                amplitude = np.array(data["amplitude"], dtype=float)
                scalars = np.array(data["scalars"], dtype=float)
                n_steps = int(data["n_steps"])
        except (OSError, ValueError, KeyError, EOFError):
            return None
        if (index >= self.spec.size or amplitude.shape != (self.n_bins,)
                or scalars.shape != (len(_SCALARS),)):
            return None
        s = dict(zip(_SCALARS, (float(v) for v in scalars), strict=True))
        return PointResult(
            frequency_hz=np.empty(0), amplitude=amplitude, x2_mean=s["x2_mean"], p2p=s["p2p"],
            indicators=Indicators(peak=s["peak"], rms=s["rms"], crest=s["crest"],
                                  kurtosis=s["kurtosis"]),
            dt_s=s["dt_s"], n_steps=n_steps)

    def save(self, index: int, result: PointResult) -> None:
        """Store one finished run durably (atomic rename after fsync)."""
        ind = result.indicators
        scalars = np.array([result.x2_mean, result.p2p, ind.peak, ind.rms, ind.crest,
                            ind.kurtosis, result.dt_s], dtype=float)
        _write_atomic(self.folder / self._name(index), lambda fh: np.savez(
            fh, digest=np.array(self.digest), index=np.array(index),
            amplitude=np.asarray(result.amplitude, dtype=float), scalars=scalars,
            n_steps=np.array(result.n_steps)))

    def recreate(self) -> None:
        """Make the folder again (with its parents) after it vanished, and lock it."""
        self.close()
        self.folder.mkdir(parents=True, exist_ok=True)
        self._acquire()
        self._write_manifest()

    def _write_manifest(self) -> None:
        _write_atomic(self.folder / self.MANIFEST, lambda fh: fh.write(json.dumps(
            {"digest": self.digest, "spec": self.spec.to_dict()}, indent=1).encode()))

    def close(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def remove(self) -> None:
        """Delete this store's files and the folder (after the result is written)."""
        for p in [*self._ours(), self.folder / self.MANIFEST, self.folder / self.LOCK]:
            p.unlink(missing_ok=True)
        self.close()
        with contextlib.suppress(OSError):
            self.folder.rmdir()


# --------------------------------------------------------------------------- execution


@dataclass(frozen=True)
class SweepProgress:
    """How far a sweep is: runs done of total, and the same weighted by time steps."""

    done: int
    total: int
    done_steps: int
    total_steps: int
    resumed: int  #: runs that were already finished when this execution started


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by the user; ``kept`` finished runs are stored in ``folder``."""

    def __init__(self, kept: int, total: int, folder: Path | None) -> None:
        super().__init__(f"{kept} of {total} runs kept")
        self.kept, self.total, self.folder = kept, total, folder


Chunks = list[list[int]]
Runner = Iterator[tuple[list[int], list[PointResult]]]


def _chunks(todo: list[int], steps: Sequence[int], size: int) -> Chunks:
    """Pending points, longest runs first, in chunks of ``size``."""
    order = sorted(todo, key=lambda i: (-steps[i], i))
    return [order[k : k + size] for k in range(0, len(order), size)]


def _worker_init(parent_pid: int, abort: Any) -> None:
    """Worker processes ignore Ctrl-C (the parent handles it) and exit when the parent
    dies or asks them to stop."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            if abort.wait(0.2) or os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="millvib-watchdog", daemon=True).start()


def _run_local(chunks: Chunks, points: Sequence[Parameters], settings: SolverSettings,
               max_hz: float, workers: int) -> Runner:
    if workers <= 1 or len(chunks) <= 1:
        for chunk in chunks:
            yield chunk, _run_chunk([points[i] for i in chunk], settings, max_hz)
        return
    ctx = multiprocessing.get_context("spawn")
    abort = ctx.Event()
    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=ctx,
                               initializer=_worker_init, initargs=(os.getpid(), abort))
    try:
        pending: dict[Future[list[PointResult]], list[int]] = {
            pool.submit(_run_chunk, [points[i] for i in chunk], settings, max_hz): chunk
            for chunk in chunks
        }
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: pending[f][0]):
                chunk = pending.pop(fut)
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    raise MillvibError(
                        "a worker process ended abruptly (out of memory, or killed); finished "
                        "runs are kept, run the same command again to resume") from None
                yield chunk, result
    except BaseException:
        abort.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def connect_dask(scheduler: str | None = None, scheduler_file: str | os.PathLike[str] | None
                 = None, timeout_s: float = 20.0) -> Any:
    """A dask.distributed Client of an existing cluster (address or scheduler file)."""
    if (scheduler is None) == (scheduler_file is None):
        raise MillvibError("give exactly one of --scheduler ADDRESS and --scheduler-file FILE")
    from distributed import Client

    try:
        if scheduler_file is not None:
            if not Path(scheduler_file).is_file():
                raise MillvibError(f"--scheduler-file = {os.fspath(scheduler_file)!r}: no such "
                                   "file (written by 'dask scheduler --scheduler-file FILE')")
            return Client(scheduler_file=os.fspath(scheduler_file), timeout=timeout_s)
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError) as exc:
        if isinstance(exc, MillvibError):
            raise
        which = (f"--scheduler = {scheduler!r}" if scheduler is not None
                 else f"--scheduler-file = {os.fspath(scheduler_file or '')!r}")
        raise MillvibError(f"{which}: cannot connect to the dask scheduler: "
                           f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                           ) from None


def _run_dask(chunks: Chunks, points: Sequence[Parameters], settings: SolverSettings,
              max_hz: float, client: Any, digest: str) -> Runner:
    from distributed import as_completed

    futures = {}
    for chunk in chunks:
        key = f"millvib-sweep-{digest[:16]}-{chunk[0]:07d}"
        fut = client.submit(_run_chunk, [points[i] for i in chunk], settings, max_hz, 1,
                            key=key, pure=False)
        futures[fut.key] = (fut, chunk)
    try:
        for fut in as_completed([f for f, _ in futures.values()]):
            yield futures[fut.key][1], fut.result()
    except BaseException:
        client.cancel([f for f, _ in futures.values()])
        raise


def default_chunk_size(backend: str, where: Literal["local", "dask"]) -> int:
    """Points per chunk: 1 for the reference backend (the pool spreads points), a batch of
    several per core for the fast backend (it parallelises inside a batch)."""
    if backend == "reference":
        return 1
    return max(1, 2 * (os.cpu_count() or 1)) if where == "local" else 8


def run_sweep(
    spec: SweepSpec,
    *,
    parts: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    client: Any = None,
    progress: Callable[[SweepProgress], None] | None = None,
    notify: Callable[[str], None] | None = None,
    plan: SweepPlan | None = None,
) -> xr.Dataset:
    """Run every point of ``spec`` and return the result Dataset.

    ``parts`` is a folder for finished runs (resume; see :class:`PartStore`); ``workers``
    the local processes for the reference backend (default: all cores; they are spawned, so
    a script that calls this needs the ``if __name__ == "__main__":`` guard); ``client`` a
    dask.distributed Client to run the chunks on instead (see :func:`connect_dask`).
    ``progress`` is called after each stored run, ``notify`` with one-line messages.
    A KeyboardInterrupt ends as :class:`SweepInterrupted` with the count of kept runs.
    """
    plan = plan_sweep(spec) if plan is None else plan
    n = spec.size
    steps = plan.steps
    results: list[PointResult | None] = [None] * n
    store = None if parts is None else PartStore(parts, spec, plan.n_bins)
    try:
        if store is not None:
            for index, result in store.open(notify).items():
                results[index] = dataclasses.replace(result, frequency_hz=plan.frequency_hz)
        todo = [i for i in range(n) if results[i] is None]
        resumed = n - len(todo)
        if resumed and notify is not None:
            notify(f"resuming: {resumed} of {n} runs already finished in {parts}")
        where: Literal["local", "dask"] = "local" if client is None else "dask"
        size = chunk_size or default_chunk_size(spec.settings.backend, where)
        chunks = _chunks(todo, steps, max(1, size))
        done_steps = sum(steps[i] for i in range(n) if results[i] is not None)
        total_steps = sum(steps)
        done = resumed
        if progress is not None:
            progress(SweepProgress(done, n, done_steps, total_steps, resumed))
        if client is None:
            nworkers = workers if workers is not None else (os.cpu_count() or 1)
            if spec.settings.backend != "reference":
                nworkers = 1  # the fast backend parallelises inside each chunk
            runner = _run_local(chunks, plan.points, spec.settings, plan.request_max_hz,
                                nworkers)
        else:
            runner = _run_dask(chunks, plan.points, spec.settings, plan.request_max_hz,
                               client, spec.digest)
        try:
            for chunk, chunk_results in runner:
                for index, raw in zip(chunk, chunk_results, strict=True):
                    result = _conform(raw, plan, index)
                    if store is not None:
                        _store(store, index, result, results, notify)
                    results[index] = result
                    done += 1
                    done_steps += steps[index]
                    if progress is not None:
                        progress(SweepProgress(done, n, done_steps, total_steps, resumed))
        except KeyboardInterrupt:
            # Count what is on disk: the interrupt may land between storing a part and
            # recording it in memory.
            kept = (sum(r is not None for r in results) if store is None
                    else len(store.finished()))
            raise SweepInterrupted(kept, n, None if store is None else store.folder) from None
        finally:
            close = getattr(runner, "close", None)
            if close is not None:
                close()
    finally:
        if store is not None:
            store.close()
    return assemble(plan, [r for r in results if r is not None])


def _store(store: PartStore, index: int, result: PointResult,
           results: Sequence[PointResult | None], notify: Callable[[str], None] | None) -> None:
    """Save one finished run. A vanished parts folder (or output folder) is recreated and
    every finished run stored again; any other failure to write (a full disk) stops the
    sweep with one line saying how many runs are kept for the resume."""
    try:
        try:
            store.save(index, result)
        except FileNotFoundError:
            if store.folder.exists():
                raise
            store.recreate()
            kept = [(i, r) for i, r in enumerate(results) if r is not None]
            for i, r in kept:
                store.save(i, r)
            store.save(index, result)
            if notify is not None:
                notify(f"{store.folder} vanished during the sweep; recreated it and stored "
                       f"the {len(kept) + 1} finished runs again")
    except OSError as exc:
        kept_n = len(store.finished()) if store.folder.is_dir() else 0
        raise MillvibError(
            f"cannot store a finished run in {str(store.folder)!r}: "
            f"{exc.strerror or exc}; {kept_n} of {store.spec.size} runs are kept there; "
            "fix the cause and run the same command again to resume") from None


def run_to_file(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    **kwargs: Any,
) -> tuple[xr.Dataset, Path]:
    """:func:`run_sweep` with parts in ``<out>.parts``, then write ``out`` atomically
    (NetCDF .nc or zarr .zarr) and remove the parts. Returns the Dataset and the path."""
    from millvib.io import write_dataset

    parts = parts_folder(out)
    ds = run_sweep(spec, parts=parts, **kwargs)
    path = write_dataset(ds, out)
    PartStore(parts, spec, 0).remove()
    return ds, path


# --------------------------------------------------------------------------- the result

_PER_RUN: dict[str, tuple[str, str]] = {
    "p2p": ("m", "peak-to-peak of the steady work roll displacement x2"),
    "mean": ("m", "mean of the steady work roll displacement x2"),
    "peak": ("m/s^2", "peak of the steady work roll acceleration, max|a2 - mean|"),
    "rms": ("m/s^2", "RMS of the steady work roll acceleration (mean removed)"),
    "crest": ("1", "crest factor of the steady work roll acceleration, peak/RMS"),
    "kurtosis": ("1", "kurtosis (Pearson, normal = 3) of the steady work roll acceleration"),
    "dt_s": ("s", "integration time step"),
    "n_steps": ("1", "number of integration steps from rest"),
}


def reference_lines(params: Parameters) -> dict[str, Any]:
    """Data for waterfall plots: the slopes of f_axis, BPFO and BPFI against speed
    [Hz per r/min] and the natural frequencies of the mill structure [Hz]."""
    from millvib.bearing.kinematics import characteristic_frequencies
    from millvib.simulate import natural_frequencies

    fr = characteristic_frequencies(params.bearing, 1.0)
    return {
        "slopes_hz_per_rpm": {"f_axis": fr.f_axis, "BPFO": fr.bpfo, "BPFI": fr.bpfi},
        "natural_frequencies_hz": [float(f) for f in
                                   natural_frequencies(params)],
    }


def assemble(plan: SweepPlan, results: Sequence[PointResult]) -> xr.Dataset:
    """The sweep as a Dataset: ``amplitude`` over (swept dims..., frequency_hz), the per-run
    scalars over the swept dims, coordinates with units, provenance in the attributes."""
    import xarray as xr

    from millvib.io import provenance_attrs

    spec = plan.spec
    if len(results) != spec.size:
        raise MillvibError(f"{len(results)} results for {spec.size} points")
    shape, dims = spec.shape, spec.dims
    amplitude = np.stack([np.asarray(r.amplitude, dtype=float) for r in results])
    columns: dict[str, Any] = {
        "p2p": [r.p2p for r in results],
        "mean": [r.x2_mean for r in results],
        "peak": [r.indicators.peak for r in results],
        "rms": [r.indicators.rms for r in results],
        "crest": [r.indicators.crest for r in results],
        "kurtosis": [r.indicators.kurtosis for r in results],
        "dt_s": [r.dt_s for r in results],
        "n_steps": [r.n_steps for r in results],
    }
    data_vars: dict[str, Any] = {
        "amplitude": (
            (*dims, "frequency_hz"), amplitude.reshape((*shape, plan.n_bins)),
            {"units": "m", "long_name": "work roll displacement amplitude spectrum (steady "
             "window, Hann, single-sided peak)"},
        ),
    }
    for name, values in columns.items():
        units, long_name = _PER_RUN[name]
        dtype = np.int64 if name == "n_steps" else np.float64
        data_vars[name] = (dims, np.asarray(values, dtype=dtype).reshape(shape),
                           {"units": units, "long_name": long_name})
    coords: dict[str, Any] = {
        "frequency_hz": ("frequency_hz", plan.frequency_hz,
                         {"units": "Hz", "long_name": "frequency"}),
    }
    for axis in spec.axes:
        info = AXES[axis.name]
        # Labels as variable-length strings (fixed-width ones have no zarr v3 spec).
        values = np.asarray(axis.coordinate(),
                            dtype=object if axis.name == "severity" else None)
        coords[axis.name] = (axis.name, values,
                             {"units": info.units, "long_name": info.long_name})
        if axis.name == "severity":
            faults = [v for v in axis.values if isinstance(v, CompoundFault)]
            for field, units, long_name in (
                ("outer_width_mm", "mm", "outer pit width b"),
                ("inner_axial_mm", "mm", "inner pit semi-axis a (along the roller)"),
                ("inner_circumferential_mm", "mm", "inner pit semi-axis b (along the raceway)"),
            ):
                coords[field] = ("severity", np.array([getattr(f, field) for f in faults]),
                                 {"units": units, "long_name": long_name})
            coords["inner_area_mm2"] = ("severity",
                                        np.array([f.inner_area_mm2 for f in faults]),
                                        {"units": "mm^2", "long_name": "inner pit area S"})
    if "speed_rpm" not in dims:
        coords["speed_rpm"] = ((), spec.base.operation.speed_rpm,
                               {"units": "r/min", "long_name": "roll speed n"})
    ds = xr.Dataset(data_vars, coords=coords)
    attrs = provenance_attrs(spec.base, spec.settings)
    lines = reference_lines(spec.base)
    attrs.update({
        "sweep_kind": spec.kind,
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


def largest_near(ds: xr.Dataset, frequency_hz: float, rel_width: float = 0.05
                 ) -> dict[str, Any] | None:
    """The largest amplitude within ``frequency_hz`` * (1 +- ``rel_width``) over the whole
    sweep: its amplitude [m], frequency [Hz] and swept coordinates; None when out of range."""
    f = ds["frequency_hz"].values
    half = max(rel_width * frequency_hz, float(f[1] - f[0]) if f.size > 1 else 0.0)
    band = (f >= frequency_hz - half) & (f <= frequency_hz + half)
    if not band.any():
        return None
    amp = ds["amplitude"].isel(frequency_hz=np.flatnonzero(band))
    values = amp.values
    where = np.unravel_index(int(np.nanargmax(values)), values.shape)
    out: dict[str, Any] = {"amplitude_m": float(values[where])}
    for dim, k in zip(amp.dims, where, strict=True):
        out[str(dim)] = amp[dim].values[int(k)].item()
    return out
