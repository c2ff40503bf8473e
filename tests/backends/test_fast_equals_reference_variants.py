"""Fast == reference on the variants a split engine could get wrong: inner pit only, outer
pit only, a horizontal preload y0, non-default rows, contact-law coefficient and pitch
diameter, and a run in which the inner pit enters and leaves the load zone (whole runs,
states and force within 1e-9 of their scale)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.bearing import faults
from millvib.parameters import (
    BearingGeometry,
    CompoundFault,
    Operation,
    Parameters,
    SolverSettings,
)
from millvib.simulate import simulate

REL = 1e-9

CASES = {
    "inner only": Parameters(fault=CompoundFault(outer_width_mm=0.0, label="inner"),
                             operation=Operation(speed_rpm=1500.0, inner_fault_start_deg=240.0)),
    "outer only": Parameters(fault=CompoundFault(outer_width_mm=3.0, inner_axial_mm=0.0,
                                                 label="outer"),
                             operation=Operation(speed_rpm=1500.0)),
    "y0 and consistent": Parameters(fault=CompoundFault.preset("de4"), formulation="consistent",
                                    operation=Operation(speed_rpm=1500.0, preload_y0_mm=0.02,
                                                        inner_fault_start_deg=250.0)),
    "rows, coefficient, pitch": Parameters(
        fault=CompoundFault.preset("de2"),
        bearing=BearingGeometry(rows=4, stiffness_coefficient=6e4, pitch_diameter_mm=790.0,
                                rollers=39),
        operation=Operation(speed_rpm=1500.0, inner_fault_start_deg=260.0)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_variant(name: str) -> None:
    p = CASES[name]
    settings = {b: SolverSettings(duration_s=0.006, settle_s=0.001, backend=b)
                for b in ("reference", "fast")}
    ref, fast = simulate(p, settings["reference"]), simulate(p, settings["fast"])
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.all(scale > 0.0), name
    assert np.all(np.abs(fast.states - ref.states) <= REL * scale), name
    f_scale = float(np.max(np.abs(ref.bearing_force)))
    assert float(np.max(np.abs(fast.bearing_force - ref.bearing_force))) <= REL * f_scale


def test_inner_pit_crosses_both_load_zone_edges() -> None:
    p = Parameters(fault=CompoundFault.preset("de6"),
                   operation=Operation(speed_rpm=2300.0, inner_fault_start_deg=200.0))
    duration = 0.012  # the pit turns 200 -> 366 deg: in at 225, out at 315
    swept = math.radians(200.0) + 2 * math.pi * 2300.0 / 60.0 * duration
    assert math.radians(200.0) < faults.LOAD_ZONE[0] and swept > faults.LOAD_ZONE[1]
    ref = simulate(p, SolverSettings(duration_s=duration, settle_s=0.002, backend="reference"))
    fast = simulate(p, SolverSettings(duration_s=duration, settle_s=0.002, backend="fast"))
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.all(np.abs(fast.states - ref.states) <= REL * scale)
    f_scale = float(np.max(np.abs(ref.bearing_force)))
    assert float(np.max(np.abs(fast.bearing_force - ref.bearing_force))) <= REL * f_scale


@pytest.mark.parametrize(("refine", "dt_s"), [(1, None), (2, None), (1, 5e-6)])
def test_event_stepping_twins(refine: int, dt_s: float | None) -> None:
    """The same plan on both engines: event-aligned steps (the inner pit enters the load zone
    at 225 deg, a step boundary evaluated on its own side), refined steps, and a user's fixed
    step, which keeps a plan without boundaries."""
    from millvib.integrate import kernels
    from millvib.integrate.plan import EVENT, plan_run
    from millvib.mill import model
    from millvib.simulate import integrate_reference

    p = Parameters(fault=CompoundFault.preset("de6"),
                   operation=Operation(speed_rpm=2300.0, inner_fault_start_deg=215.0))
    recorded = plan_run(p, SolverSettings(duration_s=0.004, settle_s=0.001, dt_s=dt_s),
                        refine=refine)
    plan = recorded.integration  # the integration; its recording is compared below
    assert plan is not None
    if dt_s is None:
        assert plan.boundaries is not None and plan.kinds is not None
        entry = (faults.LOAD_ZONE[0] - math.radians(215.0)) / (2 * math.pi * 2300.0 / 60.0)
        events = plan.boundaries[plan.kinds == EVENT]
        assert np.min(np.abs(events - entry)) < 1e-15
        assert plan.dense_samples is not None
        if refine == 1:  # coarse steps span two samples: some samples come from dense output
            assert plan.dense_samples.size > 0
    else:
        # the largest step 1/(N*sample_rate_hz) <= dt_s, N >= 4
        assert plan.boundaries is None and plan.dt_s == 1 / (4 * 51200)
    c = model.prepare(p)
    for run in (plan, recorded):  # the integration, and what the accelerometer records
        ref_states, ref_force = integrate_reference(c, run)
        fast_states, fast_force = kernels.integrate_one(c, run)
        scale = np.max(np.abs(ref_states), axis=0)
        assert np.all(scale > 0.0)
        assert np.all(np.abs(fast_states - ref_states) <= REL * scale)
        f_scale = float(np.max(np.abs(ref_force)))
        assert float(np.max(np.abs(fast_force - ref_force))) <= REL * f_scale


def test_event_on_a_sample_twins() -> None:
    """The inner pit centre enters the load zone on a sample (1600 r/min: at 0.0609375 s,
    internal sample 12480 of the accelerometer's grid of 1/204800 s): both engines
    evaluate the steps on either side of that sample on their own side of the jump, and its
    force is F_b at the sample itself."""
    from millvib.integrate import kernels
    from millvib.integrate.plan import plan_run
    from millvib.mill import model
    from millvib.simulate import integrate_reference

    p = Parameters(fault=CompoundFault.preset("de3")).with_speed(1600.0)
    plan = plan_run(p, SolverSettings(duration_s=0.0625, settle_s=0.025)).integration
    assert plan is not None
    assert plan.boundaries is not None and plan.kinds is not None and plan.nudge is not None
    [i] = np.flatnonzero(plan.kinds == 12480)
    assert plan.nudge[i] and abs(12480 * plan.dt_s - 0.0609375) < 1e-15
    c = model.prepare(p)
    ref_states, ref_force = integrate_reference(c, plan)
    fast_states, fast_force = kernels.integrate_one(c, plan)
    scale = np.max(np.abs(ref_states), axis=0)
    assert np.all(np.abs(fast_states - ref_states) <= REL * scale)
    f_scale = float(np.max(np.abs(ref_force)))
    assert float(np.max(np.abs(fast_force - ref_force))) <= REL * f_scale
    t = np.arange(plan.n_steps + 1) * plan.dt_s
    assert np.array_equal(fast_force, kernels.bearing_force(c, t, fast_states[:, 1]
                                                            - fast_states[:, 2]))
