"""Run planning (resolution rule, user steps) and the views of a simulation result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.errors import MillvibError
from millvib.mill import model
from millvib.mill.structure import modal_analysis
from millvib.parameters import MillStructure, Parameters, SolverSettings
from millvib.simulate import (
    ResolutionWarning,
    SimulationResult,
    event_times,
    plan_run,
    run_many,
    simulate,
)

ALPHA = math.radians(13.0 + 8.0 / 60.0 + 21.0 / 3600.0)
RATIO = 49.8 * math.cos(ALPHA) / 805.0  # Db cos(a) / dm
F3_HZ = math.sqrt(1.184e11 / 6.34e3) / (2 * math.pi)  # 687.78 Hz, the chock mode


def test_event_times_by_hand_at_1000_rpm():
    n = 1000.0
    omega_s = 2 * math.pi * n / 60
    omega_c = math.pi * n / 60 * (1 - RATIO)
    outer = 2 * math.asin(1.0 / 422.5) / omega_c  # phi_do / omega_c, de1: b_o = 1 mm
    inner = (4 * 3.5 / 845.0) / (omega_s - omega_c)  # phi_di / relative speed, b_i = 3.5 mm
    events = event_times(Parameters().with_speed(n))
    assert events["outer pit passage"] == pytest.approx(outer, rel=1e-12)
    assert events["inner pit passage"] == pytest.approx(inner, rel=1e-12)
    # The paper formulation adds no bearing spring (its linear stiffness is ~0, see
    # test_contact), so the highest mode is the chock's.
    assert events["highest natural period"] == pytest.approx(1 / F3_HZ, rel=1e-9)


def test_resolution_rule_at_1000_rpm_is_the_outer_pit_passage():
    params = Parameters().with_speed(1000.0)
    plan = plan_run(params, SolverSettings(duration_s=0.045, settle_s=0.025))
    rule = event_times(params)["outer pit passage"] / 20  # 20 steps per passage
    assert plan.rule == "outer pit passage"
    assert plan.dt_rule_s == pytest.approx(rule, rel=1e-12)
    assert plan.dt_s <= plan.dt_rule_s
    # The largest step that divides the 0.02 s window into whole steps.
    assert plan.n_window == math.ceil(0.02 / rule)
    assert plan.window_s == pytest.approx(0.02, rel=1e-12)
    assert plan.n_settle == round(0.025 / plan.dt_s)
    assert plan.n_steps == plan.n_settle + plan.n_window
    assert plan.duration_s == pytest.approx(plan.n_steps * plan.dt_s, rel=1e-15)


def test_default_plan_at_100_rpm():
    plan = plan_run(Parameters(), SolverSettings())
    assert plan.rule == "highest natural period"
    assert plan.dt_rule_s == pytest.approx(1 / F3_HZ / 40, rel=1e-9)  # 40 steps a period
    # Window: the larger of 1 s and 2 revolutions (1.2 s at 100 r/min); settle 0.3 s.
    assert plan.window_s == pytest.approx(1.2, rel=1e-12)
    assert plan.settle_s == pytest.approx(0.3, abs=plan.dt_s)


def test_user_step_coarser_than_the_rule_warns():
    params = Parameters().with_speed(1000.0)
    with pytest.warns(ResolutionWarning, match="coarser than the resolution rule"):
        plan = plan_run(params, SolverSettings(dt_s=1e-5, duration_s=0.02, settle_s=0.01))
    assert plan.dt_s == 1e-5
    assert plan.n_window == 1000


def test_user_step_beyond_rk4_stability_is_refused():
    # RK4 is stable for |lambda dt| <= 2 sqrt(2): dt <= 2.83 / (2 pi 687.8) = 6.5e-4 s.
    limit = 2 * math.sqrt(2) / (2 * math.pi * F3_HZ)
    assert limit == pytest.approx(6.545e-4, rel=1e-3)
    with pytest.raises(MillvibError, match="stability"):
        plan_run(Parameters(), SolverSettings(dt_s=1.05 * limit))


def test_settle_not_shorter_than_duration_is_refused():
    with pytest.raises(MillvibError, match="settle"):
        plan_run(Parameters(), SolverSettings(duration_s=0.2))  # default settle 0.3 s


@pytest.fixture(scope="module")
def short_run() -> SimulationResult:
    return simulate(Parameters(), SolverSettings(duration_s=0.01, settle_s=0.005))


def test_result_grid_and_steady_window(short_run):
    r = short_run
    p = r.plan
    assert r.states.shape == (p.n_steps + 1, 6)
    assert r.time[0] == 0.0 and r.time[-1] == pytest.approx(p.n_steps * p.dt_s, rel=1e-15)
    assert np.all(r.states[0] == 0.0)  # from rest
    assert r.steady("x2").size == p.n_window
    assert r.steady("x2").tolist() == r.state("x2")[p.n_settle : p.n_settle + p.n_window].tolist()


def test_result_acceleration_comes_from_the_equation_of_motion(short_run):
    r = short_run
    x1, x2 = r.state("x1"), r.state("x2")
    v1, v2 = r.state("v1"), r.state("v2")
    fb = r.bearing_force
    hand = (fb - 5e5 * (v2 - v1) - 5.948e10 * (x2 - x1) - 2.566e10 * x2) / 1.596e4
    assert r.signal("a2") == pytest.approx(hand, rel=1e-9, abs=1e-12 * np.max(np.abs(hand)))
    c = model.prepare(r.params)
    assert fb == pytest.approx(model.bearing_force_at(r.time, x2 - r.state("x3"), c),
                               rel=1e-12, abs=1e-9)


def test_result_views(short_run):
    r = short_run
    x = r.steady("x2")
    assert r.displacement() == {"mean_m": float(x.mean()), "p2p_m": float(x.max() - x.min())}
    f, a = r.spectrum("x2")
    assert f.size == a.size and f[-1] <= 5000.0
    summary = r.summary(peaks=3)
    assert summary["severity"] == "de1" and summary["speed_rpm"] == 100.0
    assert len(summary["peaks"]) <= 3
    with pytest.raises(MillvibError, match="signal"):
        r.signal("x4")


def test_run_many_reduces_like_simulate(short_run):
    params, settings = short_run.params, short_run.settings
    (point,) = run_many([params], settings)
    assert point.p2p == pytest.approx(short_run.displacement()["p2p_m"], rel=1e-12)
    assert point.indicators.rms == pytest.approx(short_run.indicators("a2").rms, rel=1e-12)
    assert point.n_steps == short_run.plan.n_steps


def test_consistent_result_reports_the_modes_with_the_bearing_spring():
    params = Parameters(formulation="consistent")
    plan = plan_run(params, SolverSettings(duration_s=0.01, settle_s=0.005))
    n = plan.n_steps + 1
    result = SimulationResult(params=params, settings=SolverSettings(), plan=plan,
                              states=np.zeros((n, 6)), bearing_force=np.zeros(n))
    # Hand bearing stiffness (see test_contact): (10/9) K d0^(1/9) cos^2(a) Z/2 rows 1e3.
    K = 8.06e4 * 53.64 ** (8 / 9) / 2 ** (10 / 9)
    kb = (10 / 9) * K * (0.02 * math.sin(ALPHA)) ** (1 / 9) * math.cos(ALPHA) ** 2 * 21 * 8e3
    expected = modal_analysis(MillStructure(), bearing_stiffness=kb).natural_frequencies_hz
    assert expected == pytest.approx([147, 462, 1050], rel=5e-3)  # docs/theory.md
    # The hand stiffness matches the code's to ~1e-7 (test_contact).
    assert result.natural_frequencies_hz == pytest.approx(expected, rel=1e-6)
