"""The pieces of the diagnosis against independent answers: closed forms, scipy.stats, and
signals whose spectra are known."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.stats

from millvib.analysis import envelope, kurtogram
from millvib.diagnosis import lines, severity, verdict

FS = 25600.0


# ---- kurtogram -------------------------------------------------------------------------

def test_kurtogram_levels_tile_the_band_as_in_antoni_2007():
    x = np.random.default_rng(0).standard_normal(2**15)
    kg = kurtogram.kurtogram(x, FS, max_level=5)
    assert kg.levels == (0.0, 1.0, 1.6, 2.0, 2.6, 3.0, 3.6, 4.0, 4.6, 5.0)
    counts = [len(b) for b in kg.bands]
    assert counts == [1, 2, 3, 4, 6, 8, 12, 16, 24, 32]
    for bands in kg.bands:
        assert bands[0].lo_hz == 0.0
        for a, b in itertools.pairwise(bands):
            assert b.lo_hz == pytest.approx(a.hi_hz)
        assert bands[-1].hi_hz == pytest.approx(FS / 2, rel=len(bands) / 2**14)


def test_kurtogram_of_white_noise_is_near_zero_in_every_band():
    """For complex Gaussian envelope samples K has mean 0 and sd 2/sqrt(m) (delta method:
    var|c|^4 = 20, cov(|c|^4, |c|^2) = 4, var|c|^2 = 1 for unit power: 20 - 32 + 16 = 4);
    every band lies within 5 sd."""
    n = 2**15
    x = np.random.default_rng(1).standard_normal(n)
    kg = kurtogram.kurtogram(x, FS, max_level=6)
    for bands in kg.bands:
        m = (n // 2) // len(bands)
        for b in bands:
            assert abs(b.kurtosis) < 5 * 2 / math.sqrt(m), (b, m)


def test_kurtogram_finds_the_band_of_a_band_limited_impulse_train():
    """Impulses every 10 ms ringing a 6 kHz resonance, in noise of equal power: the band of
    largest kurtosis contains 6 kHz and its kurtosis is far above the noise's."""
    rng = np.random.default_rng(2)
    n = 2**15
    train = np.zeros(n)
    train[np.arange(100, n, int(0.01 * FS))] = 1.0
    t = np.arange(int(0.005 * FS)) / FS
    ring = np.exp(-0.03 * 2 * np.pi * 6000 * t) * np.sin(2 * np.pi * 6000 * t)
    sig = np.convolve(train, ring)[:n]
    sig /= sig.std()
    x = sig + rng.standard_normal(n)
    kg = kurtogram.kurtogram(x, FS)
    assert kg.best.lo_hz <= 6000 <= kg.best.hi_hz
    assert kg.best.kurtosis > 2.0
    # The same noise alone: its largest band stays within 5 sd (2/sqrt(m)) of the
    # narrowest band.
    calm = kurtogram.kurtogram(rng.standard_normal(n), FS)
    narrowest = (n // 2) // len(calm.bands[-1])
    assert calm.best.kurtosis < 5 * 2 / math.sqrt(narrowest) < kg.best.kurtosis


def test_kurtogram_respects_the_smallest_width():
    x = np.random.default_rng(3).standard_normal(2**14)
    kg = kurtogram.kurtogram(x, FS, min_width_hz=3000.0)
    assert kg.best.width_hz >= 3000.0


# ---- envelope ----------------------------------------------------------------------------

def test_squared_envelope_spectrum_of_an_am_tone():
    """x = (1 + m cos(2 pi fm t)) cos(2 pi fc t): squared envelope (1 + m cos)^2 =
    1 + m^2/2 + 2m cos(2 pi fm t) + (m^2/2) cos(4 pi fm t), so the envelope spectrum reads
    2m at fm and m^2/2 at 2 fm (bins exact: 1 s record, integer frequencies)."""
    n = int(FS)
    t = np.arange(n) / FS
    m, fm, fc = 0.4, 50.0, 5000.0
    x = (1 + m * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)
    f, a = envelope.envelope_spectrum(x, FS, (4000.0, 6000.0))
    assert a[np.argmin(abs(f - fm))] == pytest.approx(2 * m, rel=0.01)
    assert a[np.argmin(abs(f - 2 * fm))] == pytest.approx(m * m / 2, rel=0.02)
    assert f[-1] <= 2000.0 + 1e-9


def test_bandpass_keeps_the_band_and_removes_the_rest():
    n = int(FS)
    t = np.arange(n) / FS
    inside, outside = np.sin(2 * np.pi * 5000 * t), np.sin(2 * np.pi * 500 * t)
    y = envelope.bandpass(inside + outside, FS, (4000.0, 6000.0))
    core = slice(n // 10, -n // 10)
    assert np.std(y[core] - inside[core]) < 0.02


def test_band_outside_nyquist_is_refused():
    from millvib.errors import MillvibError

    with pytest.raises(MillvibError, match="band = 100 20000"):
        envelope.check_band((100.0, 20000.0), FS)


# ---- severity ----------------------------------------------------------------------------

@pytest.mark.parametrize("quantity", ["acceleration", "velocity", "displacement"])
def test_rms_velocity_of_a_sine(quantity):
    """A sine of velocity amplitude V at 100 Hz has RMS V/sqrt(2), whatever the quantity
    recorded; lines at 5 Hz and 2 kHz lie outside 10-1000 Hz and do not count."""
    n = int(FS)
    t = np.arange(n) / FS
    w = 2 * np.pi * 100.0
    v_amp = 3e-3
    signal = {"acceleration": v_amp * w * np.cos(w * t), "velocity": v_amp * np.sin(w * t),
              "displacement": -v_amp / w * np.cos(w * t)}[quantity]
    extra = 0.2 * signal.std() * (np.sin(2 * np.pi * 5 * t) + np.sin(2 * np.pi * 2000 * t))
    got = severity.band_rms_velocity(signal + extra, FS, quantity)
    assert got == pytest.approx(v_amp / math.sqrt(2), rel=1e-6)


def test_iso_zones_follow_the_table():
    b = (2.3, 4.5, 7.1)
    assert [severity.zone(v, b) for v in (1.0, 2.3, 3.0, 4.6, 7.1, 7.2)] == \
        ["A", "A", "B", "C", "C", "D"]
    s = severity.Severity(5.0, (10.0, 1000.0)).as_dict()
    assert "guide" in s["note"]
    assert {(z["group"], z["support"]): z["zone"] for z in s["iso_10816_3"]} == {
        ("group 1 (> 300 kW)", "rigid"): "C", ("group 1 (> 300 kW)", "flexible"): "B",
        ("group 2 (15-300 kW)", "rigid"): "D", ("group 2 (15-300 kW)", "flexible"): "C"}


# ---- threshold and line search -----------------------------------------------------------

@pytest.mark.parametrize("bins", [1, 3, 20, 120])
def test_threshold_meets_its_false_alarm_probability(bins):
    """With scipy's Rayleigh law: the largest of ``bins`` bins divided by the median
    exceeds the threshold with probability PFA_PER_HARMONIC."""
    ratio = verdict.threshold_ratio(bins)
    per_bin = scipy.stats.rayleigh.sf(ratio * scipy.stats.rayleigh.median())
    assert 1 - (1 - per_bin) ** bins == pytest.approx(verdict.PFA_PER_HARMONIC, rel=1e-9)
    assert verdict.threshold_db(bins) == pytest.approx(20 * math.log10(ratio))


def _spectrum_with_tone(freq_hz, amp=1.0, floor=1e-3, seed=0):
    f = np.arange(0, 2000.0, 0.5)
    a = floor * scipy.stats.rayleigh.rvs(size=f.size, random_state=seed)
    i = round(freq_hz / 0.5)
    a[i] = amp
    return f, a


def test_line_search_finds_a_tone_inside_the_slip_window():
    f, a = _spectrum_with_tone(404.0)  # 1 % above 400 Hz
    found = lines.search_lines(f, a, "direct", {"X": 400.0}, harmonics=1)
    assert found[0].frequency_hz == 404.0 and found[0].detected
    assert found[0].snr_db == pytest.approx(
        20 * math.log10(1.0 / (1e-3 * scipy.stats.rayleigh.median())), abs=1.5)


def test_line_search_ignores_a_tone_outside_the_slip_window():
    f, a = _spectrum_with_tone(412.0)  # 3 % above 400 Hz
    found = lines.search_lines(f, a, "direct", {"X": 400.0}, harmonics=1)
    assert not found[0].detected


def test_sidebands_are_looked_for_around_the_harmonic_found():
    f, a = _spectrum_with_tone(404.0)
    a[int(424.0 / 0.5)] = 0.5  # +20 Hz: a shaft sideband at f_axis = 20 Hz
    found = lines.search_lines(f, a, "direct", {"BPFI": 400.0}, harmonics=1)
    side = lines.search_sidebands(f, a, found, {"f_axis": 20.0, "FTF": 9.0})
    plus = [s for s in side if s.order == 1]
    minus = [s for s in side if s.order == -1]
    assert plus[0].detected and plus[0].frequency_hz == 424.0
    assert not minus[0].detected
