"""Cepstral prewhitening, the speed estimate and the grade rule, each against what it must do
by construction (hand-built spectra and signals; nothing here is computed by the code under
test to be compared with itself)."""

from __future__ import annotations

import numpy as np
import pytest

from millvib.diagnosis.lines import LineResult
from millvib.diagnosis.prewhiten import cepstral_prewhiten
from millvib.diagnosis.speed import estimate_speed
from millvib.diagnosis.verdict import grade_components, threshold_db


def test_prewhitening_flattens_the_spectrum_and_keeps_the_phases():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(4096) + 5.0 * np.sin(2 * np.pi * 0.1 * np.arange(4096))
    y = cepstral_prewhiten(x)
    X, Y = np.fft.rfft(x - x.mean()), np.fft.rfft(y)
    np.testing.assert_allclose(np.abs(Y[1:]), 1.0, rtol=1e-9)
    np.testing.assert_allclose(np.angle(Y[1:] * np.conj(X[1:])), 0.0, atol=1e-9)
    assert abs(Y[0]) < 1e-9


def test_prewhitening_takes_out_tones_and_leaves_randomly_spaced_impulses():
    """Strong tones over a train of impulses whose spacing jitters (as rollers slip): before,
    the tones dominate (kurtosis near that of sines); after, the impulses do."""
    rng = np.random.default_rng(3)
    n = 20000
    t = np.arange(n)
    x = 0.01 * rng.standard_normal(n)
    where = np.cumsum(rng.normal(400.0, 8.0, 45)).astype(int)
    x[where[where < n]] += 1.0
    for f, a in ((0.013, 20.0), (0.031, 10.0), (0.17, 5.0)):
        x += a * np.sin(2 * np.pi * f * t)

    def kurt(v):
        v = v - v.mean()
        return float(np.mean(v**4) / np.mean(v**2) ** 2)

    y = cepstral_prewhiten(x)
    assert kurt(x) < 3.0 < 10.0 < kurt(y)
    assert set(np.argsort(np.abs(y))[-20:]) <= set(where)


def _spectrum(n: int, df: float, lines: dict[float, float], seed: int = 0):
    rng = np.random.default_rng(seed)
    f = np.arange(n) * df
    a = np.abs(rng.standard_normal(n) + 1j * rng.standard_normal(n))
    for hz, amp in lines.items():
        a[round(hz / df)] = amp
    return f, a


def test_the_speed_follows_the_shaft_harmonics_within_the_tolerance():
    """Shaft harmonics at 29.7 Hz, speed stated as 1800 r/min (30 Hz, 1 % off)."""
    df = 0.05
    f, a = _spectrum(40000, df, {k * 29.7: 60.0 for k in range(1, 11)})
    est = estimate_speed((f, a), 1800.0, 0.02)
    assert est.source == "shaft harmonics"
    assert est.estimated_rpm == pytest.approx(60 * 29.7, abs=60 * df / 10)
    assert "1800" in (est.note() or "")
    far = estimate_speed((f, a), 1800.0 * 1.05, 0.02)
    assert far.source == "stated"  # 29.7 Hz is 4.8 % below: outside the 2 % range


def _line(name, k, hz, snr, spectrum="envelope", order=0):
    return LineResult(name, k, spectrum, hz, hz, 10 ** (snr / 20), 1.0, snr, threshold_db(20),
                      snr >= threshold_db(20), order, "f_axis" if order else "")


def test_grades_follow_the_rule_on_hand_made_evidence():
    fa = 10.0
    bins = {"direct": 0.1, "envelope": 0.1}
    strong = 30.0
    outer = [_line("BPFO", k, k * 35.8, strong) for k in range(1, 4)]
    # inner pair without sidebands: probable; a BPFI harmonic on 3 x BPFO is explained
    inner = [_line("BPFI", 1, 54.2, 20.0), _line("BPFI", 2, 108.4, 20.0),
             _line("BPFI", 3, 3 * 35.8, 25.0)]
    roller = [_line("2xBSF", k, k * 47.1, 5.0) for k in range(1, 4)]
    verdicts, grades = grade_components(outer + inner + roller, [], ["outer race", "inner race",
                                        "roller"], fa, bins)
    g = {x.component: x for x in grades}
    assert g["outer race"].grade == "clear" and verdicts[0].detected
    assert g["inner race"].grade == "probable"
    assert g["inner race"].excluded == {3: "BPFO harmonic 3"}
    assert g["roller"].grade == "not found"
    # with a shaft sideband of a counted harmonic the inner race is clear
    side = [_line("BPFI", 1, 54.2 + fa, 20.0, order=1)]
    _, grades = grade_components(outer + inner + roller, side, ["inner race"], fa, bins)
    assert grades[0].grade == "clear" and grades[0].sidebands == 1
    # a family on shaft harmonics is indistinguishable however strong
    on_shaft = [_line("BPFO", k, k * 4 * fa, strong) for k in range(1, 4)]
    _, grades = grade_components(on_shaft, [], ["outer race"], fa, bins)
    assert grades[0].grade == "not found"
    assert grades[0].excluded == {1: "shaft harmonic 4", 2: "shaft harmonic 8",
                                  3: "shaft harmonic 12"}


@pytest.mark.parametrize("offset", [0.0, 0.25, 0.5, 0.75])
def test_a_line_between_bins_is_reported_at_its_amplitude(offset):
    """A unit sine at BPFO placed a fraction of a bin off the grid reads 1 within 1 % in the
    line reported (the peak bin itself reads down to 0.85); the SNR keeps the bin."""
    import millvib
    from millvib.bearing.kinematics import characteristic_frequencies
    from millvib.parameters import BearingGeometry

    fs, n = 12800.0, 25600
    df = fs / n
    f0 = (round(characteristic_frequencies(BearingGeometry(), 1800.0).bpfo / df) + offset) * df
    t = np.arange(n) / fs
    x = 0.01 * np.random.default_rng(0).standard_normal(n) + np.sin(2 * np.pi * f0 * t)
    r = millvib.analyze(x, fs, 1800.0, speed_tolerance=0)
    ln = next(v for v in r.lines if v.name == "BPFO" and v.harmonic == 1
              and v.spectrum == "direct")
    assert ln.amplitude == pytest.approx(1.0, rel=0.01)
    assert ln.bin_amplitude <= ln.amplitude
    assert ln.snr_db == pytest.approx(20 * np.log10(ln.bin_amplitude / ln.floor))
