"""Planning a sweep: every point's time grid, the shared frequency grid, and the work bounds.

Before anything runs, :func:`plan_sweep` estimates the work of the whole sweep and refuses
one beyond these documented limits (each can be raised with an argument of
:func:`plan_sweep`, or on the command line with ``--max-points``, ``--max-steps`` and
``--max-memory``):

* :data:`MAX_POINTS` = 100,000 points in the grid (the paper's largest sweep has 221);
* :data:`MAX_TOTAL_STEPS` = 2e10 integration steps over all points (the paper's 221-speed
  waterfall needs about 7e7);
* :data:`MAX_MEMORY_BYTES` = 8 GiB of estimated memory: the result arrays (points x bins of
  the spectra, and the per-point scalars) plus the arrays of the runs in progress at once
  (the whole state history of a reference run, the steady windows of a fast one).

The message of a refusal gives the estimate, the limit and how to raise it.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.errors import MillvibError
from millvib.integrate.engines import engine
from millvib.parameters import Parameters
from millvib.simulate import ResolutionWarning, RunPlan, plan_runs
from millvib.sweep.spec import SweepSpec, SweepValueError

Array = NDArray[np.float64]

#: Most points of one sweep (``max_points``).
MAX_POINTS = 100_000
#: Most integration steps of one sweep, summed over its points (``max_steps``).
MAX_TOTAL_STEPS = 20_000_000_000
#: Most estimated memory of one sweep [bytes] (``max_memory_bytes``).
MAX_MEMORY_BYTES = 8 * 2**30
#: Bytes held per time step by a reference run: states (6), force, time and the
#: accelerations of the window, float64.
REFERENCE_BYTES_PER_STEP = 8 * 16
#: Bytes held per window sample by a fast run: the x2 and a2 windows and the FFT buffers.
FAST_BYTES_PER_SAMPLE = 8 * 6
#: Bytes of the per-point scalars in the result (eight columns) and in its part file.
SCALAR_BYTES_PER_POINT = 8 * 8


@dataclass(frozen=True)
class WorkEstimate:
    """The size of a sweep: points, integration steps, and memory [bytes]."""

    points: int
    total_steps: int
    memory_bytes: int

    def describe(self) -> str:
        return (f"{self.points:,} point{'s' if self.points != 1 else ''}, "
                f"{self.total_steps:.3g} integration steps, about "
                f"{_size(self.memory_bytes)} of memory")


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """Every point's parameters and time grid, and the shared frequency grid [Hz]."""

    spec: SweepSpec
    points: tuple[Parameters, ...]
    plans: tuple[RunPlan, ...]
    frequency_hz: Array
    request_max_hz: float  #: the frequency handed to run_many: half a bin above the last kept
    estimate: WorkEstimate | None = None

    @property
    def n_bins(self) -> int:
        return int(self.frequency_hz.size)

    @property
    def window_s(self) -> float:
        return self.plans[0].window_s

    @property
    def steps(self) -> list[int]:
        return [p.n_steps for p in self.plans]


def _too_big(what: str, estimate: WorkEstimate, limit: str, parameter: str) -> MillvibError:
    return SweepValueError(parameter, f" = {limit}: this sweep needs {what} "
                           f"({estimate.describe()}); raise {parameter} to run it anyway, or "
                           "sweep fewer points, a shorter duration or a lower speed")


def estimate_work(spec: SweepSpec, plans: tuple[RunPlan, ...], n_bins: int,
                  concurrent: int | None = None) -> WorkEstimate:
    """Points, total steps and memory [bytes] of running ``plans`` with ``concurrent`` runs
    at once (default: the cores)."""
    at_once = max(1, concurrent or os.cpu_count() or 1)
    if engine(spec.settings.backend, "settings.backend").batched:  # the windows only
        per_run = [p.n_window * FAST_BYTES_PER_SAMPLE for p in plans]
    else:  # whole runs
        per_run = [(p.n_steps + 1) * REFERENCE_BYTES_PER_STEP for p in plans]
    running = sum(sorted(per_run, reverse=True)[:at_once])
    result = spec.size * (n_bins * 8 + SCALAR_BYTES_PER_POINT)
    return WorkEstimate(points=spec.size, total_steps=sum(p.n_steps for p in plans),
                        memory_bytes=int(running + 2 * result))


def plan_sweep(spec: SweepSpec, *, max_points: int = MAX_POINTS,
               max_steps: float = MAX_TOTAL_STEPS,
               max_memory_bytes: float = MAX_MEMORY_BYTES,
               concurrent: int | None = None) -> SweepPlan:
    """Build and plan every point (which validates them all before anything runs), fix the
    shared frequency grid (bins k/window_s up to ``spec.max_frequency_hz``) and refuse a
    sweep beyond the work bounds (see the module docstring)."""
    if spec.size > max_points:
        rough = WorkEstimate(spec.size, 0, spec.size * SCALAR_BYTES_PER_POINT)
        raise SweepValueError("max_points", f" = {max_points:,}: this sweep has "
                              f"{spec.size:,} points ({' x '.join(map(str, spec.shape))} over "
                              f"{', '.join(spec.dims)}); raise max_points to run it anyway, "
                              f"or sweep fewer values (at least {_size(rough.memory_bytes)} "
                              "for the results alone)")
    points = spec.points()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ResolutionWarning)
        plans = tuple(plan_runs(points, spec.settings))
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
        raise SweepValueError("max_frequency_hz", f" = {spec.max_frequency_hz:g}: below the "
                              f"first bin {df:g} Hz of the {first.window_s:g} s steady window; "
                              f"allowed: >= {df:g}")
    nyquist = min(0.5 / p.dt_s for p in plans)
    if any(p.n_window // 2 + 1 < n_bins for p in plans):
        raise SweepValueError("max_frequency_hz", f" = {spec.max_frequency_hz:g}: above the "
                              f"Nyquist frequency {nyquist:.6g} Hz of the coarsest time step; "
                              f"allowed: <= {nyquist:.6g}")
    estimate = estimate_work(spec, plans, n_bins, concurrent)
    if estimate.total_steps > max_steps:
        raise _too_big(f"{estimate.total_steps:.3g} steps", estimate, f"{max_steps:.3g}",
                       "max_steps")
    if estimate.memory_bytes > max_memory_bytes:
        raise _too_big(f"{_size(estimate.memory_bytes)}", estimate,
                       _size(max_memory_bytes), "max_memory_bytes")
    freq = np.fft.rfftfreq(first.n_window, first.dt_s)
    return SweepPlan(spec=spec, points=tuple(points), plans=plans,
                     frequency_hz=np.asarray(freq[:n_bins], dtype=float),
                     request_max_hz=(n_bins - 0.5) * df, estimate=estimate)
