"""Run planning (resolution rule, user steps) and the views of a simulation result."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from millvib.errors import MillvibError
from millvib.integrate.events import over_pit, pit_events
from millvib.mill import model
from millvib.mill.structure import modal_analysis
from millvib.parameters import CompoundFault, MillStructure, Parameters, SolverSettings
from millvib.simulate import (
    ResolutionWarning,
    RunPlan,
    SimulationResult,
    event_times,
    plan_run,
    run_many,
    run_warnings,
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
    settings = SolverSettings(duration_s=0.045, settle_s=0.025)
    rule = event_times(params)["outer pit passage"] / 20  # fixed: 2*steps_per_event a passage
    recorded = plan_run(params, settings, fixed_step=True)
    fixed = recorded.integration
    assert fixed is not None
    assert fixed.rule == "outer pit passage" and fixed.boundaries is None
    assert fixed.dt_rule_s == pytest.approx(rule, rel=1e-12)
    # The largest step 1/(N*sample_rate_hz) <= the rule: N = ceil(dt_out/rule) = 5.
    assert fixed.dt_s <= fixed.dt_rule_s
    assert fixed.dt_s == pytest.approx(1 / (51200 * math.ceil(1 / (51200 * rule))), rel=1e-15)
    # The output grid: whole accelerometer samples, the 0.02 s window 1024 of them.
    assert recorded.dt_s == 1 / 51200 and recorded.n_window == 1024
    assert recorded.window_s == pytest.approx(0.02, rel=1e-12)
    assert recorded.n_settle == 1280 and recorded.n_steps == 2304
    assert fixed.n_steps >= recorded.n_steps * 5
    # Event-aligned default: the steps follow the highest natural period and the pits; the
    # internal grid is 4 samples per output sample.
    recorded = plan_run(params, settings)
    plan = recorded.integration
    assert plan is not None and plan.dt_s == pytest.approx(1 / (4 * 51200), rel=1e-15)
    assert plan.n_steps == 4 * recorded.n_steps + recorded.sensor.half
    assert plan.duration_s == pytest.approx(plan.n_steps * plan.dt_s, rel=1e-15)
    dt_period = 1 / F3_HZ / 40
    assert plan.boundaries is not None and plan.kinds is not None
    assert plan.dense_samples is not None and plan.dense_steps is not None
    # every sample is once either a boundary or inside a step (dense output)
    on = plan.kinds[plan.kinds >= 0]
    assert np.array_equal(np.sort(np.concatenate((on, plan.dense_samples))),
                          np.arange(plan.n_steps + 1))
    assert np.allclose(plan.boundaries[plan.kinds >= 0], on * plan.dt_s, rtol=0, atol=1e-15)
    t_dense = plan.dense_samples * plan.dt_s
    assert np.all(plan.boundaries[plan.dense_steps] < t_dense)
    assert np.all(t_dense < plan.boundaries[plan.dense_steps + 1])
    steps = np.diff(plan.boundaries)
    # two coarse steps span three output intervals of at most period / (2 * steps_per_period):
    # at most 0.75 period / steps_per_period (20)
    assert np.all(steps > 0) and np.max(steps) <= 1.5 * dt_period * (1 + 1e-3)
    assert plan.integration_steps < fixed.n_steps * (plan.duration_s / fixed.duration_s)


def test_event_times_are_step_boundaries_and_pits_get_fine_steps():
    """The inner pit centre enters the load zone (225 deg) at (1.25 pi - start)/omega_s + k T
    and a roller j reaches the outer pit's leading edge when 2 pi j/Z + omega_c t = 1.5 pi -
    phi_do/2 (mod 2 pi), worked out here by hand from the paper's geometry."""
    n = 1000.0
    params = Parameters().with_speed(n)
    plan = plan_run(params, SolverSettings(duration_s=0.2, settle_s=0.1)).integration
    assert plan is not None and plan.boundaries is not None and plan.kinds is not None
    tb = plan.boundaries
    omega_s = 2 * math.pi * n / 60
    omega_c = math.pi * n / 60 * (1 - RATIO)
    t_zone = [(1.25 * math.pi + 2 * math.pi * m) / omega_s for m in range(2)]  # start 0
    half = math.asin(1.0 / 422.5)
    z = params.bearing.rollers
    t_edge = sorted(((1.5 * math.pi - half - 2 * math.pi * j / z) % (2 * math.pi)) / omega_c
                    for j in range(z))[:3]
    for t in t_zone + t_edge:
        assert 0 < t < plan.duration_s
        assert np.min(np.abs(tb - t)) < 1e-12 * max(1.0, t) + 1e-6 * plan.dt_s
    # over the outer pit (between a leading edge and the passage after it) the steps are at
    # most 1/steps_per_event (10) of the passage
    passage = 2 * half / omega_c
    for t in t_edge:
        inside = (tb[:-1] >= t) & (tb[1:] <= t + passage + 1e-12)  # (rounding of the times)
        assert np.count_nonzero(inside) >= 10
        assert np.max(np.diff(tb)[inside]) <= passage / 10 * (1 + 1e-9)


