"""Searching a spectrum for the bearing's fault lines, their harmonics and sidebands.

Harmonic k of a line of nominal frequency f is looked for in the window k*f*(1 +/- slip)
plus one bin on each side (rolling elements slip, and the speed is known only so well); its
amplitude is the largest local maximum of the window. The noise floor is the median of the
spectrum over :data:`FLOOR_BINS` bins on each side of the window (the window left out), and
the SNR is 20*log10(amplitude / floor) [dB]. Sidebands are looked for at the harmonic
actually found +/- j times the modulating frequency (the shaft for BPFI, the cage for BSF),
within :data:`SIDEBAND_BINS` bins plus the slip of the modulating frequency.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from millvib.analysis.spectrum import peak_amplitude
from millvib.bearing.kinematics import CharacteristicFrequencies
from millvib.diagnosis.threshold import threshold_db

Array = NDArray[np.float64]

#: Bins of noise floor taken on each side of a search window.
FLOOR_BINS = 100
#: Half-width of a sideband window beyond the slip of the modulating frequency [bins].
SIDEBAND_BINS = 1.5
#: Default search window for slip [fraction of the line frequency].
DEFAULT_SLIP = 0.01
#: Default number of harmonics searched.
DEFAULT_HARMONICS = 5
#: Sidebands searched: line -> (modulating frequency name, orders).
SIDEBANDS = {"BPFI": ("f_axis", (1, 2)), "BSF": ("FTF", (1,)), "2xBSF": ("FTF", (1,))}


@dataclass(frozen=True)
class LineResult:
    """One harmonic (or sideband) looked for in one spectrum.

    ``expected_hz`` is where the kinematics put it, ``frequency_hz`` the peak found in the
    search window [Hz]; ``amplitude`` and ``floor`` are in the spectrum's unit; ``snr_db``
    reaches ``threshold_db`` exactly when ``detected``. For a sideband ``order`` is +/- j
    and ``modulator`` the modulating line, else 0 and "". ``amplitude`` is the peak bin's
    value, unless :func:`corrected` has placed the line between bins; then ``bin_amplitude``
    keeps the bin's value, which the SNR and the threshold refer to.
    """

    name: str
    harmonic: int
    spectrum: str  #: "direct" or "envelope"
    expected_hz: float
    frequency_hz: float
    amplitude: float
    floor: float
    snr_db: float
    threshold_db: float
    detected: bool
    order: int = 0
    modulator: str = ""
    bin_amplitude: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if math.isnan(self.bin_amplitude):
            d.pop("bin_amplitude")
        if not self.modulator:
            d.pop("order")
            d.pop("modulator")
        return d


def line_frequencies(fr: CharacteristicFrequencies) -> dict[str, float]:
    """The line families searched [Hz]: FTF, BPFO, BPFI, BSF and 2xBSF."""
    return {"FTF": fr.ftf, "BPFO": fr.bpfo, "BPFI": fr.bpfi, "BSF": fr.bsf,
            "2xBSF": 2.0 * fr.bsf}


def search_window(freq: Array, amp: Array, lo_hz: float, hi_hz: float, name: str,
                  harmonic: int, spectrum: str, expected_hz: float,
                  order: int = 0, modulator: str = "", shaft_hz: float = 0.0,
                  shaft_bins: float = 0.0) -> LineResult | None:
    """Peak, floor and SNR of the window [lo_hz, hi_hz]; None if it leaves the spectrum.
    With ``shaft_hz`` > 0 the bins within ``shaft_bins`` bins of a shaft harmonic
    k * shaft_hz are not candidates for the peak (they stay in the floor): a line next to a
    shaft harmonic is still found, and a window holding nothing else finds nothing."""
    df = float(freq[1] - freq[0])
    n = freq.size
    i0, i1 = max(math.ceil(lo_hz / df - 1e-9), 1), math.floor(hi_hz / df + 1e-9)
    if i1 >= n - 1 or i1 < i0:
        return None
    seg = amp[i0 : i1 + 1]
    # Local maxima only: a window sitting on the flank of a line outside it finds nothing.
    left = amp[i0 - 1 : i1]
    right = amp[i0 + 1 : i1 + 2]
    is_max = (seg >= left) & (seg >= right)
    if shaft_hz > 0:
        f_seg = freq[i0 : i1 + 1]
        nearest = np.rint(f_seg / shaft_hz)
        is_max &= ~((nearest >= 1) & (np.abs(f_seg - nearest * shaft_hz) <= shaft_bins * df))
    if is_max.any():
        k = int(np.argmax(np.where(is_max, seg, -np.inf)))
        peak_amp = float(seg[k])
    else:
        k, peak_amp = int(np.argmax(seg)), 0.0
    width = i1 - i0 + 1
    around = np.concatenate((amp[max(i0 - FLOOR_BINS, 1) : i0], amp[i1 + 1 : i1 + 1 + FLOOR_BINS]))
    floor = float(np.median(around)) if around.size else float("nan")
    if floor > 0 and peak_amp > 0:
        snr = 20.0 * math.log10(peak_amp / floor)
    else:
        snr = -math.inf if peak_amp == 0 else math.inf
    thr = threshold_db(width)
    return LineResult(name, harmonic, spectrum, expected_hz, float(freq[i0 + k]), peak_amp,
                      floor, snr, thr, bool(snr >= thr), order, modulator)


def search_lines(freq: Array, amp: Array, spectrum: str, lines_hz: dict[str, float],
                 harmonics: int = DEFAULT_HARMONICS, slip: float = DEFAULT_SLIP,
                 shaft_hz: float = 0.0, shaft_bins: float = 0.0) -> list[LineResult]:
    """Harmonics 1..``harmonics`` of every line in ``lines_hz`` [Hz] that fit in the
    spectrum (frequency [Hz], amplitude); ``shaft_hz`` and ``shaft_bins`` as in
    :func:`search_window`."""
    df = float(freq[1] - freq[0])
    out: list[LineResult] = []
    for name, f in lines_hz.items():
        for k in range(1, harmonics + 1):
            centre = k * f
            half = slip * centre + df
            found = search_window(freq, amp, centre - half, centre + half, name, k, spectrum,
                                  centre, shaft_hz=shaft_hz, shaft_bins=shaft_bins)
            if found is not None:
                out.append(found)
    return out


def search_sidebands(freq: Array, amp: Array, found: list[LineResult],
                     modulators_hz: dict[str, float], slip: float = DEFAULT_SLIP,
                     shaft_hz: float = 0.0, shaft_bins: float = 0.0) -> list[LineResult]:
    """Sidebands (:data:`SIDEBANDS`) around every harmonic in ``found``; ``shaft_hz`` and
    ``shaft_bins`` as in :func:`search_window`."""
    df = float(freq[1] - freq[0])
    out: list[LineResult] = []
    for line in found:
        if line.name not in SIDEBANDS or line.order:
            continue
        mod_name, orders = SIDEBANDS[line.name]
        fm = modulators_hz[mod_name]
        for j in orders:
            for sign in (-1, 1):
                centre = line.frequency_hz + sign * j * fm
                half = SIDEBAND_BINS * df + slip * j * fm
                if centre - half <= df:
                    continue
                sb = search_window(freq, amp, centre - half, centre + half, line.name,
                                   line.harmonic, line.spectrum, centre, sign * j, mod_name,
                                   shaft_hz, shaft_bins)
                if sb is not None:
                    out.append(sb)
    return out


def corrected(lines: list[LineResult], spectra: dict[str, tuple[Array, Array]]
              ) -> list[LineResult]:
    """The lines with ``amplitude`` corrected for their place between bins
    (:func:`millvib.analysis.spectrum.peak_amplitude`, :data:`~millvib.analysis.spectrum.
    PEAK_AMPLITUDE_METHOD`) and the bin's value kept in ``bin_amplitude``; ``spectra`` maps a
    line's spectrum name to (frequency [Hz], amplitude). A window without a peak keeps 0."""
    out = []
    for ln in lines:
        freq, amp = spectra[ln.spectrum]
        if ln.amplitude > 0:
            i = round(ln.frequency_hz / float(freq[1] - freq[0]))
            out.append(replace(ln, amplitude=peak_amplitude(freq, amp, i),
                               bin_amplitude=ln.amplitude))
        else:
            out.append(replace(ln, bin_amplitude=ln.amplitude))
    return out
