"""A run-up through the de3 primary resonance BPFI = f1 (about 331 r/min).

Slow (31 r/min in 20 s, the BPFI line sweeping 0.58 Hz/s, Lewis' rate (d omega/dt)/omega_1^2
about 0.01 zeta_1^2): the tracked BPFI amplitude peaks at the steady value, measured here on
steady runs near the crossing with an exact-frequency Hann DFT written in this test (observed:
within 0.5 %). Fast (170 r/min in 2 s, 32 Hz/s, rate about 0.6 zeta_1^2): a lower and later
peak, as a resonance passed at a finite rate has. The tracked amplitude of a fast ramp is also
lowered by the tracking window (six revolutions average the response over 8 Hz of the sweep),
so the mill's fast/steady ratio is compared with that of an independent single-mode model
(f1 and zeta_1 of the structure, driven along the same shaft angle, solved by scipy's lsim)
passed through the same analysis; the single-mode model's own response shows the finite-rate
effect without any analysis: a peak below the steady one, after the crossing.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.integrate import kernels
from millvib.mill import model
from millvib.mill.structure import modal_analysis
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.runup import SpeedProfile, analysis
from millvib.simulate import plan_run, simulate

BASE = Parameters(fault=CompoundFault.preset("de3"))
MODES = modal_analysis(BASE.mill)
F1, ZETA1 = float(MODES.natural_frequencies_hz[0]), float(MODES.damping_ratios[0])
PER_RPM = characteristic_frequencies(BASE.bearing, 1.0)
ORDER = PER_RPM.bpfi / PER_RPM.f_axis
CROSSING = F1 / PER_RPM.bpfi  # [r/min]
HOLD = 0.3  # [s] of settling at the first speed


def steady_peak() -> float:
    """Largest BPFI amplitude of steady runs within 2 % of the crossing [m]."""
    speeds = CROSSING * (1.0 + np.linspace(-0.02, 0.02, 9))
    points = [BASE.with_speed(float(n)) for n in speeds]
    settings = SolverSettings(duration_s=1.3, settle_s=0.3)
    plans = [plan_run(p, settings) for p in points]
    windows = kernels.run_batch([model.prepare(p) for p in points], plans)
    amps = []
    for n, plan, (x2, _) in zip(speeds, plans, windows, strict=True):
        t = np.arange(x2.size) * plan.dt_s
        w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(x2.size) / x2.size)
        f = n * PER_RPM.bpfi
        amps.append(2 * abs(np.sum(w * (x2 - x2.mean()) * np.exp(-2j * np.pi * f * t)))
                    / w.sum())
    assert int(np.argmax(amps)) not in (0, len(amps) - 1)  # the peak is inside the scan
    return max(amps)


def ramp_angle(t: np.ndarray, lo: float, hi: float, ramp_s: float) -> np.ndarray:
    """Roll angle of hold-then-ramp by hand [rad]."""
    w0, w1 = 2 * math.pi * lo / 60, 2 * math.pi * hi / 60
    acc = (w1 - w0) / ramp_s
    return np.where(t < HOLD, w0 * t, np.where(
        t < HOLD + ramp_s, w0 * t + 0.5 * acc * (t - HOLD) ** 2,
        w0 * (HOLD + ramp_s) + 0.5 * acc * ramp_s**2 + w1 * (t - HOLD - ramp_s)))


def test_slow_and_fast_passage_of_the_bpfi_f1_resonance() -> None:
    steady = steady_peak()
    slow = simulate(BASE, speed=SpeedProfile.ramp(315.0, 346.0, 20.0, hold_before_s=HOLD))
    s_track = slow.track("BPFI", step_revolutions=0.1)
    i = int(np.argmax(s_track.amplitude))
    assert abs(s_track.amplitude[i] / steady - 1.0) < 0.15, (s_track.amplitude[i], steady)
    assert abs(s_track.speed_rpm[i] / CROSSING - 1.0) < 0.01

    lo, hi, ramp_s = 250.0, 420.0, 2.0
    fast = simulate(BASE, speed=SpeedProfile.ramp(lo, hi, ramp_s, hold_before_s=HOLD))
    f_track = fast.track("BPFI", step_revolutions=0.1)
    j = int(np.argmax(f_track.amplitude))
    assert f_track.amplitude[j] < 0.8 * s_track.amplitude[i]  # lower
    assert f_track.speed_rpm[j] > s_track.speed_rpm[i] + 1.0  # later (a run-up: faster)

    # the single-mode model along the same shaft angle, unit force at the BPFI order
    t = fast.time
    theta = ramp_angle(t, lo, hi, ramp_s)
    assert np.allclose(theta, fast.roll_angle, rtol=1e-12, atol=1e-9)
    omega = 2 * math.pi * F1
    mode = scipy.signal.StateSpace([[0.0, 1.0], [-omega**2, -2 * ZETA1 * omega]], [[0.0], [1.0]],
                                   [[1.0, 0.0]], [[0.0]])
    _, q, _ = scipy.signal.lsim(mode, np.cos(ORDER * theta), t)
    h_max = 1.0 / (omega**2 * 2 * ZETA1 * math.sqrt(1 - ZETA1**2))  # steady peak of |H|
    after = t > HOLD
    k = int(np.argmax(np.abs(q[after])))
    assert np.abs(q[after]).max() < 0.97 * h_max  # finite rate: below the steady peak ...
    assert fast.profile.speed_at(t[after][k]) > CROSSING * 1.005  # ... and after the crossing
    q_track = analysis.track_order(analysis.resample_to_angle(q, t, theta, 60.0), ORDER,
                                   (fast.profile.time_s, fast.profile.speed_rpm),
                                   revolutions=f_track.revolutions, step_revolutions=0.1)
    mill_ratio = f_track.amplitude[j] / steady
    mode_ratio = float(q_track.amplitude.max()) / h_max
    assert abs(mill_ratio / mode_ratio - 1.0) < 0.25, (mill_ratio, mode_ratio)
