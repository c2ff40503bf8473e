"""The simulated accelerometer: its filter against closed-form sines, the run's output
against refinement and against a finely integrated run, the batch path, files, identify."""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings

import numpy as np
import pytest

from millvib import CompoundFault, Parameters, SolverSettings
from millvib.analysis import amplitude_spectrum, indicators
from millvib.integrate.accelerometer import (
    PASSBAND_RIPPLE,
    STOPBAND_DB,
    Accelerometer,
    band_of,
)
from millvib.simulate import plan_run, run_many, simulate

FS, BW = 51200.0, 20000.0


def _sine_through(sensor: Accelerometer, f_hz: float, n_out: int = 4096) -> tuple[float, float]:
    """Amplitude of the recorded x2 and a2 (the F_b channel with m2 = 1 and no structure
    terms) of x2 = sin(2 pi f t), v2 its closed-form derivative, over the middle of the
    record, relative to the closed-form amplitudes (1 and (2 pi f)^2)."""
    m = sensor.oversample
    n_int = (n_out - 1) * m + sensor.half + 1
    t = np.arange(n_int) * sensor.internal_dt_s
    w = 2 * math.pi * f_hz
    states = np.zeros((n_int, 6))
    states[:, 1] = np.sin(w * t)
    states[:, 4] = w * np.cos(w * t)
    out, a2 = sensor.record(states, n_out, (1.0,), (0.0, 0.0, 0.0))
    mid = slice(n_out // 4, 3 * n_out // 4)
    tj = np.arange(n_out)[mid] / sensor.sample_rate_hz
    # least-squares amplitude against the closed-form sine and cosine at the output times
    basis = np.column_stack((np.sin(w * tj), np.cos(w * tj)))
    ax = np.linalg.lstsq(basis, out[mid, 1], rcond=None)[0]
    aa = np.linalg.lstsq(basis, -a2[mid] / w**2, rcond=None)[0]
    return float(np.hypot(*ax)), float(np.hypot(*aa))


@pytest.mark.parametrize("oversample", [4, 8])
@pytest.mark.parametrize("f_hz", [50.0, 1000.0, 7300.0, 15000.0, 19900.0])
def test_a_sine_in_the_band_passes_within_the_stated_ripple(f_hz: float, oversample: int):
    sensor = Accelerometer(FS, BW, oversample)
    gx, ga = _sine_through(sensor, f_hz)
    assert abs(gx - 1.0) < PASSBAND_RIPPLE
    assert abs(ga - 1.0) < PASSBAND_RIPPLE


@pytest.mark.parametrize("f_hz", [25600.0, 31000.0, 80000.0, 150000.0])
def test_a_sine_above_the_nyquist_is_attenuated_by_the_stop_band(f_hz: float):
    sensor = Accelerometer(FS, BW, 8)
    gx, ga = _sine_through(sensor, f_hz)
    limit = 10 ** (-STOPBAND_DB / 20) * 1.5  # the Kaiser design's ripple, with room
    assert gx < limit and ga < limit


def _case(severity: str, rpm: float) -> Parameters:
    return Parameters(fault=CompoundFault.preset(severity)).with_speed(rpm)


def _quantities(r) -> dict[str, float]:
    s = r.scalars()
    return {k: s[k] for k in ("x2_p2p_m", "a2_peak_m_s2", "a2_rms_m_s2", "a2_crest",
                              "a2_kurtosis")}


def _refinement(params: Parameters, settings: SolverSettings) -> dict[str, float]:
    doubled = dataclasses.replace(settings, steps_per_period=2 * settings.steps_per_period,
                                  steps_per_event=2 * settings.steps_per_event)
    a, b = _quantities(simulate(params, settings)), _quantities(simulate(params, doubled))
    return {k: abs(a[k] / b[k] - 1.0) for k in a}


def test_refining_the_integration_changes_the_outputs_by_at_most_1e_3():
    change = _refinement(_case("de3", 1000.0), SolverSettings(duration_s=0.36))
    assert max(change.values()) < 1e-3, change


def _bands(a2: np.ndarray, dt: float, top: float) -> np.ndarray:
    f, amp = amplitude_spectrum(a2, dt, None)
    edges = np.arange(0.0, top + 1e-9, 2000.0)
    return np.array([np.sqrt(np.sum(amp[(f >= lo) & (f < hi)] ** 2))
                     for lo, hi in itertools.pairwise(edges)])


def _band_errors(params: Parameters, settings: SolverSettings) -> np.ndarray:
    run = simulate(params, settings)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fine = simulate(params, dataclasses.replace(settings, dt_s=2e-6))
    assert fine.plan.dt_s == run.plan.dt_s and fine.plan.n_window == run.plan.n_window
    top = 0.8 * settings.bandwidth_hz
    ref = _bands(fine.steady("a2"), fine.plan.dt_s, top)
    return np.abs(_bands(run.steady("a2"), run.plan.dt_s, top) / ref - 1.0)


def test_the_a2_spectrum_matches_a_finely_integrated_run_in_every_2_khz_band():
    err = _band_errors(_case("de3", 1000.0), SolverSettings(duration_s=0.36))
    assert err.size == 8 and np.all(err < 0.02), err


@pytest.mark.slow
@pytest.mark.parametrize(("severity", "rpm"), [("de3", 1000.0), ("de6", 2300.0)])
def test_the_issue_cases_match_the_fine_run_and_do_not_move_on_refinement(severity: str,
                                                                            rpm: float):
    params, settings = _case(severity, rpm), SolverSettings(duration_s=0.8)
    err = _band_errors(params, settings)
    assert np.all(err < 0.02), err
    change = _refinement(params, settings)
    assert max(change.values()) < 1e-3, change


def test_the_output_is_on_the_accelerometer_grid_and_the_window_whole_samples():
    p, s = _case("de3", 1000.0), SolverSettings(duration_s=0.36, sample_rate_hz=25600.0,
                                                  bandwidth_hz=10000.0)
    plan = plan_run(p, s)
    assert plan.dt_s == 1.0 / 25600.0
    assert plan.n_window == math.ceil((0.36 - 0.3) * 25600 * (1 - 1e-12))
    assert plan.integration is not None and plan.integration.dt_s * 4 == pytest.approx(
        plan.dt_s, rel=1e-15)
    r = simulate(p, s)
    assert r.states.shape == (plan.n_steps + 1, 6)
    f, _ = r.spectrum("a2", None)
    assert f[1] == pytest.approx(1.0 / plan.window_s, rel=1e-12)


def test_the_batch_path_records_what_simulate_records():
    p, s = _case("de3", 1000.0), SolverSettings(duration_s=0.33)
    one = simulate(p, s)
    [point] = run_many([p], s, threads=1)
    ind = indicators(one.steady("a2"))
    assert point.x2_p2p_m == pytest.approx(one.scalars()["x2_p2p_m"], rel=1e-12)
    assert point.indicators.peak == pytest.approx(ind.peak, rel=1e-12)
    assert point.indicators.rms == pytest.approx(ind.rms, rel=1e-12)
    assert point.indicators.kurtosis == pytest.approx(ind.kurtosis, rel=1e-12)


def test_files_state_the_sample_rate_and_the_band():
    r = simulate(_case("de3", 1000.0), SolverSettings(duration_s=0.31, sample_rate_hz=25600.0,
                                                        bandwidth_hz=10000.0))
    attrs = r.to_xarray().attrs
    assert attrs["sample_rate_hz"] == 25600.0 and attrs["bandwidth_hz"] == 10000.0


@pytest.mark.parametrize(("fs", "bw"), [(51200.0, 25600.0), (51200.0, 30000.0),
                                        (10000.0, -5.0)])
def test_a_band_the_sample_rate_cannot_carry_is_refused(fs: float, bw: float):
    from millvib.config import parse_config
    from millvib.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        parse_config({"run": {"sample_rate_hz": fs, "bandwidth_hz": bw}})
    text = str(info.value)
    assert "bandwidth_hz" in text and "\n" not in text


def test_identify_simulates_at_the_recordings_rate_and_band():
    from millvib.diagnosis.signals import Recording
    from millvib.identify.core import simulation_settings

    rec = Recording(np.zeros(4096), 20000.0, "test", "a2", "test")
    s = simulation_settings(rec, 5e-6, 4096)
    assert s.sample_rate_hz == 20000.0 and s.bandwidth_hz == pytest.approx(20000.0 / 2.56)
    stated = dataclasses.replace(rec, bandwidth_hz=6000.0)
    assert simulation_settings(stated, 5e-6, 4096).bandwidth_hz == 6000.0
    assert band_of(12800.0, None) == 5000.0
    plan = plan_run(_case("de3", 1000.0), s)
    assert plan.dt_s == 1.0 / 20000.0 and plan.n_window == 4096


def test_a_short_settling_part_is_warned_about():
    from millvib.errors import ResolutionWarning

    with pytest.warns(ResolutionWarning, match="anti-alias filter"):
        plan_run(_case("de3", 1000.0), SolverSettings(duration_s=0.05, settle_s=1e-4))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ResolutionWarning)
        plan_run(_case("de3", 1000.0), SolverSettings(duration_s=0.05, settle_s=0.001))


