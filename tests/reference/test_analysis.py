"""Spectrum, indicators and peak labelling against signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.analysis import (
    amplitude_spectrum,
    fault_lines,
    indicators,
    label_frequency,
    labelled_peaks,
)
from millvib.bearing.kinematics import characteristic_frequencies
from millvib.parameters import BearingGeometry

#: Exact identities evaluated in double precision over a few thousand samples.
RTOL_EXACT = 1e-9

N = 4000
DT = 1e-4  # 0.4 s record, bins every 2.5 Hz


def _t() -> np.ndarray:
    return DT * np.arange(N)


# --- amplitude spectrum ----------------------------------------------------------------

@pytest.mark.parametrize("phase", [0.0, 0.7, math.pi / 2])
def test_sine_on_a_bin_reads_its_amplitude(phase):
    A, f0 = 3.2e-8, 250.0  # bin 100
    freq, amp = amplitude_spectrum(A * np.sin(2 * math.pi * f0 * _t() + phase), DT)
    k = 100
    assert freq[k] == pytest.approx(f0, rel=1e-12)
    assert amp[k] == pytest.approx(A, rel=RTOL_EXACT)
    # The periodic Hann window's transform is N/2 at the bin and -N/4 at each neighbour,
    # so the neighbours read A/2 and every other bin 0.
    assert amp[k - 1] == pytest.approx(A / 2, rel=RTOL_EXACT)
    assert amp[k + 1] == pytest.approx(A / 2, rel=RTOL_EXACT)
    others = np.delete(amp, [k - 1, k, k + 1])
    assert np.max(others) < 1e-9 * A


def test_frequency_axis_and_truncation():
    freq, amp = amplitude_spectrum(np.sin(2 * math.pi * 250.0 * _t()), DT,
                                   max_frequency_hz=1000.0)
    assert freq[0] == 0.0
    assert np.diff(freq) == pytest.approx(np.full(freq.size - 1, 1.0 / (N * DT)), rel=1e-12)
    assert freq[-1] == pytest.approx(1000.0, rel=1e-12)
    assert amp.shape == freq.shape
    full_freq, _ = amplitude_spectrum(np.sin(2 * math.pi * 250.0 * _t()), DT)
    assert full_freq[-1] == pytest.approx(0.5 / DT, rel=1e-12)  # Nyquist for even N


def test_dc_offset_does_not_change_the_spectrum():
    x = 2.0 * np.sin(2 * math.pi * 250.0 * _t()) + 0.5 * np.cos(2 * math.pi * 600.0 * _t())
    _, a = amplitude_spectrum(x, DT)
    _, b = amplitude_spectrum(x + 7.0, DT)
    # The offset is removed with the mean; what remains is rounding of 7 + x (~1e-15).
    assert b[1:] == pytest.approx(a[1:], abs=1e-12)
    assert b[0] < 1e-12


def test_two_tones_read_their_amplitudes():
    x = 2.0 * np.sin(2 * math.pi * 250.0 * _t()) + 0.5 * np.cos(2 * math.pi * 600.0 * _t())
    freq, amp = amplitude_spectrum(x, DT)
    assert amp[100] == pytest.approx(2.0, rel=RTOL_EXACT)
    assert amp[240] == pytest.approx(0.5, rel=RTOL_EXACT)
    assert freq[240] == pytest.approx(600.0, rel=1e-12)


def test_spectrum_refuses_too_short_signals():
    with pytest.raises(ValueError, match="at least 4"):
        amplitude_spectrum([1.0, 2.0, 3.0], DT)


# --- indicators ------------------------------------------------------------------------

def test_sine_indicators_over_whole_periods():
    # cos sampled 40 times a period: the samples include the crests, so peak = A; over whole
    # periods sum cos^2 = N/2 and sum cos^4 = 3N/8, so RMS = A/sqrt(2), crest = sqrt(2) and
    # kurtosis = (3/8)/(1/2)^2 = 1.5.
    A = 4.0
    x = A * np.cos(2 * math.pi * 250.0 * _t()) + 1.25  # offset: indicators remove the mean
    ind = indicators(x)
    assert ind.peak == pytest.approx(A, rel=RTOL_EXACT)
    assert ind.rms == pytest.approx(A / math.sqrt(2), rel=RTOL_EXACT)
    assert ind.crest == pytest.approx(math.sqrt(2), rel=RTOL_EXACT)
    assert ind.kurtosis == pytest.approx(1.5, rel=RTOL_EXACT)
    assert ind.as_dict() == {"peak": ind.peak, "rms": ind.rms, "crest": ind.crest,
                             "kurtosis": ind.kurtosis}


def test_square_wave_indicators():
    A = 0.3
    x = A * np.where(np.arange(N) % 40 < 20, 1.0, -1.0)
    ind = indicators(x)
    assert ind.peak == pytest.approx(A, rel=RTOL_EXACT)
    assert ind.rms == pytest.approx(A, rel=RTOL_EXACT)
    assert ind.crest == pytest.approx(1.0, rel=RTOL_EXACT)
    assert ind.kurtosis == pytest.approx(1.0, rel=RTOL_EXACT)


def test_gaussian_noise_kurtosis_is_three():
    n = 200_000
    x = np.random.default_rng(20220101).normal(0.0, 2.0, n)
    ind = indicators(x)
    # Standard errors of the sample kurtosis and RMS of normal data: sqrt(24/n) and
    # sigma/sqrt(2n); four of them keep a seeded draw well inside.
    assert ind.kurtosis == pytest.approx(3.0, abs=4 * math.sqrt(24 / n))
    assert ind.rms == pytest.approx(2.0, abs=4 * 2.0 / math.sqrt(2 * n))


def test_impulse_train_has_high_crest_and_kurtosis():
    # One spike of height 1 every 100 samples (mean 0.01): after mean removal, peak 0.99,
    # variance p(1-p) with p = 0.01, so crest = 0.99 / sqrt(0.0099) = 9.95 and
    # kurtosis = (1 - 3p + 3p^2) / (p (1 - p)) = 0.9703 / 0.0099 = 98.01.
    x = np.zeros(N)
    x[::100] = 1.0
    p = 0.01
    ind = indicators(x)
    assert ind.crest == pytest.approx((1 - p) / math.sqrt(p * (1 - p)), rel=RTOL_EXACT)
    assert ind.kurtosis == pytest.approx((1 - 3 * p + 3 * p**2) / (p * (1 - p)),
                                         rel=RTOL_EXACT)


def test_constant_signal_has_undefined_crest_and_kurtosis():
    ind = indicators(np.full(10, 3.0))
    assert ind.peak == 0.0 and ind.rms == 0.0
    assert math.isnan(ind.crest) and math.isnan(ind.kurtosis)


def test_indicators_refuse_a_single_sample():
    with pytest.raises(ValueError, match="at least 2"):
        indicators([1.0])


# --- peak labelling --------------------------------------------------------------------

def _lines_1225() -> dict[str, float]:
    # Table 2 bearing at 1225 r/min (see test_frequencies): f_axis = 20.4167, BPFO = 402.920,
    # BPFI = 454.580 Hz; natural frequencies 122.7, 388.2, 687.8 Hz.
    fr = characteristic_frequencies(BearingGeometry(), 1225.0)
    assert fr.bpfo == pytest.approx(402.920, abs=1e-3)
    assert fr.bpfi == pytest.approx(454.580, abs=1e-3)
    return fault_lines(fr.f_axis, fr.bpfo, fr.bpfi, (122.72, 388.24, 687.78))


def test_synthetic_spectrum_lines_are_labelled():
    lines = _lines_1225()
    df = 0.5
    freq = np.arange(0.0, 6000.0, df)
    amp = np.zeros_like(freq)
    f_a = 12 * 402.920  # 4835.04 Hz
    f_b = 454.580 + 20.4167  # 474.997 Hz
    amp[round(f_a / df)] = 2e-8
    amp[round(f_b / df)] = 5e-8
    peaks = labelled_peaks(freq, amp, lines, count=5)
    assert [p.label for p in peaks] == ["BPFI+f_axis", "12*BPFO"]
    assert peaks[0].amplitude == 5e-8 and peaks[1].amplitude == 2e-8
    assert peaks[0].frequency_hz == pytest.approx(f_b, abs=df / 2)
    assert peaks[1].frequency_hz == pytest.approx(f_a, abs=df / 2)
    assert peaks[0].as_dict("amplitude_m") == {"frequency_hz": peaks[0].frequency_hz,
                                               "amplitude_m": 5e-8, "label": "BPFI+f_axis"}


def test_time_signal_lines_are_labelled_end_to_end():
    # 2 s at 20 kHz: bins every 0.5 Hz; the tones fall between bins, the window spreads them
    # over a few bins and the largest bin lies within half a bin of each tone.
    lines = _lines_1225()
    dt = 5e-5
    t = dt * np.arange(40_000)
    f_a, f_b = 12 * lines["BPFO"], lines["BPFI"] + lines["f_axis"]
    x = 2e-8 * np.sin(2 * math.pi * f_a * t) + 5e-8 * np.sin(2 * math.pi * f_b * t)
    freq, amp = amplitude_spectrum(x, dt)
    peaks = labelled_peaks(freq, amp, lines, count=2)
    assert [p.label for p in peaks] == ["BPFI+f_axis", "12*BPFO"]


def test_labels_near_a_natural_frequency_and_unknown_lines():
    lines = _lines_1225()
    # 6 * f_axis = 122.5 Hz is within 3 % of f1 = 122.72 Hz.
    assert label_frequency(6 * lines["f_axis"], lines, 0.5) == "6*f_axis (near f1)"
    # A natural frequency on its own is labelled by name.
    assert label_frequency(687.78, lines, 0.5) == "f3"
    # 1000 Hz is not within 0.2 % (2 Hz) of any known line: unlabelled.
    candidates = [k * lines["f_axis"] for k in range(1, 21)]
    candidates += [k * lines[n] for n in ("BPFO", "BPFI") for k in range(1, 31)]
    candidates += [m * lines[n] + s * k * lines["f_axis"] for n in ("BPFO", "BPFI")
                   for m in range(1, 6) for k in range(1, 4) for s in (1, -1)]
    assert min(abs(c - 1000.0) for c in candidates) > 2.0
    assert label_frequency(1000.0, lines, 0.5) == ""


def test_peaks_below_two_bins_are_ignored():
    freq = np.arange(0.0, 100.0, 1.0)
    amp = np.zeros_like(freq)
    amp[1] = 1.0  # a remnant of the removed mean at the first bin
    amp[50] = 0.1
    peaks = labelled_peaks(freq, amp, _lines_1225(), count=10)
    assert [p.frequency_hz for p in peaks] == [50.0]


def test_local_maxima_are_the_peaks_scipy_finds():
    """The labelled peaks' maxima search against scipy.signal.find_peaks (no conditions),
    on random data with flat tops, flat ends and constant arrays."""
    import scipy.signal

    from millvib.analysis.peaks import local_maxima

    rng = np.random.default_rng(7)
    arrays = [np.zeros(5), np.array([1.0, 2.0]), np.array([0.0, 1.0, 1.0, 0.0]),
              np.array([0.0, 1.0, 1.0, 1.0, 0.0, 2.0, 2.0])]
    arrays += [rng.integers(0, 4, size=int(rng.integers(0, 40))).astype(float)
               for _ in range(300)]
    arrays += [rng.random(200) for _ in range(20)]
    for a in arrays:
        assert np.array_equal(local_maxima(a), scipy.signal.find_peaks(a)[0]), a


@pytest.mark.parametrize("scale", [1e-104, 1e-160, 1.0, 1e150])
def test_indicators_of_a_sine_at_any_scale(scale: float) -> None:
    """A sine of amplitude A: crest sqrt(2), kurtosis 1.5 (closed forms), RMS A/sqrt(2),
    also where A**4 underflows or overflows a double."""
    t = np.arange(4000) / 4000.0
    ind = indicators(scale * np.sin(2 * np.pi * 10 * t))
    assert ind.crest == pytest.approx(np.sqrt(2.0), rel=1e-9)
    assert ind.kurtosis == pytest.approx(1.5, rel=1e-9)
    assert ind.rms == pytest.approx(scale / np.sqrt(2.0), rel=1e-9)
