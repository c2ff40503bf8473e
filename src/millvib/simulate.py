"""One simulation run: plan the time grid, integrate, and wrap the result.

``simulate(params, settings)`` is the one orchestrator; every command and sweep goes
through it (or through its batched twin in :mod:`millvib.sweep`).
"""

from __future__ import annotations

import dataclasses
import time as _time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from millvib import limits
from millvib.analysis import Indicators, Peak, amplitude_spectrum, fault_lines, indicators
from millvib.analysis import labelled_peaks as _labelled_peaks
from millvib.bearing import kinematics
from millvib.errors import MillvibError, ResolutionWarning, is_real
from millvib.errors import require_count as _require_count
from millvib.errors import require_frequency as _require_frequency
from millvib.errors import require_type as _require
from millvib.integrate.batch import (
    SPECTRUM_MAX_HZ,
    PointResult,
    plan_runs,
    run_many,
    summarise_window,
)
from millvib.integrate.engines import engine, integrate_reference
from millvib.integrate.plan import RK4_STABILITY, RunPlan, event_times, plan_run, run_warnings
from millvib.mill import model
from millvib.mill.structure import OperatingPoint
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
from millvib.runup.profile import SpeedProfile
from millvib.runup.result import KIND as RUNUP_KIND
from millvib.runup.result import RunupViews

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

#: Noise floor: a steady x2 peak-to-peak at or below this fraction of the static deflection
#: scale of the operating point (see :attr:`SimulationResult.noise_floor_m`) is round-off,
#: not vibration.
NOISE_FLOOR_RELATIVE = 1e-9


__all__ = [
    "DEFAULT_SETTLE_S", "RK4_STABILITY", "SETTLE_DECAY", "PointResult", "ResolutionWarning",
    "RunPlan",
    "SimulationResult", "SpeedProfile", "check_run", "check_runup", "event_times",
    "integrate_reference", "natural_frequencies", "operating_point",
    "plan_run", "plan_runs", "plan_runup", "run_many", "run_up", "run_warnings",
    "settling_time", "simulate", "slowest_fault_line",
    "summarise_window",
]


Speed = float | SpeedProfile


def simulate(
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    speed: Speed | None = None,
) -> SimulationResult:
    """Simulate the mill from rest and return the whole run.

    ``speed`` is the roll speed [r/min]: a number (a constant speed: ``params`` at that
    speed), a :class:`~millvib.runup.SpeedProfile` (a run-up or coast-down: the fault, mill
    and bearing of ``params`` along the profile, over the profile's duration with nothing
    discarded; see :func:`plan_runup`), or None (``params.operation.speed_rpm``). One result
    type either way; a run along a profile has the run-up views (``speed_rpm``, ``track``,
    ``order_analysis``, ...), and its summary, Dataset and figures are those of a run-up.

    ``progress(done_steps, total_steps)`` is called now and then during integration.
    """
    params = Parameters() if params is None else params
    settings = SolverSettings() if settings is None else settings
    _require_params(params)
    _require(settings, SolverSettings, "settings", "a millvib.SolverSettings (or None)")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable progress(done, total), got "
                        f"{type(progress).__name__}")
    if isinstance(speed, SpeedProfile):
        plan = check_runup(params, speed, settings)
        return _run(params, settings, plan, (), speed, progress)
    if speed is not None:
        if not is_real(speed):
            raise TypeError(f"speed: expected a roll speed [r/min] (a number) or a "
                            f"millvib.runup.SpeedProfile, got {type(speed).__name__}")
        params = params.with_speed(float(speed))
    op = operating_point(params)
    plan = check_run(params, settings, op)
    notes = []
    for category, text in run_warnings(params, plan):
        notes.append(text)
        if category is not ResolutionWarning:  # plan_run warned already
            warnings.warn(text, category, stacklevel=2)
    return _run(params, settings, plan, tuple(notes), None, progress, op)


