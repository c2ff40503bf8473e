"""One run path: ``simulate(params, settings, speed=...)`` takes a constant speed or a speed
profile and returns one result type; the engines come from one table; a simulated and a
measured run-up share one order analysis."""

from __future__ import annotations

import numpy as np
import pytest

from millvib.analysis.orders import AngleSignal, analyse_orders
from millvib.errors import MillvibError
from millvib.integrate.engines import ENGINES, engine, integrate_reference
from millvib.mill import model
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.runup import SpeedProfile
from millvib.simulate import SimulationResult, plan_runup, run_up, simulate

P = Parameters(fault=CompoundFault.preset("de3"))


@pytest.mark.parametrize(("backend", "duration_s", "settle_s"),
                         [("fast", 0.31, 0.3), ("reference", 0.004, 0.0)])
def test_a_speed_number_is_the_speed_in_params(backend: str, duration_s: float,
                                               settle_s: float) -> None:
    settings = SolverSettings(duration_s=duration_s, settle_s=settle_s, backend=backend)
    given = simulate(P, settings, speed=1700.0)
    inside = simulate(P.with_speed(1700.0), settings)
    default = simulate(P, settings)
    assert given.params.operation.speed_rpm == 1700.0 != P.operation.speed_rpm
    assert given.plan == inside.plan != default.plan
    assert np.array_equal(given.states, inside.states)
    assert np.array_equal(given.bearing_force, inside.bearing_force)
    assert given.profile is None and given.summary()["speed_rpm"] == 1700.0


def test_a_speed_profile_is_the_reference_run_along_its_schedule() -> None:
    """The run-up through simulate is the readable RK4 on the model's right-hand side along
    the profile's schedule, from the constants at the first speed, on the run-up's grid."""
    profile = SpeedProfile.ramp(800.0, 1100.0, 0.004)
    r = simulate(P, SolverSettings(backend="reference"), speed=profile)
    assert isinstance(r, SimulationResult) and r.profile is profile
    plan = plan_runup(P, profile, SolverSettings())
    assert r.plan == plan and plan.boundaries is None  # a varying speed: a fixed step
    states, force = integrate_reference(model.prepare(P.with_speed(800.0)), plan,
                                        schedule=profile.schedule(P.bearing))
    assert np.array_equal(r.states, states) and np.array_equal(r.bearing_force, force)
    assert np.array_equal(r.speed_rpm, np.interp(r.time, [0.0, 0.004], [800.0, 1100.0]))


def test_run_up_is_simulate_along_the_profile() -> None:
    profile = SpeedProfile.ramp(500.0, 900.0, 0.02)
    a = run_up(P, profile)
    b = simulate(P, speed=profile)
    assert type(a) is type(b) is SimulationResult
    assert np.array_equal(a.states, b.states) and np.array_equal(a.bearing_force,
                                                                 b.bearing_force)
    assert {k: v for k, v in a.summary().items() if k != "elapsed_s"} == {
        k: v for k, v in b.summary().items() if k != "elapsed_s"}


def test_a_steady_run_has_no_speed_profile_views() -> None:
    r = simulate(P, SolverSettings(duration_s=0.31, settle_s=0.3))
    with pytest.raises(MillvibError, match="speed=SpeedProfile"):
        r.track("BPFI")


@pytest.mark.parametrize("bad", ["1200", [1200.0], (0.0, 1.0)])
def test_speed_of_another_type_is_refused(bad: object) -> None:
    with pytest.raises(TypeError, match="speed: expected"):
        simulate(P, speed=bad)  # type: ignore[arg-type]


def test_engines_come_from_one_table() -> None:
    assert list(ENGINES) == ["reference", "fast"]
    assert engine("fast") is ENGINES["fast"] and engine("reference") is ENGINES["reference"]
    with pytest.raises(MillvibError) as info:
        engine("gpu", "run.backend")
    assert str(info.value) == "run.backend = 'gpu': allowed reference, fast"


def test_the_order_analysis_reads_a_known_order_sine() -> None:
    """A sine of order 7.25 and amplitude 3 on an angle grid of 64 samples a revolution over
    40 revolutions: the order spectra (whole run and each half) peak there with the sine's
    amplitude (to the Hann window's scalloping at most), and the track reads 3."""
    spr, revs = 64, 40
    rev = np.arange(revs * spr + 1) / spr
    sig = AngleSignal(revolution=rev, time_s=rev / 10.0, x=3.0 * np.sin(2 * np.pi * 7.25 * rev),
                      samples_per_rev=spr)
    out = analyse_orders(sig, {"line": 7.25}, 20.0, 20.0, 8.0, (np.array([0.0, 4.0]),
                                                                 np.array([600.0, 600.0])))
    assert out.n_fft == 4096
    for amp in (out.amplitude, *out.halves):
        i = int(np.argmax(amp))
        assert abs(out.order[i] - 7.25) <= 1.5 / revs * 2
        assert 3.0 * 0.85 <= amp[i] <= 3.0 * 1.01
    track = out.tracks["line"]
    np.testing.assert_allclose(track.amplitude, 3.0, rtol=2e-3)
    assert np.all(track.speed_rpm == 600.0)
