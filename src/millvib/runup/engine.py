"""Plan and integrate a run-up with either engine.

The time grid follows the resolution rule of :func:`millvib.simulate.plan_run` at the
profile's highest speed (the shortest pit passages), over the whole profile with no settling
part: samples t_k = k*dt for k = 0..n_steps, n_steps*dt = the profile's duration (or a user
dt_s, with n_steps = round(duration/dt_s)). A varying speed keeps a fixed step (the largest
the rule allows, ``plan_run(..., fixed_step=True)``): the event times of the constant-speed
stepping are not in closed form there. A constant-speed profile gets the event-aligned steps
of a steady run, so it is :func:`millvib.simulate.simulate` with ``settle_s = 0``. The roll
and cage angles are the integrals of the profile's speeds (eqs. 4, 22, 23;
:class:`millvib.mill.model.SpeedSchedule`).
"""

from __future__ import annotations

import dataclasses
import time as _time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from millvib import limits
from millvib.errors import MillvibError, require_type
from millvib.integrate import kernels, rk4
from millvib.mill import model
from millvib.parameters import Parameters, SolverSettings
from millvib.runup.profile import SpeedProfile
from millvib.runup.result import RunupResult
from millvib.simulate import RunPlan, plan_run

Array = NDArray[np.float64]


def plan_runup(params: Parameters, profile: SpeedProfile, settings: SolverSettings) -> RunPlan:
    """The time grid of a run-up (see the module docstring); ``settings.duration_s`` and
    ``settings.settle_s`` are ignored: the profile sets the duration, nothing is discarded."""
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
    ``settings`` (``max_steps``, ``max_memory_mb``, as for :func:`millvib.simulate.simulate`;
    the memory counted with :data:`millvib.limits.RUNUP_BYTES_PER_SAMPLE`, the run-up's
    analyses included). ``advice`` names what to change (ending in "raise")."""
    plan = plan_runup(params, profile, settings)
    limits.check_run(plan.n_steps, plan.dt_s, plan.duration_s, settings.max_steps,
                     settings.max_memory_mb, advice=advice,
                     bytes_per_sample=limits.RUNUP_BYTES_PER_SAMPLE, what_run="the run-up")
    return plan


def integrate_reference(c: model.ModelConstants, schedule: model.SpeedSchedule, plan: RunPlan,
                        progress: Callable[[int], None] | None = None) -> tuple[Array, Array]:
    """Readable RK4 on :func:`millvib.mill.model.rhs` along ``schedule``: states
    (n_steps + 1, 6) [m, m/s] and the bearing force at each sample [N]."""
    if plan.integration is not None:  # what the accelerometer records of the integration
        from millvib.integrate.accelerometer import record_run

        states_i, force_i = integrate_reference(c, schedule, plan.integration, progress)
        return record_run(plan, states_i, c, force_i)

    def f(t: float, y: Array) -> Array:
        return model.rhs(t, y, c, schedule)

    if plan.boundaries is None:
        states = rk4.integrate(f, np.zeros(6), plan.dt_s, plan.n_steps, progress=progress)
    else:
        states = rk4.integrate_on(f, np.zeros(6), plan, progress=progress)
    t = np.arange(plan.n_steps + 1, dtype=np.float64) * plan.dt_s
    u = states[:, 1] - states[:, 2]
    force = np.empty_like(t)
    chunk = 20000
    for i in range(0, t.size, chunk):
        force[i:i + chunk] = model.bearing_force_at(t[i:i + chunk], u[i:i + chunk], c, schedule)
    return states, force


def run_up(params: Parameters | None, profile: SpeedProfile,
           settings: SolverSettings | None = None,
           progress: Callable[[float, float], None] | None = None) -> RunupResult:
    """Simulate the mill from rest along ``profile`` with the fault, mill and bearing of
    ``params`` (its own speed is not used) and return the whole run.

    ``progress(simulated_s, total_s)`` is called now and then during the integration.
    """
    params = Parameters() if params is None else params
    settings = SolverSettings() if settings is None else settings
    require_type(params, Parameters, "params", "a millvib.Parameters (or None)")
    require_type(profile, SpeedProfile, "profile", "a millvib.runup.SpeedProfile (e.g. "
                 "SpeedProfile.ramp(100.0, 2300.0, ramp_s=30.0))")
    require_type(settings, SolverSettings, "settings", "a millvib.SolverSettings (or None)")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable progress(simulated_s, total_s), got "
                        f"{type(progress).__name__}")
    plan = check_runup(params, profile, settings)
    c = model.prepare(params.with_speed(float(profile.speed_rpm[0])))
    schedule = profile.schedule(params.bearing)
    total = plan.duration_s
    cb = None if progress is None else (lambda k: progress(k * plan.dt_s, total))
    start = _time.perf_counter()
    try:
        if settings.backend == "reference":
            states, force = integrate_reference(c, schedule, plan, cb)
        else:
            states, force = kernels.integrate_one(c, plan, schedule, progress=cb)
    except MemoryError:
        raise MillvibError(f"the run-up ({plan.n_steps:.3g} steps of {plan.dt_s:.3g} s) does "
                           "not fit in memory; give a shorter profile, a lower top speed or a "
                           "larger settings.dt_s (settings.max_memory_mb is the limit checked "
                           "before starting)") from None
    elapsed = _time.perf_counter() - start
    if progress is not None:
        progress(total, total)
    return RunupResult(params=params, settings=settings, profile=profile, plan=plan,
                       states=states, bearing_force=force, elapsed_s=elapsed)
