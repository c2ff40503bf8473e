"""Run-ups on both engines: a constant-speed "ramp" is ``simulate`` to the last bit, the
compiled engine follows the reference within 1e-9 on a ramp that crosses both pits and both
load-zone edges, and the speed schedule's angles are the integrals of the speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.bearing import faults, kinematics
from millvib.integrate import kernels
from millvib.mill import model
from millvib.parameters import CompoundFault, Formulation, Operation, Parameters, SolverSettings
from millvib.runup import SpeedProfile
from millvib.simulate import plan_runup, run_up, simulate

REL = 1e-9


def params(severity: str, speed_rpm: float, start_deg: float = 240.0,
           formulation: Formulation = "paper") -> Parameters:
    return Parameters(fault=CompoundFault.preset(severity), formulation=formulation,
                      operation=Operation(speed_rpm=speed_rpm, inner_fault_start_deg=start_deg))


@pytest.mark.parametrize(("backend", "speed_rpm", "duration_s"),
                         [("fast", 1000.0, 0.05), ("reference", 2300.0, 0.004)])
def test_constant_speed_ramp_equals_simulate_bit_for_bit(backend: str, speed_rpm: float,
                                                         duration_s: float) -> None:
    p = params("de3", speed_rpm)
    # the default (event-aligned) stepping of a steady run, and a user's fixed step
    for dt_s in (None, 5e-6):
        steady = simulate(p, SolverSettings(duration_s=duration_s, settle_s=0.0, dt_s=dt_s,
                                            backend=backend))
        plan = steady.plan
        profile = SpeedProfile.constant(speed_rpm, plan.duration_s)
        ramp = simulate(p, SolverSettings(dt_s=dt_s, backend=backend), speed=profile)
        assert (ramp.plan.dt_s, ramp.plan.n_steps) == (plan.dt_s, plan.n_steps)
        assert ramp.plan.integration_steps == plan.integration_steps
        assert np.array_equal(ramp.states, steady.states)
        assert np.array_equal(ramp.bearing_force, steady.bearing_force)
        assert float(np.ptp(steady.state("x2"))) > 0.0


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_fast_follows_reference_on_a_ramp(formulation: Formulation) -> None:
    """300 -> 2300 r/min in 20 ms: the inner pit (starting at 200 deg) enters and leaves the
    load zone (225-315 deg), rollers cross both pits, the speed changes sevenfold."""
    p = params("de6", 300.0, start_deg=200.0, formulation=formulation)
    profile = SpeedProfile.ramp(300.0, 2300.0, 0.02)
    sched = profile.schedule(p.bearing)
    roll = sched.angles(np.array([0.0, 0.02]))[0]
    start = math.radians(200.0)
    assert start + roll[0] < faults.LOAD_ZONE[0] and start + roll[1] > faults.LOAD_ZONE[1]
    ref = simulate(p, SolverSettings(backend="reference"), speed=profile)
    fast = simulate(p, SolverSettings(backend="fast"), speed=profile)
    assert fast.states.shape == ref.states.shape
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.all(scale > 0.0)
    assert np.all(np.abs(fast.states - ref.states) <= REL * scale)
    f_scale = float(np.max(np.abs(ref.bearing_force)))
    assert float(np.max(np.abs(fast.bearing_force - ref.bearing_force))) <= REL * f_scale


def test_force_along_a_schedule_matches_reference_at_pit_and_zone_edges() -> None:
    """F_b at given (t, u) along a ramp: random times, and times packed around the instant
    the inner pit enters the load zone (found by bisection on the reference's own angle)."""
    p = params("de6", 500.0, start_deg=180.0)
    c = model.prepare(p)
    sched = SpeedProfile.ramp(500.0, 2000.0, 0.5, hold_before_s=0.05).schedule(p.bearing)
    lo, hi = 0.0, 0.5
    for _ in range(200):  # the first time the pit angle passes 5*pi/4
        mid = 0.5 * (lo + hi)
        if c.inner_start_rad + sched.angles(mid)[0] > faults.LOAD_ZONE[0]:
            hi = mid
        else:
            lo = mid
    rng = np.random.default_rng(5)
    t = np.concatenate([rng.uniform(0.0, 0.6, 4000),
                        hi + np.arange(-50, 51) * np.spacing(hi),
                        np.linspace(hi - 1e-3, hi + 1e-3, 2000)])
    u = rng.normal(0.0, 2e-7, t.size)
    ref = model.bearing_force_at(t, u, c, sched)
    fast = kernels.bearing_force(c, t, u, sched)
    assert float(np.ptp(ref[4000:4101])) > 100.0  # the jump is in the scan [N]
    assert float(np.max(np.abs(fast - ref))) <= 1e-9 * float(np.max(np.abs(ref)))


def test_chunked_fast_run_equals_one_call() -> None:
    p = params("de3", 400.0)
    profile = SpeedProfile.ramp(400.0, 900.0, 0.03)
    whole = simulate(p, speed=profile)
    seen: list[float] = []
    chunked = run_up(p, profile, progress=lambda done, total: seen.append(done))
    assert np.array_equal(whole.states, chunked.states)
    assert seen[-1] == pytest.approx(profile.duration_s)
    c = model.prepare(p)
    plan = plan_runup(p, profile, SolverSettings())
    sched = profile.schedule(p.bearing)
    marks: list[int] = []
    inner = plan.integration  # the chunks are the integration's steps
    assert inner is not None
    states, _ = kernels.integrate_one(c, inner, sched, progress=marks.append, chunk_steps=777)
    assert np.array_equal(states, kernels.integrate_one(c, inner, sched)[0])
    assert marks[:2] == [777, 1554] and marks[-1] == inner.n_steps


def test_schedule_angles_are_the_integrals_of_the_speeds() -> None:
    """Hand integration of a hold-ramp-hold profile: theta = w0*t, then w0*t + a*(t-t1)^2/2,
    then the end angle plus w1*(t - t2); the cage angle likewise with eq. (23)."""
    p = Parameters()
    n0, n1, t1, t2 = 200.0, 1400.0, 0.4, 1.9
    sched = SpeedProfile.ramp(n0, n1, t2 - t1, hold_before_s=t1, hold_after_s=0.7
                              ).schedule(p.bearing)
    ratio = p.bearing.roller_diameter_mm * math.cos(p.bearing.alpha_rad) / p.bearing.pitch_mm
    for scale in (1.0, 0.5 * (1.0 - ratio)):  # roll, cage = roll*(1 - Db*cos(a)/dm)/2
        w0, w1 = 2 * math.pi * n0 / 60 * scale, 2 * math.pi * n1 / 60 * scale
        acc = (w1 - w0) / (t2 - t1)
        t = np.linspace(0.0, 3.0, 3001)
        hand = np.where(t < t1, w0 * t, np.where(
            t < t2, w0 * t + 0.5 * acc * (t - t1) ** 2,
            w0 * t2 + 0.5 * acc * (t2 - t1) ** 2 + w1 * (t - t2)))
        got = sched.angles(t)[0 if scale == 1.0 else 1]
        np.testing.assert_allclose(got, hand, rtol=1e-13, atol=1e-12)


def test_constant_schedule_is_omega_times_t_exactly() -> None:
    p = Parameters().with_speed(1234.5)
    sched = SpeedProfile.constant(1234.5, 2.0).schedule(p.bearing)
    assert sched.is_constant
    t = np.random.default_rng(2).uniform(0.0, 50.0, 1000)
    roll, cage = sched.angles(t)
    assert np.array_equal(roll, kinematics.shaft_angular_speed(1234.5) * t)
    assert np.array_equal(cage, kinematics.cage_angular_speed(p.bearing, 1234.5) * t)
