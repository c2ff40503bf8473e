"""The feature vector the fit compares: what the fault sizes drive and a recording carries.

The same function, :func:`feature_vector`, is applied to the recording and to every simulated
candidate, both analysed by :func:`millvib.analyze` with the same settings (sampling rate,
window length, demodulation band, harmonics, slip). The features are

* ``ln A`` of harmonics 1..K of BPFO and BPFI in the direct spectrum and in the squared
  envelope spectrum (the envelope amplitude [unit^2] enters as its square root, so that every
  line feature scales like the signal), and of the first shaft sidebands (+/-1) of each BPFI
  harmonic in both spectra; each amplitude A is combined with the recording's detection
  level L of that line as sqrt(A^2 + L^2) (L = local noise floor times the detection
  threshold of :mod:`millvib.diagnosis.verdict`), so a line buried in the recording's noise
  compares as "at most L" and not by the digits of the noise;
* ``ln rms`` and ``ln kurtosis`` of the signal (the indicators).

A candidate is compared as the recording's sensor would record it: its simulated window is
analysed with white noise at the recording's level added (:func:`noise_std`, estimated from
the median of the recording's spectrum), once for each of the
:data:`millvib.identify.search.NOISE_DRAWS` draws (one), its features the mean over them.
The draws are the same for every candidate (one seed: common random numbers), so the misfit
stays a continuous function of the parameters and no candidate is favoured by its own draw;
the residuals' scale counts a candidate as one window with its own noise, compared with the
mean of the recording's windows (:func:`millvib.identify.uncertainty.feature_noise`). A
noiseless candidate would not compare like the recording: a recording's line amplitude is
the largest bin of its search window with the noise in it, so a buried line shows the
largest of the window's noise bins, 0.1-0.25 above ln L, where a noiseless candidate without
the line sits at ln L, and a noise-only recording is then fitted better by noise-sized lines
(a 0.16 mm outer pit, on the tests' white noise) than by no pit.

The misfit (:meth:`millvib.identify.search.Evaluator.residuals`) fits the envelope lines'
pattern but not their common level, which depends on the unknown gain of sensor and DAQ in
the demodulation band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from millvib.diagnosis import AnalysisResult, analyze
from millvib.diagnosis.lines import LineResult
from millvib.parameters import BearingGeometry, MillStructure

Array = NDArray[np.float64]

#: The fault lines whose harmonics and sidebands are features.
LINES = ("BPFO", "BPFI")
#: Components analysed (the races: their lines are the ones the sizes drive).
COMPONENTS = ("outer race", "inner race")
#: Sideband orders kept (shaft sidebands of BPFI).
SIDEBAND_ORDERS = (-1, 1)


@dataclass(frozen=True)
class WindowAnalysis:
    """How every window is analysed: the same for the recording and the candidates.

    ``band_hz`` is the demodulation band [Hz] (the kurtogram's choice on the whole
    recording), ``natural_frequencies_hz`` [Hz] are passed through so no candidate repeats the
    modal analysis."""

    speed_rpm: float
    fs_hz: float
    quantity: str
    band_hz: tuple[float, float]
    harmonics: int
    slip: float
    bearing: BearingGeometry
    mill: MillStructure
    natural_frequencies_hz: tuple[float, ...]

    def analyse(self, x: Array) -> AnalysisResult:
        """:func:`millvib.analyze` of one window with these settings."""
        return analyze(x, self.fs_hz, self.speed_rpm, bearing=self.bearing, mill=self.mill,
                       natural_frequencies_hz=self.natural_frequencies_hz,
                       quantity=self.quantity, band=self.band_hz, harmonics=self.harmonics,
                       slip=self.slip, components=list(COMPONENTS))


def _bin(line: LineResult) -> float:
    """The line's peak bin (what the floor and the threshold refer to), not the amplitude
    corrected between bins."""
    return line.amplitude if math.isnan(line.bin_amplitude) else line.bin_amplitude


def _rows(result: AnalysisResult) -> list[tuple[str, float, float, float]]:
    """(name, amplitude, floor, threshold ratio) of every line feature, in a fixed order."""
    rows = []
    for ln in result.lines:
        if ln.name in LINES:
            rows.append((f"{ln.spectrum}:{ln.harmonic}x{ln.name}", _bin(ln), ln.floor,
                         ln.threshold_db, ln.spectrum))
    for ln in result.sidebands:
        if ln.name == "BPFI" and ln.order in SIDEBAND_ORDERS:
            rows.append((f"{ln.spectrum}:{ln.harmonic}x{ln.name}{ln.order:+d}fr", _bin(ln),
                         ln.floor, ln.threshold_db, ln.spectrum))
    out = []
    for name, a, floor, thr_db, spectrum in rows:
        if spectrum == "envelope":  # [unit^2] -> [unit]
            a, floor = math.sqrt(max(a, 0.0)), math.sqrt(max(floor, 0.0))
            thr_db = thr_db / 2.0
        out.append((name, float(a), float(floor), 10.0 ** (thr_db / 20.0)))
    return out


def feature_names(result: AnalysisResult) -> tuple[str, ...]:
    """Names of the features of :func:`feature_vector`, in order."""
    return (*(r[0] for r in _rows(result)), "ln_rms", "ln_kurtosis")


def detection_levels(result: AnalysisResult) -> Array:
    """Detection level L of each line feature in ``result`` (the recording) [unit]: its local
    noise floor times its detection threshold (positive; a zero floor gives the smallest
    positive level of the window)."""
    rows = _rows(result)
    levels = np.array([floor * ratio for _, _, floor, ratio in rows])
    positive = levels[levels > 0]
    tiny = float(positive.min()) if positive.size else 1e-300
    return np.where(levels > 0, levels, tiny)


def feature_vector(result: AnalysisResult, levels: Array,
                   names: Sequence[str] | None = None) -> Array:
    """The features of one analysed window (module docstring); ``levels`` are the detection
    levels of the recording (:func:`detection_levels`). When ``names`` is given the line
    features must come out in that order (they do for windows of equal length, fs and
    settings), else a ValueError."""
    rows = _rows(result)
    if names is not None and tuple(r[0] for r in rows) != tuple(names[:len(rows)]):
        raise ValueError("feature_vector: the window's lines differ from the recording's "
                         "(different length, sampling rate or settings)")
    if len(rows) != len(levels):
        raise ValueError(f"feature_vector: {len(rows)} lines but {len(levels)} levels")
    a = np.array([r[1] for r in rows])
    lines = 0.5 * np.log(a * a + levels * levels)
    ind = result.indicators
    kurt = float(ind.kurtosis) if math.isfinite(ind.kurtosis) and ind.kurtosis > 0 else 3.0
    rms = max(float(ind.rms), 1e-300)
    return np.concatenate([lines, [math.log(rms), math.log(kurt)]])


def noise_std(x: Array) -> float:
    """Standard deviation of the white noise whose Hann amplitude spectrum has the median
    of the spectrum of ``x`` [unit]. For white noise of std s, each bin's magnitude is
    Rayleigh with mean square s^2*sum(w^2), median sqrt(ln 2 * s^2 * sum(w^2)); the amplitude
    spectrum is 2|X|/sum(w) (:func:`millvib.analysis.spectrum.amplitude_spectrum`). A
    recording's lines occupy few bins, so the median is the floor."""
    n = x.size
    w = scipy.signal.windows.hann(n, sym=False)
    amp = np.abs(np.fft.rfft((x - x.mean()) * w)) * (2.0 / w.sum())
    med = float(np.median(amp[1:]))
    return med * w.sum() / (2.0 * math.sqrt(math.log(2.0) * float(np.sum(w * w))))


def to_recording_rate(q: Array, dt_s: float, fs_hz: float, n: int) -> Array:
    """A simulated window (step ``dt_s`` [s]) resampled to ``n`` samples at ``fs_hz`` [Hz]
    (FFT resampling, :func:`scipy.signal.resample`: the window holds n/fs seconds)."""
    del dt_s  # the window spans n/fs seconds by construction; only n matters
    return np.asarray(scipy.signal.resample(q, n), dtype=np.float64)


def quantity_of(x2: Array, a2: Array, dt_s: float, quantity: str) -> Array:
    """The simulated work-roll signal a recording of ``quantity`` compares with: a2
    [m/s^2], the time derivative of x2 [m/s] or x2 [m]."""
    if quantity == "acceleration":
        return a2
    if quantity == "velocity":
        return np.gradient(x2, dt_s)
    return x2