@pytest.mark.parametrize("speed_rpm", [100.0, 1000.0, 2300.0])
def test_doubling_both_resolution_keys_halves_every_step(speed_rpm: float):
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(speed_rpm)
    window = dict(duration_s=0.6, settle_s=0.02)  # the inner pit reaches the load zone
    a = plan_run(params, SolverSettings(steps_per_event=20, steps_per_period=20,
                                        **window)).integration
    b = plan_run(params, SolverSettings(steps_per_event=40, steps_per_period=40,
                                        **window)).integration
    assert a is not None and b is not None
    assert a.boundaries is not None and b.boundaries is not None
    # the step limits halve: 1.5 output intervals (<= 0.75 period / steps_per_period) off the
    # pits, and min(that, passage / steps_per_event) over each pit (events and the grading next
    # to the inner pit's edges still cut steps shorter in both plans)
    _, spans = pit_events(params, a.duration_s)
    events = event_times(params)
    assert b.dt_s == a.dt_s  # the accelerometer's internal grid does not move
    for plan, per_event in ((a, 20), (b, 40)):
        assert plan.boundaries is not None
        mid = 0.5 * (plan.boundaries[:-1] + plan.boundaries[1:])
        steps = np.diff(plan.boundaries)
        outer, inner = over_pit(mid, spans)
        assert np.count_nonzero(outer) and np.count_nonzero(inner)
        coarse = 0.75 * events["highest natural period"] / per_event
        assert np.max(steps) <= coarse * (1 + 1e-9)
        # knots on the internal grid just below each 3 former output intervals
        assert coarse * (1 - 2 * plan.dt_s / (2 * coarse)) <= plan.max_step_s
        for over, name in ((outer, "outer pit passage"), (inner, "inner pit passage")):
            limit = min(coarse, events[name] / per_event)
            assert np.max(steps[over]) <= limit * (1 + 1e-9)
            if limit < coarse:
                assert np.max(steps[over]) > 0.5 * limit  # the limit is used, not undercut


def test_an_event_on_a_sample_keeps_its_one_sided_stages():
    """At 1600 r/min the default output interval is 1/27520 s and the inner pit centre enters
    the load zone at (1.25 pi + 2 pi)/omega_s = 0.0609375 s = sample 1677 exactly (with the
    default 0.3 s settling the window of 1.0 s holds 688 highest natural periods of 40
    samples: dt = 1/(40*688) s); the sample is the step boundary there, marked as an event."""
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(1600.0)
    plan = plan_run(params, SolverSettings(duration_s=1.3, settle_s=0.3)).integration
    assert plan is not None and plan.dt_s == 1.0 / 204800  # the accelerometer's grid
    t_entry = (1.25 * math.pi + 2 * math.pi) / (2 * math.pi * 1600.0 / 60.0)
    k = round(t_entry / plan.dt_s)
    assert k == 12480 and abs(k * plan.dt_s - t_entry) < 1e-15
    assert plan.boundaries is not None and plan.kinds is not None and plan.nudge is not None
    [i] = np.flatnonzero(plan.kinds == k)
    assert plan.nudge[i]


