"""The run plan: the output grid of a run and the integration steps that reach it.

Output samples are at t_k = k*dt_s for k = 0..n_steps (a uniform grid: spectra and the
time-domain indicators are taken on it). The integrator steps on its own boundaries
(:attr:`RunPlan.boundaries`): a sample is either one of them or lies inside a step and is
read from the step's continuous extension (dense output); see :func:`plan_run` for the rule
and the theory document ("Numerics") for why.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from millvib import limits
from millvib.bearing import faults, kinematics
from millvib.errors import (
    MillvibError,
    MillvibWarning,
    NoMotionWarning,
    ResolutionWarning,
    ShortWindowWarning,
)
from millvib.errors import require_type as _require
from millvib.integrate.accelerometer import MIN_OVERSAMPLE, OVERSAMPLE, Accelerometer
from millvib.integrate.events import EVENT, SUBSTEP, event_boundaries
from millvib.mill.structure import OperatingPoint
from millvib.operating import (
    natural_frequencies,
    operating_point,
    settling_time,
    slowest_fault_line,
)
from millvib.parameters import Parameters, SolverSettings
from millvib.parameters import require_params as _require_params

Array = NDArray[np.float64]

#: Revision of the stepping rule and the integrator's arithmetic, raised whenever the same
#: parameters and settings give different numbers; part of the digests of stored sweeps and
#: calibrations, so that results of an earlier revision are computed again, not reused.
NUMERICS_REVISION = 3
#: Stability limit of classical RK4 on the imaginary axis, |lambda*dt| <= 2*sqrt(2).
RK4_STABILITY = 2.0 * math.sqrt(2.0)
#: A stage on an event boundary (:attr:`RunPlan.nudge`) is evaluated this fraction of its
#: step inside the step, so that it sees the force of the step's own side of the jump [-].
EVENT_NUDGE = 1e-7
#: Output samples per highest natural period, per unit of steps_per_period: the output grid
#: has 2*steps_per_period samples a period; a fixed step is the output interval, and it
#: also takes twice the event-aligned resolution over the pits (it straddles their events):
#: at most (pit passage)/(2*steps_per_event).
FIXED_FACTOR = 2
#: Off the pits, event-aligned steps take COARSE_STEPS equal steps per COARSE_SAMPLES output
#: intervals (2 per 3: 1.5 dt, so 4/3*steps_per_period steps a period; two steps a two-
#: sample interval lose about 3e-4 of the a2 RMS to RK4's damping of the resonant modes).
COARSE_SAMPLES, COARSE_STEPS = 3, 2


@dataclass(frozen=True, eq=False)
class RunPlan:
    """The time grid of one run.

    Samples are at t_k = k*dt_s for k = 0..n_steps; the steady window is the ``n_window``
    samples from index ``n_settle`` on, so its length is exactly ``window_s`` = n_window*dt_s
    and its spectrum has bins every 1/window_s Hz. Without ``boundaries`` the integrator
    steps from sample to sample (a fixed step dt_s); with them it steps from boundary to
    boundary (increasing times [s], from 0 to duration_s), ``kinds`` says which boundary
    is which sample (see :data:`EVENT`, :data:`SUBSTEP`), ``nudge`` which boundaries are on a
    jump or kink of the force (their stages are evaluated :data:`EVENT_NUDGE` inside the
    step), and the samples ``dense_samples`` lie inside the steps ``dense_steps``; these five
    arrays are given together or not at all.
    """

    dt_s: float
    n_steps: int
    n_settle: int
    n_window: int
    dt_rule_s: float  #: the largest fixed step the resolution rule allows
    rule: str  #: which event set dt_rule_s
    #: step boundaries [s]; None: a fixed step dt_s
    boundaries: Array | None = field(default=None, repr=False)
    #: per boundary: the sample index, EVENT or SUBSTEP
    kinds: NDArray[np.int64] | None = field(default=None, repr=False)
    #: per boundary: on a closed-form event
    nudge: NDArray[np.bool_] | None = field(default=None, repr=False)
    #: samples inside a step (dense output) and the index of the step of each
    dense_samples: NDArray[np.int64] | None = field(default=None, repr=False)
    dense_steps: NDArray[np.int64] | None = field(default=None, repr=False)
    #: the run's integration, on the accelerometer's internal grid (its samples at
    #: t = k*h, h = dt_s/oversample; n_steps*oversample + half of them and more); None: this
    #: plan is itself integrated, and its samples are the integrator's
    integration: RunPlan | None = field(default=None, repr=False)
    #: the accelerometer that records the integration (with ``integration``)
    sensor: Accelerometer | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        grid = {"boundaries": self.boundaries, "kinds": self.kinds, "nudge": self.nudge,
                "dense_samples": self.dense_samples, "dense_steps": self.dense_steps}
        missing = [name for name, value in grid.items() if value is None]
        if missing and len(missing) < len(grid):
            raise ValueError(f"RunPlan: {', '.join(missing)} missing; boundaries, kinds, nudge, "
                             "dense_samples and dense_steps are given together or not at all")

    def _key(self) -> tuple[float, int, int, int, float, str]:
        return (self.dt_s, self.n_steps, self.n_settle, self.n_window, self.dt_rule_s,
                self.rule)

    def __eq__(self, other: object) -> bool:
        """Equal grids: the same numbers and the same boundaries (or both fixed-step)."""
        if not isinstance(other, RunPlan):
            return NotImplemented
        if self._key() != other._key():
            return False
        if (self.integration is None) != (other.integration is None) or (
                self.sensor != other.sensor):
            return False
        if self.integration is not None:
            return self.integration == other.integration
        if self.boundaries is None or other.boundaries is None:
            return self.boundaries is None and other.boundaries is None
        return all(np.array_equal(a, b) for a, b in zip(self.grid_arrays(),
                                                        other.grid_arrays(), strict=True))

    def grid_arrays(self) -> tuple[Array, NDArray[np.int64], NDArray[np.bool_],
                                   NDArray[np.int64], NDArray[np.int64]]:
        """(boundaries, kinds, nudge, dense_steps, dense_samples) of a plan with boundaries."""
        tb, kinds, nudge = self.boundaries, self.kinds, self.nudge
        steps, samples = self.dense_steps, self.dense_samples
        if tb is None or kinds is None or nudge is None or steps is None or samples is None:
            raise ValueError("a fixed-step plan has no step boundaries")
        return tb, kinds, nudge, steps, samples

    def __hash__(self) -> int:
        return hash(self._key())

    @property
    def settle_s(self) -> float:
        return self.n_settle * self.dt_s

    @property
    def window_s(self) -> float:
        return self.n_window * self.dt_s

    @property
    def duration_s(self) -> float:
        return self.n_steps * self.dt_s

    @property
    def integration_steps(self) -> int:
        """RK4 steps the run takes (n_steps with a fixed step)."""
        if self.integration is not None:
            return self.integration.integration_steps
        return self.n_steps if self.boundaries is None else self.boundaries.size - 1

    def force_evaluations(self, window_only: bool = False) -> int:
        """Bearing-force evaluations of a run with the classical RK4, as the compiled loops make
        them: four a step, and one more at each recorded sample that no step's first stage
        serves: a sample inside a step (dense output), a sample on an event boundary (its
        steps' stages are evaluated inside them) and the last sample.

        Without ``window_only`` every sample is recorded (:func:`millvib.simulate.simulate`,
        :func:`millvib.integrate.kernels.integrate_one`); with it only the steady window's
        (:func:`millvib.integrate.kernels.map_batch`, as run_many and run_batch use it), so
        the samples outside the window cost nothing beyond the steps, and the last sample,
        just past the window, is not evaluated at all.

        A recorded run (``integration``) makes those of its integration, which records the
        force at every internal sample the accelerometer reads (it evaluates a2 there): with
        ``window_only`` those of :meth:`recorded_rows`, the integration ending at the last."""
        if self.integration is not None:
            if not window_only:
                return self.integration.force_evaluations()
            first, last = self.recorded_rows()
            return self.integration._evaluations(first, last + 1, last)
        if window_only:
            return self._evaluations(self.n_settle, self.n_settle + self.n_window,
                                     self.n_steps)
        return self._evaluations(0, self.n_steps + 1, self.n_steps)

    def recorded_rows(self) -> tuple[int, int]:
        """The samples (first, last) of the integration that the steady window's output
        samples are made of (a recorded plan)."""
        if self.sensor is None:
            raise ValueError("a plan without an accelerometer records its own samples")
        return self.sensor.rows(self.n_settle, self.n_window)

    def _evaluations(self, lo: int, hi: int, end: int) -> int:
        """Force evaluations of the loops recording samples lo .. hi - 1 of an integrated plan;
        a fixed step stops at sample ``end``."""

        def wanted(k: NDArray[np.int64]) -> NDArray[np.bool_]:  # recorded samples
            return (k >= lo) & (k < hi)

        if self.boundaries is None:
            return 4 * end + int(np.count_nonzero(wanted(np.array([end], dtype=np.int64))))
        _, kinds, nudge, _, samples = self.grid_arrays()
        on_event = nudge[:-1] & wanted(kinds[:-1])
        return (4 * self.integration_steps + int(np.count_nonzero(wanted(samples)))
                + int(np.count_nonzero(wanted(kinds[-1:]))) + int(np.count_nonzero(on_event)))

    @property
    def max_step_s(self) -> float:
        """The largest integration step [s]."""
        if self.integration is not None:
            return self.integration.max_step_s
        if self.boundaries is None:
            return self.dt_s
        return float(np.max(np.diff(self.boundaries)))


def event_times(params: Parameters, op: OperatingPoint | None = None) -> dict[str, float]:
    """Durations of the shortest events [s]: a roller's passage over the outer pit, over
    the inner pit, and the highest natural period (with the linearised bearing)."""
    b, f = params.bearing, params.fault
    n = params.operation.speed_rpm
    omega_s = kinematics.shaft_angular_speed(n)
    omega_c = kinematics.cage_angular_speed(b, n)
    out: dict[str, float] = {}
    if f.has_outer:
        out["outer pit passage"] = (
            faults.outer_fault_angular_width(f.outer_width_mm, b.outer_race_radius_mm) / omega_c
        )
    if f.has_inner:
        out["inner pit passage"] = faults.inner_fault_angular_width(
            f.inner_circumferential_mm, b.outer_race_diameter_mm
        ) / (omega_s - omega_c)
    out["highest natural period"] = 1.0 / float(natural_frequencies(params, op)[-1])
    return out


def plan_run(params: Parameters, settings: SolverSettings, refine: int = 1,
             fixed_step: bool = False, op: OperatingPoint | None = None) -> RunPlan:
    """Choose the time grid.

    Resolution rule: each fault passage spans at least ``steps_per_event`` steps, the highest
    natural period at least ``steps_per_period`` steps and 2*``steps_per_period`` output
    samples; a fixed step, which straddles the events, at least twice as many of each.

    Without a user ``dt_s`` (and unless ``fixed_step``) the output interval dt_s divides the
    steady window into 2*``steps_per_period`` samples for each of the whole highest natural
    periods that cover it (so it is at most that period/(2*``steps_per_period``), and doubling
    the key halves it exactly), and the steps follow the events: every third sample and every
    closed-form time at which the force jumps or kinks
    (:func:`millvib.integrate.events.event_boundaries`) is a step boundary, and the coarse steps
    are two per three samples (1.5 dt, at most period/(4/3*``steps_per_period``)); while a
    roller is over a pit the steps are at most
    (pit passage)/``steps_per_event``, graded down to 1/8 of that next to the singular points
    of the inner pit's stiffness. The samples between boundaries come from RK4's continuous
    extension. ``refine`` splits every step into that many equal steps on the same output grid
    (for convergence checks).

    A run beyond the limits of ``settings`` (``max_steps`` on the steps it takes,
    ``max_memory_mb`` on its output samples) gets no boundaries and is refused by
    :func:`millvib.simulate.check_run`; one whose event-aligned steps alone exceed
    ``max_steps`` is refused here, with the same message.

    With a user ``dt_s`` (or ``fixed_step``: the largest fixed step the rule allows, as used
    at variable speed) every step is dt_s and every step ends on a sample, so the rule asks
    for at most period/(2*``steps_per_period``) and (pit passage)/(2*``steps_per_event``). A user
    step coarser than the rule gives a :class:`ResolutionWarning`; one beyond the RK4
    stability limit of the stiffest mode is refused.

    ``op`` is the operating point of ``params`` when the caller has derived it already (the
    natural frequencies and the settling time are read from it).
    """
    _require_params(params)
    _require(settings, SolverSettings, "settings", "a millvib.SolverSettings")
    if isinstance(refine, bool) or not isinstance(refine, int) or refine < 1:
        raise ValueError(f"refine = {refine!r}: must be an integer >= 1")
    if op is None:
        op = operating_point(params)
    events = event_times(params, op)
    period = events["highest natural period"]
    per_period = FIXED_FACTOR * settings.steps_per_period  # output samples a period
    rule_steps = {  # the largest fixed step
        name: (T / per_period if name == "highest natural period"
               else T / (FIXED_FACTOR * settings.steps_per_event))
        for name, T in events.items()
    }
    rule = min(rule_steps, key=lambda k: rule_steps[k])
    dt_rule = rule_steps[rule]
    settle = settling_time(params, op) if settings.settle_s is None else settings.settle_s
    if settings.duration_s is not None:
        window = settings.duration_s - settle
        if window <= 0:
            raise MillvibError(
                f"duration_s = {settings.duration_s:g}: must exceed the settling time "
                f"settle_s = {settle:g} (duration is the total simulated time)"
            )
    else:
        revolution = 60.0 / params.operation.speed_rpm
        window = max(settings.min_window_s, settings.min_window_revolutions * revolution)
    fs = settings.sample_rate_hz
    dt_out = 1.0 / fs
    n_window = max(4, math.ceil(window * fs * (1 - 1e-12)))
    n_settle = round(settle * fs)
    n_out = n_settle + n_window
    fixed = settings.dt_s is not None or fixed_step
    if settings.dt_s is not None:
        stable = RK4_STABILITY / (2 * math.pi / period)
        if settings.dt_s > stable:
            raise MillvibError(
                f"dt_s = {settings.dt_s:g}: beyond the RK4 stability limit {stable:.3g} s of "
                f"the highest mode; allowed: <= {dt_rule:.3g} s (resolution rule)"
            )
    if fixed:  # the largest step 1/(N*fs) <= dt_s (or the rule's), N >= MIN_OVERSAMPLE
        target = settings.dt_s if settings.dt_s is not None else dt_rule
        oversample = max(MIN_OVERSAMPLE, math.ceil(dt_out / target * (1 - 1e-9)))
    else:
        oversample = OVERSAMPLE
    sensor = Accelerometer(fs, settings.bandwidth_hz, oversample)
    h = sensor.internal_dt_s
    # a user step coarser than the internal grid is taken as the largest whole number of its
    # intervals not above it; the internal samples inside a step come from dense output
    span = 1 if settings.dt_s is None else max(1, math.floor(settings.dt_s / h * (1 + 1e-9)))
    step = span * h
    if settings.dt_s is not None and step > dt_rule * (1 + 1e-9):
        warnings.warn(
            f"dt_s = {settings.dt_s:g} (a step of {step:.3g} s on the accelerometer's grid) is "
            f"coarser than the resolution rule ({dt_rule:.3g} s for the {rule}); results may "
            "not be converged",
            ResolutionWarning,
            stacklevel=2,
        )
    # (settle_s = 0 reads the record from rest on, as a run-up does: the filter sees the
    # state at rest before t = 0, which is where the mill was)
    if 0 < n_settle * oversample < sensor.half:
        warnings.warn(
            f"settle_s = {n_settle * dt_out:.3g} s is shorter than the anti-alias filter's "
            f"start-up ({sensor.settle_s:.3g} s): the first samples of the steady window "
            "carry it; give settle_s >= " f"{sensor.settle_s:.3g}",
            ResolutionWarning,
            stacklevel=2,
        )
    n_int = n_out * oversample + sensor.half  # the filter reads that far past the end
    inner = _integration_plan(params, settings, h, n_int, n_settle * oversample,
                              n_window * oversample, dt_rule, rule, refine, fixed, events,
                              period / per_period, span)
    return RunPlan(dt_s=dt_out, n_steps=n_out, n_settle=n_settle, n_window=n_window,
                   dt_rule_s=dt_rule, rule=rule, integration=inner, sensor=sensor)


def _integration_plan(params: Parameters, settings: SolverSettings, dt: float, n_steps: int,
                      n_settle: int, n_window: int, dt_rule: float, rule: str, refine: int,
                      fixed: bool, events: dict[str, float], dt_period: float,
                      span: int = 1) -> RunPlan:
    """The integration of a run on the accelerometer's internal grid of ``n_steps``
    intervals of ``dt`` [s]: a fixed step dt (``span`` > 1: a fixed step of ``span``
    intervals, the samples inside each step by dense output), or event-aligned steps
    (``dt_period`` = highest natural period/(2*steps_per_period), the former output interval:
    coarse steps of at most 1.5 of it, a knot every 3 of it)."""
    knot_every = 1
    if fixed and span > 1:
        fine = {"coarse": span * dt}
        knot_every = span
    elif fixed:
        if refine == 1:
            return RunPlan(dt_s=dt, n_steps=n_steps, n_settle=n_settle, n_window=n_window,
                           dt_rule_s=dt_rule, rule=rule)
        fine = {"coarse": dt}
    else:
        fine = {name: T / settings.steps_per_event for name, T in events.items()
                if name != "highest natural period"}
        fine["coarse"] = COARSE_SAMPLES / COARSE_STEPS * dt_period
        knot_every = max(1, math.floor(COARSE_SAMPLES * dt_period / dt * (1 + 1e-12)))
    try:  # a run the limits refuse anyway gets no boundaries (they could not be held)
        limits.check_run(n_steps, dt, n_steps * dt, settings.max_steps, settings.max_memory_mb)
    except MillvibError:
        return RunPlan(dt_s=dt, n_steps=n_steps, n_settle=n_settle, n_window=n_window,
                       dt_rule_s=dt_rule, rule=rule)
    built = event_boundaries(params, dt, n_steps, fine, refine, settings.max_steps, knot_every)
    if isinstance(built, int):  # refused with the limits' own message, on the steps it takes
        limits.check_run(built, dt, n_steps * dt, settings.max_steps, math.inf)
        raise AssertionError("unreachable: the limits refuse more than max_steps steps")
    return RunPlan(dt_s=dt, n_steps=n_steps, n_settle=n_settle, n_window=n_window,
                   dt_rule_s=dt_rule, rule=rule, boundaries=built.boundaries,
                   kinds=built.kinds, nudge=built.nudge, dense_samples=built.dense_samples,
                   dense_steps=built.dense_steps)


__all__ = [
    "COARSE_SAMPLES",
    "COARSE_STEPS",
    "EVENT",
    "EVENT_NUDGE",
    "FIXED_FACTOR",
    "NUMERICS_REVISION",
    "RK4_STABILITY",
    "SUBSTEP",
    "RunPlan",
    "event_times",
    "plan_run",
]


def run_warnings(params: Parameters, plan: RunPlan) -> list[tuple[type[MillvibWarning], str]]:
    """What makes the result of a run of ``params`` on ``plan`` doubtful, known before it
    starts: a steady window shorter than one period of the slowest fault line, no preload, a
    fixed step coarser than the resolution rule."""
    out: list[tuple[type[MillvibWarning], str]] = []
    name, f = slowest_fault_line(params)
    period = 1.0 / f
    if plan.window_s < period * (1 - 1e-9):
        out.append((ShortWindowWarning,
                    f"the steady window ({plan.window_s:.3g} s) is shorter than one period of "
                    f"the slowest fault line ({name} = {f:.4g} Hz, period {period:.3g} s), so its "
                    f"spectrum cannot resolve the fault lines; give duration_s >= settle_s + "
                    f"{period:.3g} s"))
    op = params.operation
    if op.preload_y0_mm == 0.0 and op.preload_z0_mm == 0.0:
        out.append((NoMotionWarning,
                    "preload_y0_mm = preload_z0_mm = 0: the bearing carries no load, so the mill "
                    "stays at rest and the indicators are undefined; give a preload (the "
                    "default is preload_z0_mm = 0.02)"))
    # (event-aligned steps meet the rule by construction; their output interval is no step)
    grid = plan if plan.integration is None else plan.integration  # the integration's steps
    if grid.boundaries is None and grid.dt_s > plan.dt_rule_s * (1 + 1e-9):
        out.append((ResolutionWarning,
                    f"a fixed step of {grid.dt_s:.3g} s is coarser than the resolution rule "
                    f"({plan.dt_rule_s:.3g} s for the {plan.rule})"))
    return out
