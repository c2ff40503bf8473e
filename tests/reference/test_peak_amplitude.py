"""The amplitude of a line between bins: :func:`millvib.analysis.spectrum.peak_amplitude`.

Independent answers: a sine synthesised here with a known amplitude (1, or 2.5) and
frequency; the Hann window's scalloping loss halfway between bins, 2/pi / (1 - 1/4) = 0.8488
(its spectrum sinc(d) / (1 - d^2) at d = 1/2), computed by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.analysis.spectrum import (
    amplitude_spectrum,
    hann_response,
    interpolated_peak,
    peak_amplitude,
)

FS, N = 1000.0, 1000  # 1 Hz bins
T = np.arange(N) / FS


def _peak_index(amp) -> int:
    return int(np.argmax(amp))


def test_hann_response_by_hand():
    assert hann_response(0.0) == 1.0
    assert hann_response(0.5) == pytest.approx((2 / math.pi) / 0.75, rel=1e-12)
    assert hann_response(1.0) == 0.5 and hann_response(-1.0) == 0.5
    assert hann_response(2.0) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("u", np.linspace(0.0, 1.0, 20))
def test_unit_sine_between_two_bins_reads_one(u):
    """20 frequencies from bin 100 to bin 101: the bin itself reads down to 0.849, the
    corrected amplitude within 1 % of 1 and the frequency within 1 % of a bin."""
    f0 = 100.0 + u
    freq, amp = amplitude_spectrum(np.sin(2 * math.pi * f0 * T + 0.4), 1.0 / FS)
    i = _peak_index(amp)
    f, a = interpolated_peak(freq, amp, i)
    assert a == pytest.approx(1.0, rel=0.01)
    assert peak_amplitude(freq, amp, i) == a
    assert f == pytest.approx(f0, abs=0.01)


def test_halfway_the_bin_reads_the_scalloping_loss_and_the_correction_removes_it():
    freq, amp = amplitude_spectrum(2.5 * np.sin(2 * math.pi * 200.5 * T), 1.0 / FS)
    i = _peak_index(amp)
    assert amp[i] == pytest.approx(2.5 * 0.8488, rel=2e-3)
    assert peak_amplitude(freq, amp, i) == pytest.approx(2.5, rel=1e-3)


@pytest.mark.parametrize("u", [0.1, 0.33, 0.5, 0.77])
def test_zero_padded_spectrum_with_its_natural_resolution(u):
    """A spectrum zero-padded to 4 times the record (bins of 1/4 natural bin), as an order
    spectrum is: the natural bin width is given, and the amplitude is within 1 %."""
    f0 = 120.0 + u
    x = np.sin(2 * math.pi * f0 * T)
    w = 0.5 - 0.5 * np.cos(2 * math.pi * np.arange(N) / N)
    amp = np.abs(np.fft.rfft(x * w, 4 * N)) * 2 / w.sum()
    freq = np.fft.rfftfreq(4 * N, 1 / FS)
    i = _peak_index(amp)
    f, a = interpolated_peak(freq, amp, i, resolution_hz=FS / N)
    assert a == pytest.approx(1.0, rel=0.01)
    assert f == pytest.approx(f0, abs=0.01)


def test_with_noise_and_a_second_line_far_away():
    rng = np.random.default_rng(4)
    x = (np.sin(2 * math.pi * 150.37 * T) + 0.5 * np.sin(2 * math.pi * 310.8 * T)
         + 1e-3 * rng.standard_normal(N))
    freq, amp = amplitude_spectrum(x, 1.0 / FS)
    i1 = int(np.argmax(np.where(freq < 200, amp, 0)))
    i2 = int(np.argmax(np.where(freq > 200, amp, 0)))
    assert peak_amplitude(freq, amp, i1) == pytest.approx(1.0, rel=0.01)
    assert peak_amplitude(freq, amp, i2) == pytest.approx(0.5, rel=0.01)


def test_ends_and_bins_off_a_peak_read_as_they_are():
    freq, amp = amplitude_spectrum(np.sin(2 * math.pi * 100.3 * T), 1.0 / FS)
    i = _peak_index(amp)
    assert interpolated_peak(freq, amp, i + 1) == (float(freq[i + 1]), float(amp[i + 1]))
    assert interpolated_peak(freq, amp, 0) == (0.0, float(amp[0]))
    last = freq.size - 1
    assert interpolated_peak(freq, amp, last) == (float(freq[last]), float(amp[last]))


@pytest.mark.parametrize("kwargs, match", [
    ({"index": 5000}, "index"), ({"index": -1}, "index"), ({"index": 2.0}, "index"),
    ({"index": True}, "index"), ({"index": 10, "resolution_hz": 0.5}, "resolution_hz"),
    ({"index": 10, "resolution_hz": float("nan")}, "resolution_hz"),
])
def test_bad_arguments_name_the_argument(kwargs, match):
    freq, amp = amplitude_spectrum(np.sin(2 * math.pi * 100.3 * T), 1.0 / FS)
    with pytest.raises(ValueError, match=match):
        peak_amplitude(freq, amp, **kwargs)


def test_mismatched_arrays_are_refused():
    with pytest.raises(ValueError, match="freq, amp"):
        peak_amplitude(np.arange(10.0), np.ones(9), 3)
