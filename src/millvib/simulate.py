"""One simulation run: plan the time grid, integrate, and wrap the result.

``simulate(params, settings)`` is the one orchestrator; every command and sweep goes
through it (or through its batched twin in :mod:`millvib.sweep`).
"""

from __future__ import annotations

import threading
import time as _time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from millvib import limits
from millvib.analysis import Indicators, Peak, amplitude_spectrum, fault_lines, indicators
from millvib.analysis import labelled_peaks as _labelled_peaks
from millvib.bearing import kinematics
from millvib.errors import IntegrationError, MillvibError, ResolutionWarning
from millvib.errors import require_count as _require_count
from millvib.errors import require_frequency as _require_frequency
from millvib.errors import require_type as _require
from millvib.integrate import rk4
from millvib.integrate.plan import RK4_STABILITY, RunPlan, event_times, plan_run, run_warnings
from millvib.mill import model
from millvib.operating import (
    DEFAULT_SETTLE_S,
    SETTLE_DECAY,
    natural_frequencies,
    operating_point,
    settling_time,
    slowest_fault_line,
)
from millvib.parameters import Parameters, SolverSettings
from millvib.parameters import require_params as _require_params

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

#: Noise floor: a steady x2 peak-to-peak at or below this fraction of the static deflection
#: scale of the operating point (see :attr:`SimulationResult.noise_floor_m`) is round-off,
#: not vibration.
NOISE_FLOOR_RELATIVE = 1e-9
#: Upper end of the stored spectrum [Hz] (well above f3 = 688 Hz).
SPECTRUM_MAX_HZ = 5000.0


__all__ = [
    "DEFAULT_SETTLE_S", "RK4_STABILITY", "SETTLE_DECAY", "PointResult", "ResolutionWarning",
    "RunPlan",
    "SimulationResult", "check_run", "event_times", "natural_frequencies", "operating_point",
    "plan_run", "plan_runs", "run_many", "run_warnings", "settling_time", "simulate",
    "slowest_fault_line",
    "summarise_window",
]


def _force_chunked(t: Array, u: Array, c: model.ModelConstants, chunk: int = 20000) -> Array:
    out = np.empty_like(t)
    for i in range(0, t.size, chunk):
        out[i : i + chunk] = model.bearing_force_at(t[i : i + chunk], u[i : i + chunk], c)
    return out


def _reference_states(c: model.ModelConstants, plan: RunPlan,
                      progress: Callable[[int], None] | None) -> Array:
    if plan.boundaries is None:
        return rk4.integrate(lambda t, y: model.rhs(t, y, c), np.zeros(6), plan.dt_s,
                             plan.n_steps, progress=progress)
    return rk4.integrate_on(lambda t, y: model.rhs(t, y, c), np.zeros(6), plan,
                            progress=progress)


def integrate_reference(
    c: model.ModelConstants, plan: RunPlan, progress: Callable[[int], None] | None = None
) -> tuple[Array, Array]:
    """Reference path: readable RK4 on the numpy right-hand side. Returns the states
    (n_steps + 1, 6) and the bearing force at each sample (of a recorded plan: what its
    accelerometer records of its integration)."""
    if plan.integration is not None:
        from millvib.integrate.accelerometer import record_run

        m = plan.integration.n_steps / max(plan.n_steps, 1)
        cb = None if progress is None else (lambda k: progress(min(plan.n_steps, int(k / m))))
        states_i, force_i = integrate_reference(c, plan.integration, cb)
        return record_run(plan, states_i, c, force_i)
    states = _reference_states(c, plan, progress)
    t = np.arange(plan.n_steps + 1, dtype=np.float64) * plan.dt_s
    force = _force_chunked(t, states[:, 1] - states[:, 2], c)
    return states, force


