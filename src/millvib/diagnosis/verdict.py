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

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from millvib.diagnosis.threshold import PFA_PER_HARMONIC as PFA_PER_HARMONIC
from millvib.diagnosis.threshold import threshold_db as threshold_db
from millvib.diagnosis.threshold import threshold_ratio as threshold_ratio

if TYPE_CHECKING:
    from millvib.diagnosis.lines import LineResult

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


# --- Grades of a recording's analysis (analyze) ---------------------------------------------

#: Grades, strongest first.
GRADES = ("clear", "probable", "not found")
#: A line within this many bins of k * f_axis is indistinguishable from shaft harmonic k.
SHAFT_BINS = 1.5
#: Harmonics of an inner-race family that make it clear without shaft sidebands.
INNER_FAMILY = 3
#: Harmonics other than the fundamental that make a family probable without it.
PROBABLE_WITHOUT_FUNDAMENTAL = 3

GRADE_RULE = (
    "decided in the squared envelope spectrum (of the cepstrally prewhitened signal unless "
    "separation is none); a harmonic counts when it reaches its threshold (pure noise reaches "
    f"it with probability {PFA_PER_HARMONIC:g}), neither it nor its kinematic position lies "
    f"within {SHAFT_BINS:g} bins of a shaft harmonic (then it is indistinguishable), and it is "
    "not a harmonic or shaft sideband of a stronger family already found; clear: the fundamental "
    "and at least one more harmonic count (inner race: also a shaft sideband, or "
    f"{INNER_FAMILY} harmonics); probable: an inner-race pair without sidebands, or "
    f"{PROBABLE_WITHOUT_FUNDAMENTAL} harmonics other than the fundamental, or the fundamental "
    "with a sideband of it; the direct spectrum supports a call, never makes one")


@dataclass(frozen=True)
class Grade:
    """One component's grade and the evidence for it (see :data:`GRADE_RULE`).

    ``harmonics`` are the envelope harmonics that count, with their SNR [dB]; ``excluded``
    maps a harmonic that reached its threshold but does not count to what explains it
    ("shaft harmonic 14", "BPFI harmonic 2", "BPFI sideband"); ``direct`` the harmonics the
    direct spectrum shows (support); ``sidebands`` the shaft sidebands (inner race) or cage
    sidebands (roller) that reach their threshold around the counted harmonics."""

    component: str
    line: str
    grade: str
    harmonics: dict[int, float]
    excluded: dict[int, str]
    direct: tuple[int, ...]
    sidebands: int
    reason: str

    def as_dict(self) -> dict[str, Any]:
        return {"grade": self.grade, "reason": self.reason,
                "harmonics_snr_db": {str(k): v for k, v in self.harmonics.items()},
                "excluded": {str(k): v for k, v in self.excluded.items()},
                "direct_harmonics": list(self.direct), "sidebands": self.sidebands}


def _explains(freq: float, by: Sequence[tuple[str, int, float, float]], f_axis_hz: float
              ) -> str:
    """What in ``by`` (name, harmonic, frequency, tolerance of a stronger family's harmonic)
    lies within its tolerance of ``freq``: the harmonic itself, or one of its shaft
    sidebands."""
    for name, k, f, tol in by:
        j = round((freq - f) / f_axis_hz)
        if abs(j) <= EXPLAIN_SIDEBANDS and abs(freq - f - j * f_axis_hz) <= tol:
            return f"{name} harmonic {k}" if j == 0 else f"{name} harmonic {k} {j:+d}x shaft"
    return ""


def _family_lines(name: str, counted: dict[int, LineResult], top_hz: float, tol_hz: float
                  ) -> list[tuple[str, int, float, float]]:
    """The harmonics of a family found: those counted where they were found, the others
    (up to ``top_hz``, beyond the harmonics searched too) at multiples of the fundamental
    that the counted ones give, with a tolerance that grows with the distance."""
    f1 = float(np.median([ln.frequency_hz / k for k, ln in counted.items()]))
    kmax = max(counted)
    out = []
    for m in range(1, int(top_hz / f1) + 1):
        if m in counted:
            out.append((name, m, counted[m].frequency_hz, tol_hz))
        else:
            out.append((name, m, m * f1, tol_hz * max(1.0, m / kmax)))
    return out


def shaft_harmonic(freq: float, f_axis_hz: float, tol_hz: float) -> int:
    """k >= 1 when ``freq`` lies within ``tol_hz`` of k * f_axis, else 0."""
    k = round(freq / f_axis_hz)
    return k if k >= 1 and abs(freq - k * f_axis_hz) <= tol_hz else 0