def test_steps_are_graded_next_to_the_inner_pit_edges():
    """Where a roller enters the inner pit, K_j - K ~ sqrt(distance) (eq. 8), so the steps
    after the entry are h/8, h/8, h/4, h/2 of the pit step h = min(coarse, passage/10); the
    same before an exit. The entries and exits are worked out here by hand: roller j is at
    rel = 2 pi j/Z - start - (omega_s - omega_c) t from the pit centre (start 0), so it
    enters (rel = +phi_di/2) at t = (2 pi j/Z - phi_di/2 + 2 pi m)/(omega_s - omega_c) and
    leaves (rel = -phi_di/2) at t = (2 pi j/Z + phi_di/2 + 2 pi m)/(omega_s - omega_c); they
    count while the pit centre omega_s t is in the load zone (225 to 315 deg). (de3: 2a = 20 mm
    < L_e, so the contact length has no zero inside the pit.)"""
    from millvib.integrate.events import singular_points

    n = 1000.0
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(n)
    rec = plan_run(params, SolverSettings(duration_s=0.2, settle_s=0.1))
    plan = rec.integration
    assert plan is not None and plan.boundaries is not None
    omega_s = 2 * math.pi * n / 60
    omega_c = math.pi * n / 60 * (1 - RATIO)
    w = omega_s - omega_c
    half = 0.5 * 4 * 14.0 / 845.0  # phi_di/2 = 2 b_i/D0, de3: b_i = 14 mm
    z = params.bearing.rollers
    t_end = plan.duration_s

    def crossings(a: float) -> list[float]:
        times = [(2 * math.pi * j / z - a + 2 * math.pi * m) / w
                 for j in range(z) for m in range(-1, math.ceil(w * t_end / (2 * math.pi)) + 2)]
        return sorted(t for t in times if 0 < t < t_end
                      and 1.25 * math.pi < (omega_s * t) % (2 * math.pi) < 1.75 * math.pi)

    entries, exits = crossings(half), crossings(-half)
    assert len(entries) > 3 and len(exits) > 3
    after, before = singular_points(params, t_end)  # the planner's own points agree
    assert after[:3] == pytest.approx(entries[:3], rel=1e-12)
    assert before[:3] == pytest.approx(exits[:3], rel=1e-12)
    h = min(0.75 * event_times(params)["highest natural period"] / 20, 2 * half / w / 10)
    tb = plan.boundaries
    for t in entries[:3]:
        for frac in (0.0, 0.125, 0.25, 0.5):
            assert np.min(np.abs(tb - (t + frac * h))) < 1e-6 * plan.dt_s
    for t in exits[:3]:
        for frac in (0.0, 0.125, 0.25, 0.5):
            assert np.min(np.abs(tb - (t - frac * h))) < 1e-6 * plan.dt_s


def test_refine_splits_every_step_on_the_same_output_grid():
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(1000.0)
    settings = SolverSettings(duration_s=0.05, settle_s=0.01)
    ra, rb = plan_run(params, settings), plan_run(params, settings, refine=3)
    assert (ra.dt_s, ra.n_steps) == (rb.dt_s, rb.n_steps)
    a, b = ra.integration, rb.integration
    assert a is not None and b is not None
    assert a.boundaries is not None and b.boundaries is not None and b.kinds is not None
    assert (a.dt_s, a.n_steps) == (b.dt_s, b.n_steps)
    assert b.integration_steps == 3 * a.integration_steps
    assert np.allclose(b.boundaries[::3], a.boundaries, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="refine"):
        plan_run(params, settings, refine=0)


def test_a_plan_takes_its_step_boundaries_with_all_their_arrays():
    plan = plan_run(Parameters(fault=CompoundFault.preset("de3")).with_speed(1000.0),
                    SolverSettings(duration_s=0.03, settle_s=0.01)).integration
    assert plan is not None and plan.boundaries is not None
    with pytest.raises(ValueError, match=r"^RunPlan: nudge, dense_samples missing;"):
        dataclasses.replace(plan, nudge=None, dense_samples=None)
    assert dataclasses.replace(plan) == plan
    other = dataclasses.replace(plan, nudge=~plan.grid_arrays()[2])
    assert other != plan and other.boundaries is plan.boundaries
    fixed = dataclasses.replace(plan, boundaries=None, kinds=None, nudge=None,
                                dense_samples=None, dense_steps=None)
    assert fixed != plan and fixed == dataclasses.replace(fixed)
    with pytest.raises(ValueError, match="fixed-step plan has no step boundaries"):
        fixed.grid_arrays()


def test_default_plan_at_100_rpm():
    plan = plan_run(Parameters(), SolverSettings())
    assert plan.rule == "highest natural period"
    assert plan.dt_rule_s == pytest.approx(1 / F3_HZ / 40, rel=1e-9)  # 40 steps a period
    assert plan.dt_s <= plan.dt_rule_s * (1 + 1e-9)
    # Window: the larger of 1 s and 2 revolutions (1.2 s at 100 r/min); settle 0.3 s.
    assert plan.window_s == pytest.approx(1.2, rel=1e-12)
    assert plan.settle_s == pytest.approx(0.3, abs=plan.dt_s)