def simulate(
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Simulate the mill from rest and return the whole run.

    ``progress(done_steps, total_steps)`` is called now and then during integration.
    """
    params = Parameters() if params is None else params
    settings = SolverSettings() if settings is None else settings
    _require_params(params)
    _require(settings, SolverSettings, "settings", "a millvib.SolverSettings (or None)")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable progress(done, total), got "
                        f"{type(progress).__name__}")
    plan = check_run(params, settings)
    notes = []
    for category, text in run_warnings(params, plan):
        notes.append(text)
        if category is not ResolutionWarning:  # plan_run warned already
            warnings.warn(text, category, stacklevel=2)
    c = model.prepare(params)
    start = _time.perf_counter()
    cb = None if progress is None else (lambda k: progress(k, plan.n_steps))
    if settings.backend == "reference":
        states, force = integrate_reference(c, plan, cb)
    else:
        from millvib.integrate import kernels

        states, force = kernels.integrate_one(c, plan)
    elapsed = _time.perf_counter() - start
    if progress is not None:
        progress(plan.n_steps, plan.n_steps)
    return SimulationResult(params=params, settings=settings, plan=plan, states=states,
                            bearing_force=force, elapsed_s=elapsed, warnings=tuple(notes))


def check_run(params: Parameters, settings: SolverSettings) -> RunPlan:
    """Plan a run and refuse it if it is beyond the work or memory limits of ``settings``
    (``max_steps``, ``max_memory_mb``; see :mod:`millvib.limits`). ``millvib config check``
    and :func:`simulate` both go through it."""
    plan = plan_run(params, settings)
    limits.check_run(plan.n_steps, plan.dt_s, plan.duration_s, settings.max_steps,
                     settings.max_memory_mb)
    return plan


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A whole run: states at t_k = k*dt from rest, bearing force, and derived views.

    Spectra and statistics always use the steady window (the settling part is dropped).
    """

    params: Parameters
    settings: SolverSettings
    plan: RunPlan
    states: Array  #: (n_steps + 1, 6), columns ``STATE_LABELS`` [m, m/s]
    bearing_force: Array  #: F_b at each sample [N]
    elapsed_s: float = float("nan")  #: wall time of the integration [s]
    warnings: tuple[str, ...] = ()  #: why the result may not mean what it seems (see summary)

    @property
    def time(self) -> Array:
        """Sample times [s]."""
        return np.arange(self.states.shape[0], dtype=np.float64) * self.plan.dt_s

    def state(self, name: str) -> Array:
        """One column of the state by its label (x1, x2, x3, v1, v2, v3)."""
        return self.states[:, model.STATE_LABELS.index(name)]

    @cached_property
    def accelerations(self) -> Array:
        """(x1'', x2'', x3'') at each sample from eq. (25), shape (3, n) [m/s^2]."""
        c = model.prepare(self.params)
        a = model.accelerations(self.states[:, :3].T, self.states[:, 3:].T,
                                self.bearing_force, c)
        return np.vstack(a)

    def signal(self, name: str) -> Array:
        """A whole signal: x1..x3, v1..v3, a1..a3 or bearing_force."""
        if not isinstance(name, str):
            raise TypeError(f"name: expected a signal name (str), got {type(name).__name__}")
        if name in model.STATE_LABELS:
            return self.state(name)
        if name in ("a1", "a2", "a3"):
            return self.accelerations[int(name[1]) - 1]
        if name == "bearing_force":
            return self.bearing_force
        raise MillvibError(f"signal = {name!r}: allowed x1..x3, v1..v3, a1..a3, bearing_force")

    def steady(self, name: str = "x2") -> Array:
        """The steady-window part of a signal."""
        p = self.plan
        return self.signal(name)[p.n_settle : p.n_settle + p.n_window]

    @property
    def frequencies(self) -> kinematics.CharacteristicFrequencies:
        return kinematics.characteristic_frequencies(
            self.params.bearing, self.params.operation.speed_rpm
        )

    @cached_property
    def natural_frequencies_hz(self) -> Array:
        """Natural frequencies at the run's operating point [Hz]."""
        return natural_frequencies(self.params)

    @cached_property
    def noise_floor_m(self) -> float:
        """x2 peak-to-peak at or below which the response is round-off [m]:
        ``NOISE_FLOOR_RELATIVE`` (1e-9) of the static deflection scale g * sum_j |Q_j|, the
        x2 - x3 deflection the roller loads at the preload would give if they all acted
        together (g the static compliance between work roll and chock; default: 3e-5 m, so
        the floor is 3e-14 m). Zero without a preload."""
        op = operating_point(self.params)
        return NOISE_FLOOR_RELATIVE * op.compliance_m_per_n * op.load_scale_n

    @property
    def vibration(self) -> bool:
        """Whether the work roll moves above the noise floor in the steady window."""
        x = self.steady("x2")
        return bool(np.max(x) - np.min(x) > self.noise_floor_m)

    def spectrum(self, name: str = "x2", max_frequency_hz: float | None = SPECTRUM_MAX_HZ
                 ) -> tuple[Array, Array]:
        """Amplitude spectrum of the steady part of a signal: (frequency [Hz], amplitude)."""
        _require_frequency(max_frequency_hz, "max_frequency_hz")
        return amplitude_spectrum(self.steady(name), self.plan.dt_s, max_frequency_hz)

    def indicators(self, name: str = "a2") -> Indicators:
        """Peak, RMS, crest factor, kurtosis of the steady part (default work-roll
        acceleration)."""
        return indicators(self.steady(name))

    def lines(self) -> dict[str, float]:
        fr = self.frequencies
        return fault_lines(fr.f_axis, fr.bpfo, fr.bpfi, self.natural_frequencies_hz)

    def peaks(self, count: int = 10, name: str = "x2") -> list[Peak]:
        """The ``count`` largest labelled peaks of the spectrum of a steady signal; none when
        the run does not vibrate (x2 at or below :attr:`noise_floor_m`: round-off peaks are
        no fault lines)."""
        count = _require_count(count, "count")
        self.signal(name)
        if count == 0 or not self.vibration:
            return []
        f, a = self.spectrum(name)
        return _labelled_peaks(f, a, self.lines(), count=count)

    def displacement(self, name: str = "x2") -> dict[str, float]:
        """Mean and peak-to-peak of a steady displacement [m]."""
        x = self.steady(name)
        return {"mean_m": float(x.mean()), "p2p_m": float(x.max() - x.min())}

    def summary(self, peaks: int = 10) -> dict[str, Any]:
        """The run's headline numbers (the JSON of ``millvib simulate``). ``vibration`` is
        false when the steady x2 peak-to-peak is at or below ``noise_floor_m`` (then
        ``peaks`` is empty); ``warnings`` holds the text of every warning of the run."""
        peaks = _require_count(peaks, "peaks")
        vibration = self.vibration
        return {
            "speed_rpm": self.params.operation.speed_rpm,
            "severity": self.params.fault.label,
            "dt_s": self.plan.dt_s,
            "integration_steps": self.plan.integration_steps,
            "duration_s": self.plan.duration_s,
            "settle_s": self.plan.settle_s,
            "backend": self.settings.backend,
            "elapsed_s": self.elapsed_s,
            **self.scalars(),
            "vibration": vibration,
            "noise_floor_m": self.noise_floor_m,
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "peaks": [p.as_dict("amplitude_m") for p in self.peaks(peaks)],
            "warnings": list(self.warnings),
        }

    def scalars(self) -> dict[str, float]:
        """The steady x2 mean and peak-to-peak and the a2 indicators under their JSON names
        (``x2_mean_m``, ``x2_p2p_m``, ``a2_peak_m_s2``, ``a2_rms_m_s2``, ``a2_crest``,
        ``a2_kurtosis``; docs/file-format.md)."""
        d, a = self.displacement(), self.indicators()
        return {"x2_mean_m": d["mean_m"], "x2_p2p_m": d["p2p_m"], "a2_peak_m_s2": a.peak,
                "a2_rms_m_s2": a.rms, "a2_crest": a.crest, "a2_kurtosis": a.kurtosis}

    def to_xarray(self) -> xr.Dataset:
        """The whole run as an xarray Dataset (see :mod:`millvib.io`)."""
        from millvib.io import result_to_dataset

        return result_to_dataset(self)

    def plot(self, path: str | None = None, max_frequency_hz: float = 1000.0) -> Figure:
        """Fig. 5 pair: work-roll displacement against time and its labelled spectrum."""
        from millvib.plotting.run import plot_run

        _require_frequency(max_frequency_hz, "max_frequency_hz", optional=False)
        fig = plot_run(self.to_xarray(), self.peaks(8), max_frequency_hz=max_frequency_hz)
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig

    def __repr__(self) -> str:
        """One line: the run and its headline numbers (not the arrays)."""
        d = self.displacement()
        return (f"<SimulationResult {self.params.fault.label or 'custom'} at "
                f"{self.params.operation.speed_rpm:g} r/min: {self.plan.n_steps} steps of "
                f"{self.plan.dt_s:.3g} s, {self.settings.backend} backend, x2 p2p "
                f"{d['p2p_m']:.3e} m, a2 rms {self.indicators().rms:.3g} m/s^2>")

    def _repr_html_(self) -> str:
        """A short summary table for notebooks: the run, the indicators, the largest lines."""
        import html

        s = self.summary(peaks=5)
        rows = [("fault", html.escape(str(s["severity"]))),
                ("speed [r/min]", f"{s['speed_rpm']:g}"),
                ("time step [s]", f"{s['dt_s']:.4g}"),
                ("simulated / discarded [s]", f"{s['duration_s']:.4g} / {s['settle_s']:.4g}"),
                ("backend", html.escape(str(s["backend"]))),
                ("x2 mean / peak-to-peak [m]", f"{s['x2_mean_m']:.4g} / {s['x2_p2p_m']:.4g}"),
                ("a2 peak / RMS [m/s²]", f"{s['a2_peak_m_s2']:.4g} / {s['a2_rms_m_s2']:.4g}"),
                ("crest factor / kurtosis", f"{s['a2_crest']:.4g} / {s['a2_kurtosis']:.4g}"),
                ("largest x2 lines", ", ".join(
                    f"{p['frequency_hz']:.1f} Hz ({html.escape(p['label'] or '?')})"
                    for p in s["peaks"]) or "none")]
        body = "".join(f"<tr><th style='text-align:left'>{k}</th><td>{v}</td></tr>"
                       for k, v in rows)
        return f"<table><caption>millvib run</caption>{body}</table>"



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

    if settings.backend == "fast":
        from millvib.integrate import kernels

        return kernels.map_batch([model.prepare(p) for p in points], plans, reduce,
                                 threads=threads, cancel=cancel)
    out: list[PointResult] = []
    for p, plan in zip(points, plans, strict=True):
        c = model.prepare(p)
        try:
            states, force = integrate_reference(c, plan)
        except IntegrationError as exc:
            exc.run_index = len(out)  # as the fast batch names it
            raise
        window = slice(plan.n_settle, plan.n_settle + plan.n_window)
        _, a2, _ = model.accelerations(states[window, :3].T, states[window, 3:].T,
                                       force[window], c)
        out.append(reduce(len(out), states[window, 1], a2))
    return out
