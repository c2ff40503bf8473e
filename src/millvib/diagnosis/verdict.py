"""The detection rule: which components of the bearing show their fault line.

**Threshold of one harmonic.** In a spectrum of noise, each bin's amplitude is Rayleigh
distributed (the magnitude of a complex Gaussian), so the ratio r of a bin to the median of
its neighbours exceeds T with probability 2^(-T^2) (the median of a Rayleigh variable is
sigma*sqrt(2 ln 2)). The largest of w bins of a search window exceeds T with probability
1 - (1 - 2^(-T^2))^w; :func:`threshold_db` solves this for T so that a window of w bins of
pure noise is flagged with probability :data:`PFA_PER_HARMONIC`. The same holds for the
squared envelope spectrum of band-limited Gaussian noise at frequencies inside the band.

**Rule of one component.** A component (outer race BPFO, inner race BPFI, roller 2xBSF,
cage FTF) is detected when, in the same spectrum (direct or envelope), its fundamental and at
least one more harmonic 2..K reach the threshold. The races are judged first; a roller or
cage harmonic that coincides (within 1.5 bins) with a shaft harmonic, with a harmonic of a
detected race line or with one of its shaft sidebands (k*f_axis, |k| <= 10: load-zone
modulation) does not count, since it cannot be told apart from those lines (the shaft
harmonics stand for the discrete part that Randall and Antoni remove first). For noise this
happens with probability about p0 * (K - 1) * p0 per spectrum (harmonic windows do not
overlap), so with p0 = 1e-3, K = 5, four components and two spectra a recording of pure
noise is called faulty in about 3e-5 of cases; the test suite measures the rate over many
noise records.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from millvib.diagnosis.lines import LineResult

#: Probability that one harmonic's search window of pure noise reaches the threshold.
PFA_PER_HARMONIC = 1e-3
#: Component -> the line family its verdict rests on.
COMPONENTS = {"outer race": "BPFO", "inner race": "BPFI", "roller": "2xBSF", "cage": "FTF"}
#: The races, judged first: their lines and shaft sidebands can explain roller/cage lines.
RACES = ("outer race", "inner race")
#: A roller or cage harmonic within this many bins of a race line or sideband is explained.
EXPLAIN_BINS = 1.5
#: Shaft sidebands of a detected race line considered (load-zone modulation).
EXPLAIN_SIDEBANDS = 10
#: Harmonics a family needs in one spectrum: the fundamental and this many others.
EXTRA_HARMONICS = 1

RULE = ("a component is detected when its fundamental and at least one more harmonic of its "
        "line reach the threshold in the same spectrum (direct or envelope); the threshold of "
        "each harmonic is set from the width of its search window so that pure noise reaches "
        f"it with probability {PFA_PER_HARMONIC:g}")


def threshold_ratio(window_bins: int, pfa: float = PFA_PER_HARMONIC) -> float:
    """Ratio to the median noise floor that the largest of ``window_bins`` Rayleigh bins
    exceeds with probability ``pfa``."""
    w = max(int(window_bins), 1)
    per_bin = -math.expm1(math.log1p(-pfa) / w)  # 1 - (1 - pfa)^(1/w), accurately
    return math.sqrt(-math.log2(per_bin))


def threshold_db(window_bins: int, pfa: float = PFA_PER_HARMONIC) -> float:
    """:func:`threshold_ratio` in dB (20 log10 of an amplitude ratio)."""
    return 20.0 * math.log10(threshold_ratio(window_bins, pfa))


@dataclass(frozen=True)
class ComponentVerdict:
    """Verdict of one component: detected or not, the spectra that show it, how many
    harmonics reached the threshold in each, and how many of its sidebands did."""

    component: str
    line: str
    detected: bool
    spectra: tuple[str, ...]
    harmonics_detected: dict[str, int]
    sidebands_detected: int
    #: "clear", "probable" or "not found"; ``detected`` is grade == "clear".
    grade: str = "not found"

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["spectra"] = list(self.spectra)
        return d


def explained(line: LineResult, by: Sequence[LineResult], f_axis_hz: float, bin_hz: float
              ) -> bool:
    """Whether ``line`` sits within :data:`EXPLAIN_BINS` bins of a shaft harmonic k*f_axis,
    of a harmonic in ``by`` (same spectrum) or of one of its shaft sidebands +/- k*f_axis,
    k <= :data:`EXPLAIN_SIDEBANDS`."""
    tol = EXPLAIN_BINS * bin_hz
    shaft = round(line.frequency_hz / f_axis_hz)
    if shaft >= 1 and abs(line.frequency_hz - shaft * f_axis_hz) <= tol:
        return True
    for h in by:
        if h.spectrum != line.spectrum:
            continue
        k = round((line.frequency_hz - h.frequency_hz) / f_axis_hz)
        if abs(k) <= EXPLAIN_SIDEBANDS and abs(
                line.frequency_hz - h.frequency_hz - k * f_axis_hz) <= tol:
            return True
    return False


def judge(lines: Sequence[LineResult], sidebands: Sequence[LineResult],
          components: Sequence[str], f_axis_hz: float, bin_hz: dict[str, float]
          ) -> list[ComponentVerdict]:
    """Apply the rule (module docstring) to the harmonics found for each component. The
    races are judged first; a roller or cage harmonic that a detected race's harmonics or
    shaft sidebands explain (:func:`explained`) does not count. ``bin_hz`` is the bin width
    of each spectrum [Hz]."""
    order = sorted(components, key=lambda c: c not in RACES)
    race_lines: list[LineResult] = []
    verdicts: dict[str, ComponentVerdict] = {}
    for component in order:
        name = COMPONENTS[component]
        counts: dict[str, int] = {}
        shown = []
        for spectrum in ("direct", "envelope"):
            mine = [ln for ln in lines if ln.name == name and ln.spectrum == spectrum
                    and ln.detected]
            if component not in RACES:
                mine = [ln for ln in mine
                        if not explained(ln, race_lines, f_axis_hz, bin_hz[spectrum])]
            found = {ln.harmonic for ln in mine}
            counts[spectrum] = len(found)
            if 1 in found and len(found - {1}) >= EXTRA_HARMONICS:
                shown.append(spectrum)
                if component in RACES:
                    race_lines.extend(mine)
        side = sum(1 for s in sidebands if s.name == name and s.detected
                   and s.spectrum in shown)
        verdicts[component] = ComponentVerdict(component, name, bool(shown), tuple(shown),
                                               counts, side,
                                               "clear" if shown else "not found")
    return [verdicts[c] for c in components]