def test_a_coarse_fixed_step_is_taken_whole_and_both_engines_agree() -> None:
    """A user step coarser than the internal grid is the largest whole number of its
    intervals not above it (so a study of the step's own numerical damping sees that step),
    the samples inside each step coming from dense output; the two engines agree on it."""
    p = Parameters(fault=CompoundFault.preset("de3")).with_speed(1000.0)
    s = SolverSettings(dt_s=1e-4, duration_s=0.06, settle_s=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # coarser than the resolution rule, on purpose
        plan = plan_run(p, s)
        fast = simulate(p, s)
        ref = simulate(p, dataclasses.replace(s, backend="reference"))
    inner, h = plan.integration, plan.sensor.internal_dt_s
    assert inner is not None and inner.boundaries is not None
    steps = np.diff(inner.boundaries)
    assert steps.max() == pytest.approx(math.floor(1e-4 / h) * h, rel=1e-12)
    assert steps.max() <= 1e-4 and steps.max() > 1e-4 - h
    scale = np.abs(ref.states).max(axis=0)
    assert np.all(np.abs(fast.states - ref.states) <= 1e-9 * scale)


@pytest.mark.parametrize(("fs", "bw"), [(51200.0, 20000.0), (25600.0, 25600.0 / 2.56),
                                        (12000.0, 12000.0 / 2.56)])
def test_shipped_filter_is_scipys_design(fs: float, bw: float) -> None:
    """The taps shipped for the usual band (so that a run loads no scipy.signal) are those
    scipy's firwin2 designs for it, to rounding."""
    from millvib.integrate.accelerometer import design, design_taps

    shipped, designed = design(fs, bw, 4), design_taps(fs, bw, 4)
    assert shipped.size == designed.size
    assert np.max(np.abs(shipped - designed)) <= 1e-12 * np.max(np.abs(designed))


def test_filter_is_the_convolution_with_the_taps_decimated() -> None:
    """The polyphase convolution of :meth:`Accelerometer.filter` against numpy's direct one,
    and a sample's value independent of how much around it is filtered (bit for bit)."""
    sensor = Accelerometer(FS, BW, 4)
    x = np.random.default_rng(3).standard_normal((4000, 2))
    taps = sensor.taps
    direct = np.stack([np.convolve(x[:, i], taps, mode="valid")[::4] for i in range(2)], 1)
    got = sensor.filter(x)
    assert got.shape == direct.shape
    assert np.max(np.abs(got - direct)) <= 1e-12 * np.max(np.abs(direct))
    part = sensor.filter(x[400:2400])  # output samples 100 .. of the whole
    assert np.array_equal(part, got[100 : 100 + part.shape[0]])


def test_recording_some_columns_gives_those_columns_of_the_whole_record() -> None:
    """The batch path records x1, x2, v1, v2 and F_b only: those samples are the same, bit for
    bit, as when every column is recorded; the columns left out are NaN, never a number."""
    from millvib.integrate.accelerometer import A2_STATES

    sensor = Accelerometer(FS, BW, 4)
    rng = np.random.default_rng(5)
    n_out = 300
    n_int = (n_out - 1) * 4 + sensor.half + 1
    states, force = rng.standard_normal((n_int, 6)), rng.standard_normal(n_int)
    events = np.array([50.3, 611.5]) * sensor.internal_dt_s
    args = (states, n_out, (3.0,), (0.5, 2.0, 7.0), force, events)
    whole, fb = sensor.record(*args)
    part, fb_part = sensor.record(*args, columns=A2_STATES)
    assert np.array_equal(fb_part, fb)
    assert np.array_equal(part[:, list(A2_STATES)], whole[:, list(A2_STATES)])
    assert np.all(np.isnan(part[:, [2, 5]])) and np.all(np.isfinite(whole))