def _run(params: Parameters, settings: SolverSettings, plan: RunPlan, notes: tuple[str, ...],
         profile: SpeedProfile | None, progress: Callable[[int, int], None] | None,
         op: OperatingPoint | None = None) -> SimulationResult:
    """Integrate a planned run with the engine of ``settings.backend`` (looked up once) and
    wrap it: the model constants are derived here once, at the profile's first speed for a
    run-up, and handed to the engine and the result."""
    integrator = engine(settings.backend, "settings.backend")
    schedule = None
    if profile is None:
        c = model.prepare(params)
    else:
        c = model.prepare(params.with_speed(float(profile.speed_rpm[0])))
        schedule = profile.schedule(params.bearing)
    cb = None if progress is None else (lambda k: progress(k, plan.n_steps))
    start = _time.perf_counter()
    try:
        states, force = integrator.integrate_one(c, plan, schedule, cb)
    except MemoryError:
        if profile is None:
            raise
        raise MillvibError(f"the run-up ({plan.n_steps:.3g} steps of {plan.dt_s:.3g} s) does "
                           "not fit in memory; give a shorter profile, a lower top speed or a "
                           "larger settings.dt_s (settings.max_memory_mb is the limit checked "
                           "before starting)") from None
    elapsed = _time.perf_counter() - start
    if progress is not None:
        progress(plan.n_steps, plan.n_steps)
    return SimulationResult(params=params, settings=settings, plan=plan, states=states,
                            bearing_force=force, elapsed_s=elapsed, warnings=notes,
                            profile=profile, constants=c, operating=op)


def run_up(params: Parameters | None, profile: SpeedProfile,
           settings: SolverSettings | None = None,
           progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """``simulate(params, settings, speed=profile)``, with ``progress(simulated_s, total_s)``
    in seconds of simulated time."""
    params = Parameters() if params is None else params
    settings = SolverSettings() if settings is None else settings
    _require(params, Parameters, "params", "a millvib.Parameters (or None)")
    _require(profile, SpeedProfile, "profile", "a millvib.runup.SpeedProfile (e.g. "
                 "SpeedProfile.ramp(100.0, 2300.0, ramp_s=30.0))")
    _require(settings, SolverSettings, "settings", "a millvib.SolverSettings (or None)")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable progress(simulated_s, total_s), got "
                        f"{type(progress).__name__}")
    plan = check_runup(params, profile, settings)
    seconds = None if progress is None else (
        lambda k, n: progress(k * plan.dt_s, plan.duration_s))
    return _run(params, settings, plan, (), profile, seconds)


def check_run(params: Parameters, settings: SolverSettings,
              op: OperatingPoint | None = None) -> RunPlan:
    """Plan a run and refuse it if it is beyond the work or memory limits of ``settings``
    (``max_steps``, ``max_memory_mb``; see :mod:`millvib.limits`). ``millvib config check``
    and :func:`simulate` both go through it. ``op``: the operating point of ``params`` when
    the caller has it."""
    plan = plan_run(params, settings, op=op)
    limits.check_run(*_work(plan), plan.duration_s, settings.max_steps, settings.max_memory_mb)
    return plan


def _work(plan: RunPlan) -> tuple[int, float]:
    """What a run's limits count: the samples of its integration (every internal sample of
    the accelerometer is integrated to and held) and their interval [s]."""
    grid = plan if plan.integration is None else plan.integration
    return grid.n_steps, grid.dt_s


def plan_runup(params: Parameters, profile: SpeedProfile, settings: SolverSettings) -> RunPlan:
    """The time grid of a run along ``profile``: the resolution rule of :func:`plan_run` at
    the profile's highest speed (the shortest pit passages), over the whole profile with no
    settling part: samples t_k = k*dt for k = 0..n_steps, n_steps*dt = the profile's duration
    (or a user dt_s, with n_steps = round(duration/dt_s)); ``settings.duration_s`` and
    ``settings.settle_s`` are ignored. A varying speed keeps a fixed step (the largest the
    rule allows, ``plan_run(..., fixed_step=True)``): the event times of the constant-speed
    stepping are not in closed form there. A constant-speed profile gets the event-aligned
    steps of a steady run, so it is a steady run with ``settle_s = 0``. The roll and cage
    angles are the integrals of the profile's speeds (eqs. 4, 22, 23;
    :class:`millvib.mill.model.SpeedSchedule`)."""
    top = params.with_speed(profile.max_rpm)
    flat = dataclasses.replace(settings, duration_s=profile.duration_s, settle_s=0.0)
    constant = bool(np.all(np.asarray(profile.speed_rpm) == profile.max_rpm))
    return plan_run(top, flat, fixed_step=not constant)


#: What a refused run-up advises by default (the Python arguments of :func:`run_up`).
RUNUP_ADVICE = ("give a shorter profile (its duration), a lower top speed or a larger "
                "settings.dt_s, or raise")


