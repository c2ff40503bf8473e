"""How well the recording pins the free parameters down.

The noise level sigma_i of each feature is measured on the recording itself: the features of
several (overlapping) sub-windows of the same length scatter by the noise, and that scatter
(the 95 % upper confidence limit of the standard deviation, since a few windows give an
uncertain one; with a floor :data:`SIGMA_FLOOR`) is what a candidate's residual is weighed by
(:func:`feature_noise`). The misfit of a candidate is
S = sum_i ((f_i - f_rec,i) / sigma_i)^2. The best fit misses the recording when its S exceeds
what the noise alone reaches with probability :data:`POOR_FIT_PFA`, a chi-square level on the
features less the free parameters, scaled for sigma being an upper limit of the noise
(:func:`poor_fit_limit`).

A parameter's range is the extent of the candidates whose misfit lies within the noise of the
best one, S <= S_min + c * chi2_p(0.95) (p free parameters; c = max(1, S_min / (n - p)),
which widens the region when the best fit does not reach the noise level, the model then
being short of the recording), joined with the linearised interval of the same level from the
Jacobian at the best point. Two parameters trade off when the correlation of their estimates
(from the linearised covariance, or from the accepted candidates) exceeds
:data:`TRADE_OFF_CORRELATION`; a parameter whose range covers more than
:data:`UNIDENTIFIED_SHARE` of its bounds is not identifiable from this recording, nor is one
whose range could not be measured (zero width: no usable Jacobian and fewer accepted
candidates than free parameters plus one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from millvib.identify.search import Evaluator

Array = NDArray[np.float64]

#: Smallest noise level of a log feature (5 %: below it, model error, not noise, dominates).
SIGMA_FLOOR = 0.05
#: Level of the confidence region.
LEVEL = 0.95
TRADE_OFF_CORRELATION = 0.9
UNIDENTIFIED_SHARE = 0.5
#: Factor on the largest estimate shift among the window phases tried.
PHASE_COVERAGE = 1.5
#: Probability that the recording's noise alone lifts the best misfit above
#: :func:`poor_fit_limit` (a fit above it is reported as missing the recording).
POOR_FIT_PFA = 1e-3


def feature_noise(window_features: Array) -> tuple[Array, Array, bool, Array]:
    """(mean, sigma, measured, expected) of the features of the sub-windows (rows).
    ``expected`` is the variance of a residual at the true parameters by the point estimate
    of the scatter (sample variance, not its upper confidence limit; with the same floor):
    what :func:`poor_fit_limit` calibrates on. With one sub-window the noise cannot be
    measured: sigma is 3 * :data:`SIGMA_FLOOR`, expected sigma^2 and ``measured`` False."""
    f = np.atleast_2d(window_features)
    mean = f.mean(axis=0)
    if f.shape[0] < 2:
        sigma = np.full(f.shape[1], 3.0 * SIGMA_FLOOR)
        return mean, sigma, False, sigma * sigma
    k = f.shape[0] - 1
    var = f.var(axis=0, ddof=1)
    # the 95 % upper confidence limit of the scatter: from a few (overlapping) windows the
    # sample standard deviation itself is uncertain (chi distribution with k dof), and an
    # underestimated noise would give a false precision
    ucl = var * (k / chi2.ppf(1.0 - LEVEL, k))
    # the candidate is one window with its own noise, compared with the mean of the windows
    grow = 1.0 + 1.0 / f.shape[0]
    sigma = np.sqrt(ucl * grow + SIGMA_FLOOR ** 2)
    return mean, sigma, True, var * grow + SIGMA_FLOOR ** 2


def poor_fit_limit(expected: Array, sigma: Array, dof: int, pfa: float = POOR_FIT_PFA
                   ) -> float:
    """The best misfit S that the noise alone exceeds with probability ``pfa``.

    At the true parameters the residuals, weighed by ``sigma``, have variances
    lam_i = expected_i / sigma_i^2 (``sigma`` is an upper limit of the noise, so lam_i < 1 as
    a rule), and S is a sum of lam_i z_i^2 over the n features, of which ``dof`` remain after
    the fit. That sum is taken as g chi2_nu with the same mean and variance
    (Satterthwaite): g = sum lam^2 / sum lam, nu = (sum lam)^2 / sum lam^2 * dof / n; with
    every lam_i = 1 the limit is the chi-square quantile on ``dof``."""
    lam = np.asarray(expected, dtype=np.float64) / np.asarray(sigma, dtype=np.float64) ** 2
    s1, s2 = float(np.sum(lam)), float(np.sum(lam * lam))
    if not (s1 > 0 and math.isfinite(s1) and math.isfinite(s2)):
        return math.inf
    nu = max(s1 * s1 / s2 * max(dof, 1) / lam.size, 1e-3)
    return float(s2 / s1 * chi2.isf(pfa, nu))


@dataclass(frozen=True)
class Uncertainty:
    best: int  #: index of the best candidate
    misfit: float  #: S_min
    dof: int
    scale: float  #: c
    threshold: float  #: S_min + c * chi2_p(LEVEL)
    accepted: NDArray[np.bool_]  #: per candidate
    low: Array
    high: Array
    identifiable: tuple[bool, ...]
    correlation: Array  #: (p, p), NaN where unknown
    statements: tuple[str, ...]


def assess(ev: Evaluator, jac: Array | None, phases: Array | None = None,
           windows: Array | None = None) -> Uncertainty:
    """Ranges, identifiability and trade-offs from every candidate evaluated.

    ``phases`` (k, n) are the features of the best candidate with its window started at
    other phases of the cage and the inner ring (the recording's windows start at phases
    nobody knows); projected through the Jacobian, their scatter moves the estimate by
    du_j = -pinv(J) (r_j - r_best), and :data:`PHASE_COVERAGE` times the largest |du_j|
    is added (in quadrature) to the linearised half-width. This is the part of the error
    common to many features, which the per-feature noise does not describe. Likewise the
    features of each of the recording's ``windows`` (rows) give the estimate each window
    alone would move to; :data:`PHASE_COVERAGE` times their largest shift from the mean is
    added too."""
    sp = ev.space
    p = sp.dim
    costs = ev.costs()
    best = int(np.argmin(costs))
    s_min = float(costs[best])
    n = len(ev.target)
    dof = max(n - p - (1 if ev.envelope.any() else 0), 1)  # one envelope gain profiled out
    scale = max(1.0, s_min / dof)
    thr = s_min + scale * float(chi2.ppf(LEVEL, p))
    accepted = costs <= thr
    thetas = np.array(ev.thetas)
    low = thetas[accepted].min(axis=0)
    high = thetas[accepted].max(axis=0)
    corr = np.full((p, p), np.nan)
    ub = ev.units[best]
    if jac is not None and np.all(np.isfinite(jac)):
        cov = np.linalg.pinv(jac.T @ jac) * scale
        half = np.sqrt(np.maximum(np.diag(cov), 0.0) * float(chi2.ppf(LEVEL, p)))
        if phases is not None and len(phases):
            r0 = ev.residuals(ev.feats[best])
            shifts = np.array([-np.linalg.pinv(jac) @ (ev.residuals(f) - r0)
                               for f in phases if np.all(np.isfinite(f))])
            if shifts.size:
                half = np.hypot(half, PHASE_COVERAGE * np.max(np.abs(shifts), axis=0))
        if windows is not None and len(windows) >= 2:
            pj = np.linalg.pinv(jac)
            mean = windows.mean(axis=0)
            shifts = np.array([pj @ (ev.residuals(w + ev.target - mean)) for w in windows])
            half = np.hypot(half, PHASE_COVERAGE * np.max(np.abs(shifts), axis=0))
        lin = sp.from_unit(np.vstack([np.clip(ub - half, 0, 1), np.clip(ub + half, 0, 1)]))
        low = np.minimum(low, lin.min(axis=0))
        high = np.maximum(high, lin.max(axis=0))
        d = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        corr = cov / np.outer(d, d)
    units = np.array(ev.units)[accepted]
    if units.shape[0] >= 5 and p >= 2:
        with np.errstate(invalid="ignore", divide="ignore"):
            c2 = np.corrcoef(units.T)
        corr = np.where(np.isfinite(corr), corr, c2)
    span = np.array(sp.hi) - np.array(sp.lo)
    # a range is measured by the linearised interval or by candidates on both sides of the
    # best; one of zero width (low = value = high: one accepted candidate and no usable
    # Jacobian) says nothing of the precision and is never called identifiable
    measured = jac is not None and bool(np.all(np.isfinite(jac)))
    unmeasured = tuple(bool(not (high[i] > low[i]) or (not measured and int(accepted.sum())
                                                         < p + 1)) for i in range(p))
    ident = tuple(bool((high[i] - low[i]) <= UNIDENTIFIED_SHARE * span[i]) and not unmeasured[i]
                  for i in range(p))
    notes = []
    for i in range(p):
        for j in range(i + 1, p):
            r = corr[i, j]
            if math.isfinite(r) and abs(r) > TRADE_OFF_CORRELATION and not (
                    ident[i] and ident[j]):
                way = "raising one and lowering the other" if r < 0 else "raising both"
                notes.append(f"{sp.keys[i]} and {sp.keys[j]} trade off (correlation "
                             f"{r:+.2f}): {way} fits this recording as well; they are not "
                             f"identifiable from it separately")
    for i in range(p):
        if unmeasured[i]:
            notes.append(f"{sp.keys[i]} is not identifiable from this fit: its range could not "
                         f"be measured ({int(accepted.sum())} candidate(s) within the noise of "
                         f"the best for {p} free parameters, and no linearised interval); a "
                         f"larger budget or fewer free parameters give one")
        elif not ident[i]:
            notes.append(f"{sp.keys[i]} is not identifiable from this recording: every value "
                         f"in {low[i]:.4g}..{high[i]:.4g} fits within the noise")
    return Uncertainty(best, s_min, dof, scale, thr, accepted, low, high, ident, corr,
                       tuple(notes))
