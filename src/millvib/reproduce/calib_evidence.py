"""Evidence for the claims that no setting of the unknowns reproduces, from every candidate
the calibration evaluated.

* Per calibrated claim: the range of model / paper over all candidates. A claim that agrees
  (within 25 %) at none of them is not reproduced by any setting in the searched box; one
  that agrees at some but not at the best fit is reproduced alone, not together with the
  others.
* Ratios of two printed amplitudes (of one figure, or of two figures the paper compares):
  the unknowns scale both alike, so the range of the ratio over the candidates is narrow; a
  paper ratio outside it is a shape of the response that no preload or pit aspect gives.
* The natural frequency ratio f2/f1, which sets the ratio of the resonance speeds of one
  line at the two modes: it follows from the mill structure, and only a horizontal preload
  (a bearing spring) moves it at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from millvib.reproduce import calib_runs as cr
from millvib.reproduce.calibrate import CalibrationResult
from millvib.reproduce.paper_values import BY_KEY
from millvib.reproduce.verdicts import AGREE

#: Pairs (numerator, denominator) of printed amplitudes whose ratio is shown.
RATIO_PAIRS = (
    ("fig11-f2", "fig11-f1"), ("fig13-primary", "fig11-f1"), ("fig13-5x", "fig13-6x"),
    ("fig13-3x-2300", "fig13-1x-2300"), ("fig16-BPFO-at-f2", "fig16-BPFO-at-f1"),
    ("fig16-BPFI-at-f1", "fig16-BPFO-at-f1"), ("fig19-f2", "fig19-f1"),
    ("fig19-6x", "fig19-f1"), ("fig19-f1", "fig16-BPFO-at-f1"),
    ("fig21-z37", "fig21-z46"),
)


@dataclass(frozen=True)
class ClaimRange:
    """model / paper of one calibrated claim: at the defaults, at the best fit, and its
    range over every candidate; whether any candidate agrees."""

    key: str
    default: float
    best: float
    lo: float
    hi: float
    agrees_somewhere: bool


def ratios(res: CalibrationResult) -> np.ndarray:
    """model / paper, (candidate, claim); of two printed values the nearer (NaN: none)."""
    return np.stack([cr.paper_ratios(m, res.targets) for m in res.model])


def claim_ranges(res: CalibrationResult) -> list[ClaimRange]:
    r = ratios(res)
    out = []
    for j, key in enumerate(res.keys):
        col = r[:, j]
        ok = col[np.isfinite(col) & (col > 0)]
        out.append(ClaimRange(
            key, float(col[0]), float(col[res.best]),
            float(ok.min()) if ok.size else float("nan"),
            float(ok.max()) if ok.size else float("nan"),
            bool(np.any(np.abs(ok - 1) <= AGREE))))
    return out


@dataclass(frozen=True)
class RatioEvidence:
    """A ratio of two printed amplitudes: the paper's, the model's at the defaults and the
    best fit, and its range over every candidate."""

    numerator: str
    denominator: str
    paper: float
    default: float
    best: float
    lo: float
    hi: float
    line_lo: float  #: range along the z0 line (NaN without one)
    line_hi: float

    @property
    def reachable(self) -> bool:
        """Whether some candidate's ratio agrees with the paper's (within 25 %)."""
        return self.lo <= self.paper * (1 + AGREE) and self.hi >= self.paper * (1 - AGREE)


def ratio_evidence(res: CalibrationResult) -> list[RatioEvidence]:
    index = {k: j for j, k in enumerate(res.keys)}
    out = []
    for num, den in RATIO_PAIRS:
        if num not in index or den not in index:
            continue
        a, b = res.model[:, index[num]], res.model[:, index[den]]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = a / b
        ok = q[np.isfinite(q) & (q > 0)]
        if ok.size == 0:
            continue
        paper = res.targets[index[num]][0] / res.targets[index[den]][0]
        line = q[list(res.line)]
        line = line[np.isfinite(line) & (line > 0)]
        nan = float("nan")
        out.append(RatioEvidence(num, den, paper, float(q[0]), float(q[res.best]),
                                 float(ok.min()), float(ok.max()),
                                 float(line.min()) if line.size else nan,
                                 float(line.max()) if line.size else nan))
    return out


@dataclass(frozen=True)
class FrequencyRatio:
    """f2/f1: the paper's (implied by its 10x and 6x resonance speeds), the model's at the
    defaults, and its range over the candidates that have one."""

    paper: float
    default: float
    lo: float
    hi: float
    candidates: int  #: those with both natural frequencies (a diverged run has none)


def frequency_ratio(res: CalibrationResult) -> FrequencyRatio:
    q = res.natural_hz[:, 1] / res.natural_hz[:, 0]
    ok = q[np.isfinite(q)]
    paper = BY_KEY["natural-f2"].value[0] / BY_KEY["natural-f1"].value[0]
    return FrequencyRatio(paper, float(q[0]), float(ok.min()), float(ok.max()), int(ok.size))