def check_runup(params: Parameters, profile: SpeedProfile, settings: SolverSettings,
                advice: str = RUNUP_ADVICE) -> RunPlan:
    """Plan a run-up and refuse it, before anything is integrated, beyond the run limits of
    ``settings`` (``max_steps``, ``max_memory_mb``, as for a steady run; the memory counted
    with :data:`millvib.limits.RUNUP_BYTES_PER_SAMPLE`, the run-up's analyses included).
    ``advice`` names what to change (ending in "raise")."""
    plan = plan_runup(params, profile, settings)
    limits.check_run(*_work(plan), plan.duration_s, settings.max_steps,
                     settings.max_memory_mb, advice=advice,
                     bytes_per_sample=limits.RUNUP_BYTES_PER_SAMPLE, what_run="the run-up")
    return plan


@dataclass(frozen=True, eq=False)
class SimulationResult(RunupViews):
    """A whole run: states at t_k = k*dt from rest, bearing force, and derived views.

    Spectra and statistics always use the steady window (the settling part is dropped).
    A run along a speed profile (``profile`` set: a run-up) has no settling part; its
    summary, Dataset, figure and repr are those of a run-up, and it has the run-up views of
    :class:`millvib.runup.result.RunupViews` (speed, roll angle, spectrogram, order analysis,
    tracked lines).
    """

    params: Parameters
    settings: SolverSettings
    plan: RunPlan
    states: Array  #: (n_steps + 1, 6), columns ``STATE_LABELS`` [m, m/s]
    bearing_force: Array  #: F_b at each sample [N]
    elapsed_s: float = float("nan")  #: wall time of the integration [s]
    warnings: tuple[str, ...] = ()  #: why the result may not mean what it seems (see summary)
    profile: SpeedProfile | None = None  #: the speed profile of a run-up; None: constant speed
    #: the model constants the run integrated (derived once per run; None: from ``params``)
    constants: model.ModelConstants | None = field(default=None, repr=False)
    #: the operating point of a constant-speed run (derived once per run; None: from params)
    operating: OperatingPoint | None = field(default=None, repr=False)

    @property
    def kind(self) -> str:
        """The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`): ``run``, or
        ``runup`` along a speed profile."""
        return "run" if self.profile is None else RUNUP_KIND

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
        c = model.prepare(self.params) if self.constants is None else self.constants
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
        return natural_frequencies(self.params, self.operating)

    @cached_property
    def noise_floor_m(self) -> float:
        """x2 peak-to-peak at or below which the response is round-off [m]:
        ``NOISE_FLOOR_RELATIVE`` (1e-9) of the static deflection scale g * sum_j |Q_j|, the
        x2 - x3 deflection the roller loads at the preload would give if they all acted
        together (g the static compliance between work roll and chock; default: 3e-5 m, so
        the floor is 3e-14 m). Zero without a preload."""
        op = operating_point(self.params) if self.operating is None else self.operating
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
        ``peaks`` is empty); ``warnings`` holds the text of every warning of the run. A
        run-up's summary is the JSON of ``millvib runup`` (``peaks`` unused)."""
        peaks = _require_count(peaks, "peaks")
        if self.profile is not None:
            return self.runup_summary()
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

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``millvib simulate --json`` (:meth:`summary` with its defaults); of
        ``millvib runup --json`` along a speed profile."""
        return self.summary()

    def to_xarray(self, **analysis: float) -> xr.Dataset:
        """The whole run as an xarray Dataset (see :mod:`millvib.io`); a run-up's is
        :meth:`runup_dataset` (``analysis``: its ``window_s``, ``max_frequency_hz``,
        ``max_order``)."""
        if self.profile is not None:
            return self.runup_dataset(**analysis)
        if analysis:
            raise TypeError(f"to_xarray: {', '.join(analysis)} apply to a run-up only")
        from millvib.io import result_to_dataset

        return result_to_dataset(self)

    def plot(self, path: str | None = None, max_frequency_hz: float = 1000.0) -> Figure:
        """Fig. 5 pair: work-roll displacement against time and its labelled spectrum; for a
        run-up its figures: speed-frequency map, order spectra, tracked lines."""
        _require_frequency(max_frequency_hz, "max_frequency_hz", optional=False)
        if self.profile is not None:
            from millvib.plotting.runup import plot_runup

            fig = plot_runup(self.to_xarray())
        else:
            from millvib.plotting.run import plot_run

            fig = plot_run(self.to_xarray(), self.peaks(8), max_frequency_hz=max_frequency_hz)
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig

    def __repr__(self) -> str:
        """One line: the run and its headline numbers (not the arrays)."""
        if self.profile is not None:
            return (f"<SimulationResult {self.params.fault.label or 'custom'} along "
                    f"{self.profile.describe()}: {self.plan.n_steps} steps of "
                    f"{self.plan.dt_s:.3g} s, {self.settings.backend} backend>")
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