def test_user_step_coarser_than_the_rule_warns():
    params = Parameters().with_speed(1000.0)
    with pytest.warns(ResolutionWarning, match="coarser than the resolution rule"):
        plan = plan_run(params, SolverSettings(dt_s=1e-5, duration_s=0.02, settle_s=0.01))
    assert plan.dt_s == 1 / 51200 and plan.n_window == 512  # the accelerometer's samples
    assert plan.integration is not None and plan.integration.dt_s == 1 / (4 * 51200)


def test_only_a_fixed_step_is_noted_as_coarser_than_the_rule():
    """At 1000 r/min the output interval (period/40) is longer than the fixed-step rule's
    passage/20, but event-aligned steps meet the rule over the pits by construction."""
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(1000.0)
    settings = SolverSettings(duration_s=0.1, settle_s=0.04)
    plan = plan_run(params, settings)
    assert plan.integration is not None and plan.integration.boundaries is not None
    assert plan.dt_s > plan.dt_rule_s
    assert not any("resolution rule" in text for _, text in run_warnings(params, plan))
    # a fixed step is at most 1/(4*sample_rate_hz): coarser than the rule only at a low rate
    with pytest.warns(ResolutionWarning):
        fixed = plan_run(params, dataclasses.replace(settings, dt_s=plan.dt_s,
                                                     sample_rate_hz=10000.0,
                                                     bandwidth_hz=3900.0))
    assert any(kind is ResolutionWarning for kind, _ in run_warnings(params, fixed))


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
    # from rest: the accelerometer's first sample (its filter reads the run's first 0.45 ms)
    assert np.max(np.abs(r.states[0])) < 1e-2 * np.max(np.abs(r.states))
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
    assert point.x2_p2p_m == pytest.approx(short_run.displacement()["p2p_m"], rel=1e-12)
    assert point.indicators.rms == pytest.approx(short_run.indicators("a2").rms, rel=1e-12)
    assert point.n_steps == short_run.plan.n_steps


def test_run_many_takes_given_plans_and_one_top_frequency_per_point(short_run):
    """With the plans handed in and a frequency per point, each run keeps its own band, and
    the numbers equal a plain run_many (bins k/window up to each top)."""
    params, settings = short_run.params, short_run.settings
    plan = plan_run(params, settings)
    seen: list[int] = []
    a, b = run_many([params, params], settings, [300.0, 600.0], plans=[plan, plan],
                    on_result=lambda i, r: seen.append(i))
    (plain,) = run_many([params], settings, 600.0)
    df = 1.0 / plan.window_s
    assert a.frequency_hz[-1] <= 300.0 < a.frequency_hz[-1] + df
    assert b.frequency_hz[-1] <= 600.0 < b.frequency_hz[-1] + df
    np.testing.assert_array_equal(b.amplitude, plain.amplitude)
    np.testing.assert_array_equal(a.amplitude, plain.amplitude[:a.amplitude.size])
    assert sorted(seen) == [0, 1]
    with pytest.raises(MillvibError, match="frequencies for 2 points"):
        run_many([params, params], settings, [300.0])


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


def _own_evaluations(plan: RunPlan, window_only: bool,
                     rows: tuple[int, int] | None = None) -> int:
    """Recorded samples that need a force evaluation of their own, from the step boundaries'
    times, their nudge and the sample times k*dt alone: a sample at (within 1e-9 dt) a
    boundary that starts a step without a nudge is served by that step's first stage; any
    other (inside a step, on a nudged boundary, the final boundary) is not. The compiled batch
    path records the steady window only: the samples outside it, and the last one just past
    it, cost nothing. ``rows``: only the samples first .. last are recorded."""
    dt = plan.dt_s
    if plan.boundaries is None:  # a fixed step: every sample is a boundary, none nudged
        tb, nudge = np.arange(plan.n_steps + 1) * dt, np.zeros(plan.n_steps + 1, dtype=bool)
    else:
        assert plan.nudge is not None
        tb, nudge = plan.boundaries, plan.nudge
    k = np.arange(plan.n_steps + 1)
    if window_only:
        assert plan.n_steps >= plan.n_settle + plan.n_window  # the last sample is past it
        k = k[(k >= plan.n_settle) & (k < plan.n_settle + plan.n_window)]
    if rows is not None:
        k = k[(k >= rows[0]) & (k <= rows[1])]
    t = k * dt
    serving = tb[:-1][~nudge[:-1]]
    j = np.searchsorted(serving, t)
    below = serving[np.clip(j - 1, 0, serving.size - 1)]
    above = serving[np.clip(j, 0, serving.size - 1)]
    gap = np.minimum(np.abs(t - below), np.abs(t - above))
    return int(np.count_nonzero(gap > 1e-9 * dt))


