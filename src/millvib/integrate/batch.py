"""Many runs of one settings at once, each reduced to what a sweep keeps of it
(:class:`PointResult`: the steady x2 spectrum, its mean and peak-to-peak and the a2
indicators); the fast engine runs them as one batch on a thread pool. :func:`run_many` is
re-exported by :mod:`millvib.simulate`."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.analysis import Indicators, amplitude_spectrum, indicators
from millvib.errors import MillvibError
from millvib.errors import require_type as _require
from millvib.integrate.engines import engine
from millvib.integrate.plan import RunPlan, plan_run
from millvib.mill import model
from millvib.parameters import Parameters, SolverSettings
from millvib.parameters import require_params as _require_params

Array = NDArray[np.float64]

#: Upper end of the stored spectrum [Hz] (well above f3 = 688 Hz).
SPECTRUM_MAX_HZ = 5000.0


@dataclass(frozen=True, eq=False)
class PointResult:
    """What a sweep keeps of one run: the x2 spectrum of the steady window up to
    ``max_frequency_hz``, the steady x2 mean and peak-to-peak, and the a2 indicators."""

    frequency_hz: Array
    amplitude: Array  #: x2 amplitude spectrum [m]
    x2_mean_m: float  #: steady x2 mean [m]
    x2_p2p_m: float  #: steady x2 peak-to-peak [m]
    indicators: Indicators  #: of steady a2 [m/s^2]
    dt_s: float
    n_steps: int


def summarise_window(x2: Array, a2: Array, plan: RunPlan, max_frequency_hz: float | None
                     ) -> PointResult:
    """Reduce the steady-window x2 and a2 of a run to a :class:`PointResult`."""
    f, amp = amplitude_spectrum(x2, plan.dt_s, max_frequency_hz)
    return PointResult(frequency_hz=f, amplitude=amp, x2_mean_m=float(np.mean(x2)),
                       x2_p2p_m=float(np.max(x2) - np.min(x2)), indicators=indicators(a2),
                       dt_s=plan.dt_s, n_steps=plan.n_steps)


def plan_runs(points: Sequence[Parameters], settings: SolverSettings) -> list[RunPlan]:
    """``plan_run(p, settings)`` for every point; many event-aligned plans are built on all
    cores (numpy on arrays of ~1e5 steps releases the GIL)."""
    if len(points) > 8 and settings.dt_s is None:
        from concurrent.futures import ThreadPoolExecutor

        from millvib.integrate import kernels

        with ThreadPoolExecutor(max_workers=kernels.default_threads()) as pool:
            return list(pool.map(lambda p: plan_run(p, settings), points))
    return [plan_run(p, settings) for p in points]


def run_many(
    points: list[Parameters],
    settings: SolverSettings,
    max_frequency_hz: float | Sequence[float] | None = SPECTRUM_MAX_HZ,
    threads: int | None = None,
    *,
    plans: Sequence[RunPlan] | None = None,
    on_result: Callable[[int, PointResult], None] | None = None,
    cancel: threading.Event | None = None,
) -> list[PointResult]:
    """Run every parameter set with the same settings and reduce each to a
    :class:`PointResult`. The fast backend integrates the runs as one batch on ``threads``
    threads (default: all cores), each window reduced in the thread that produced it, so only
    the runs in progress are held in memory.

    ``max_frequency_hz`` is one upper end of the stored spectra [Hz], one per point, or
    None (the whole spectrum).
    ``plans`` are the runs' plans when the caller has them already (``plan_run(p,
    settings)`` for each point, or plans of other settings: then ``settings`` only chooses
    the backend); ``on_result(i, result)`` is called as each run finishes (in
    the thread that ran it); once ``cancel`` is set, runs not yet started are skipped (fast
    backend; their entries are None). A run that diverges raises
    :class:`~millvib.errors.IntegrationError` with ``run_index``, its place in ``points``."""
    if isinstance(points, Parameters | str | bytes) or not isinstance(points, Sequence):
        raise TypeError(f"points: expected a list of millvib.Parameters, got "
                        f"{type(points).__name__}")
    _require(settings, SolverSettings, "settings", "a millvib.SolverSettings")
    for i, p in enumerate(points):
        _require_params(p, f"points[{i}]")
    if plans is not None:
        if len(plans) != len(points):
            raise MillvibError(f"run_many: {len(plans)} plans for {len(points)} points")
        plans = list(plans)
    else:
        plans = plan_runs(points, settings)
    top: list[float | None]
    if max_frequency_hz is None or isinstance(max_frequency_hz, (int, float)):
        top = [max_frequency_hz] * len(points)  # None: the whole spectrum
    else:
        top = [float(f) for f in max_frequency_hz]
        if len(top) != len(points):
            raise MillvibError(f"run_many: {len(top)} frequencies for {len(points)} points")

    def reduce(i: int, x2: Array, a2: Array) -> PointResult:
        result = summarise_window(x2, a2, plans[i], top[i])
        if on_result is not None:
            on_result(i, result)
        return result

    return engine(settings.backend, "settings.backend").map_batch(
        [model.prepare(p) for p in points], plans, reduce, threads=threads, cancel=cancel)


__all__ = ["SPECTRUM_MAX_HZ", "PointResult", "plan_runs", "run_many", "summarise_window"]