def grade_components(lines: Sequence[LineResult], sidebands: Sequence[LineResult],
                     components: Sequence[str], f_axis_hz: float, bin_hz: dict[str, float],
                     top_spectrum_hz: dict[str, float] | None = None
                     ) -> tuple[list[ComponentVerdict], list[Grade]]:
    """Grade each component (:data:`GRADE_RULE`). Families are taken strongest first (sum of
    the SNRs of their envelope harmonics that reach the threshold away from shaft
    harmonics); the counted harmonics of a family found clear or probable, and their shaft
    sidebands, explain coinciding lines of the weaker ones. ``bin_hz`` is the bin width of
    each spectrum [Hz], ``top_spectrum_hz`` its highest frequency (how far a stronger family's
    harmonics are followed). Returns the verdicts (``detected`` = clear) and the grades."""
    top_spectrum_hz = top_spectrum_hz or {}
    tol_env = SHAFT_BINS * bin_hz["envelope"]
    tol_dir = SHAFT_BINS * bin_hz["direct"]

    def env_hits(name: str) -> list[LineResult]:
        return [ln for ln in lines if ln.name == name and ln.spectrum == "envelope"
                and ln.detected and not ln.order]

    def strength(component: str) -> float:
        return sum(ln.snr_db for ln in env_hits(COMPONENTS[component])
                   if not shaft_harmonic(ln.frequency_hz, f_axis_hz, tol_env))

    order = sorted(components, key=lambda c: (-strength(c), list(COMPONENTS).index(c)))
    found_by: list[tuple[str, int, float, float]] = []
    top_hz = max((ln.frequency_hz for ln in lines if ln.spectrum == "envelope"), default=0.0)
    top_hz = max(top_hz, top_spectrum_hz.get("envelope", 0.0))
    grades: dict[str, Grade] = {}
    verdicts: dict[str, ComponentVerdict] = {}
    for component in order:
        name = COMPONENTS[component]
        counted: dict[int, LineResult] = {}
        excluded: dict[int, str] = {}
        for ln in lines:
            if ln.name == name and ln.spectrum == "envelope" and not ln.order:
                k = shaft_harmonic(ln.expected_hz, f_axis_hz, tol_env)
                if k:
                    excluded[ln.harmonic] = f"shaft harmonic {k}"
        for ln in env_hits(name):
            if ln.harmonic in excluded:
                continue
            k = shaft_harmonic(ln.frequency_hz, f_axis_hz, tol_env)
            why = (f"shaft harmonic {k}" if k else
                   _explains(ln.frequency_hz, found_by, f_axis_hz))
            if why:
                excluded[ln.harmonic] = why
            else:
                counted[ln.harmonic] = ln
        direct = tuple(sorted(
            ln.harmonic for ln in lines
            if ln.name == name and ln.spectrum == "direct" and ln.detected and not ln.order
            and not shaft_harmonic(ln.frequency_hz, f_axis_hz, tol_dir)))
        side = sum(1 for s in sidebands
                   if s.name == name and s.spectrum == "envelope" and s.detected
                   and s.harmonic in counted
                   and not shaft_harmonic(s.frequency_hz, f_axis_hz, tol_env))
        ks = set(counted)
        pair = 1 in ks and len(ks) >= 2
        if pair and (component != "inner race" or side >= 1 or len(ks) >= INNER_FAMILY):
            grade, reason = "clear", (f"fundamental and {len(ks) - 1} more harmonic(s) in the "
                                      "squared envelope spectrum")
            if component == "inner race":
                reason += (f", {side} shaft sideband(s)" if side
                           else f", a family of {len(ks)}")
        elif pair:
            grade, reason = "probable", ("fundamental and one more harmonic, but no shaft "
                                         "sideband")
        elif len(ks - {1}) >= PROBABLE_WITHOUT_FUNDAMENTAL:
            grade, reason = "probable", (f"harmonics {', '.join(map(str, sorted(ks - {1})))} "
                                         "without the fundamental")
        elif 1 in ks and side:
            grade, reason = "probable", (f"the fundamental and {side} sideband(s) of it")
        else:
            grade = "not found"
            reason = ("indistinguishable: " + "; ".join(
                f"harmonic {k} is {w}" for k, w in sorted(excluded.items()))
                      if excluded and not ks else
                      f"{len(ks)} harmonic(s) reach the threshold on their own")
        if grade != "not found":
            found_by.extend(_family_lines(name, counted, top_hz, tol_env))
        grades[component] = Grade(component, name, grade,
                                  {k: counted[k].snr_db for k in sorted(counted)}, excluded,
                                  direct, side, reason)
        verdicts[component] = ComponentVerdict(
            component, name, grade == "clear", ("envelope",) if grade == "clear" else (),
            {"direct": len(direct), "envelope": len(ks)}, side, grade)
    return [verdicts[c] for c in components], [grades[c] for c in components]