@pytest.mark.parametrize(("speed_rpm", "duration_s", "settle_s", "fixed_step"), [
    (1000.0, 0.03, 0.01, False),  # inner and outer pit events, samples inside the steps
    (1600.0, 0.2, 0.05, False),  # also samples on events, before the window and in it
    (1000.0, 0.03, 0.01, True),
])
def test_force_evaluations_count_what_the_reference_engine_calls(
        monkeypatch: pytest.MonkeyPatch, speed_rpm: float, duration_s: float, settle_s: float,
        fixed_step: bool) -> None:
    """The count the benchmark compares (RunPlan.force_evaluations) is the right-hand sides
    observed in the readable engine (counted on model.rhs: four a step) plus the samples
    that need an evaluation of their own (:func:`_own_evaluations`), for the whole record
    and for the steady window only (the compiled batch path)."""
    from millvib.simulate import integrate_reference

    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(speed_rpm)
    plan = plan_run(params, SolverSettings(duration_s=duration_s, settle_s=settle_s),
                    fixed_step=fixed_step).integration  # the integration itself
    assert plan is not None and (plan.boundaries is None) == fixed_step
    calls = [0]
    real = model.rhs

    def counting(t, y, c):  # type: ignore[no-untyped-def]
        calls[0] += 1
        return real(t, y, c)

    monkeypatch.setattr(model, "rhs", counting)
    integrate_reference(model.prepare(params), plan)
    assert calls[0] == 4 * plan.integration_steps
    whole, window = _own_evaluations(plan, False), _own_evaluations(plan, True)
    if fixed_step:
        assert (whole, window) == (1, 0)  # the last sample only, which the window lacks
    else:
        assert plan.boundaries is not None and plan.nudge is not None
        assert window > plan.n_window // 3  # the coarse steps span samples
        assert whole > window + 1  # the settling samples inside steps
        pos = plan.boundaries[plan.nudge] / plan.dt_s
        k_event = np.round(pos[np.abs(pos - np.round(pos)) < 1e-9])  # samples on events
        if speed_rpm == 1600.0:
            assert np.any(k_event < plan.n_settle) and np.any(k_event >= plan.n_settle)
    assert plan.force_evaluations() == calls[0] + whole
    assert plan.force_evaluations(window_only=True) == calls[0] + window


@pytest.mark.parametrize(("speed_rpm", "fixed_step"), [(1000.0, False), (1600.0, False),
                                                       (1000.0, True)])
def test_a_recorded_window_counts_the_steps_and_its_internal_samples(
        speed_rpm: float, fixed_step: bool) -> None:
    """What the batch path evaluates for a run through the accelerometer: the steps of its
    integration (all of them on event boundaries; a fixed step stops at the last internal
    sample the window reads) and the internal samples from ``half`` before the window's first
    output sample to ``half`` after its last that no step's first stage serves (counted from
    the boundaries' and samples' times, :func:`_own_evaluations`)."""
    params = Parameters(fault=CompoundFault.preset("de3")).with_speed(speed_rpm)
    plan = plan_run(params, SolverSettings(duration_s=0.2, settle_s=0.05),
                    fixed_step=fixed_step)
    inner, sensor = plan.integration, plan.sensor
    assert inner is not None and sensor is not None
    first, last = plan.recorded_rows()
    m = sensor.oversample
    assert (first, last) == (plan.n_settle * m - sensor.half,
                             (plan.n_settle + plan.n_window - 1) * m + sensor.half)
    assert last < inner.n_steps  # the integration goes on past what the window reads
    own = _own_evaluations(inner, False, (first, last))
    if fixed_step:
        assert own == 0  # every internal sample is a step's start, but the last
        steps = last  # the loop stops there, and evaluates that sample once more
        assert plan.force_evaluations(window_only=True) == 4 * steps + 1
    else:
        assert own > (last - first) // 2  # most internal samples lie inside the steps
        assert plan.force_evaluations(window_only=True) == 4 * inner.integration_steps + own
    assert plan.force_evaluations(window_only=True) < plan.force_evaluations()
