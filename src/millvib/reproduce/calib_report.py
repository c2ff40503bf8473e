"""The report's "Calibration" section: the best-fit values, the misfit at the defaults and at
the best fit, the calibrated claims at both, and the evidence for the claims that no setting
of the unknowns reproduces (:mod:`millvib.reproduce.calib_evidence`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from millvib.reproduce import calib_runs as cr
from millvib.reproduce.calib_evidence import claim_ranges, frequency_ratio, ratio_evidence
from millvib.reproduce.calib_space import UNITS
from millvib.reproduce.calibrate import RANGE_MISFIT, CalibrationResult
from millvib.reproduce.paper_values import BY_KEY
from millvib.reproduce.report import Claim, Section, Table
from millvib.reproduce.verdicts import AGREE, metres

#: How close to an end of the searched interval (in unit-cube terms) a value is "at a bound".
AT_BOUND = 0.02
_NAMES = {"preload_z0_mm": "z0 (axial initial deformation)",
          "preload_y0_mm": "y0 (horizontal initial deformation)",
          "inner_aspect": "a/b (inner pit axis ratio)", "rows": "roller rows"}


def _num(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.3g}"


def _with_unit(v: float, key: str) -> str:
    return f"{_num(v)} {UNITS[key]}".rstrip()


def at_bounds(res: CalibrationResult) -> list[str]:
    """The unknowns whose best-fit value lies at an end of its searched interval."""
    out = []
    for u, v in zip(res.unknowns, res.values[res.best], strict=True):
        x = u.unit(float(v))
        if x <= AT_BOUND or x >= 1 - AT_BOUND:
            out.append(u.key)
    return out


def lost_claims(res: CalibrationResult) -> list[str]:
    """Claims that agree at the defaults but not at the best fit."""
    best = {c.key: c.verdict for c in res.best_claims}
    return [c.key for c in res.default_claims
            if c.verdict == "agree" and best.get(c.key, "agree") != "agree"]


def _factor(misfit: float) -> str:
    return f"{misfit:.3f} (a typical factor of {math.exp(misfit):.2g})"


def calibration_section(res: CalibrationResult) -> Section:
    """The section, with the defaults kept (the report says why)."""
    b, p = res.best, res.profile
    sobol, line, polish = (res.stage_counts().get(s, 0) for s in ("sobol", "z0-line", "polish"))
    on_line = (f"{line} more for a {len(res.line)}-point line of z0 alone through the "
               "defaults" if res.line else "no line of z0 alone")
    intro = (
        f"The calibration ({p.name} profile) fits the unknowns to the {len(res.keys)} printed "
        "amplitudes of Figs. 11-19 and 21. The misfit of a candidate is the root mean square"
        " of ln(model / paper) over them (of the two values printed for the de1 resonance at "
        "f1, the nearer). Each candidate is simulated only where those claims look: the "
        "series in4, in6, de1, de3, de6 at the crossings of the lines the claims name with "
        "the candidate's own natural frequencies (relative offsets "
        f"{', '.join(f'{o:+g}' for o in p.offsets)}) and at 2300 r/min, with a "
        f"{p.window_s:g} s steady window, and the de1 design at Z = 35, 37, 46 and "
        f"{cr.DESIGN_ANGLE_DEG:g} deg; the claims are measured on them by the report's own "
        f"code. Candidates: {len(res.stages)} (the defaults, {sobol} of a Sobol design, "
        f"{on_line}, {polish} of a least-squares polish from the best of "
        f"these); wall time {res.wall_s:.0f} s"
        + (f", {res.reused} taken from an earlier run" if res.reused else "") + ".")
    ranges = res.ranges()
    values = Table(("unknown", "default", "best fit", f"range within {RANGE_MISFIT:g} of "
                    "the best misfit", "searched"), tuple(
        (_NAMES[u.key], _with_unit(d, u.key), _with_unit(float(v), u.key),
         f"{_num(lo)} to {_with_unit(hi, u.key)}",
         f"{_num(u.lo)} to {_with_unit(u.hi, u.key)}" + (" (log)" if u.log else ""))
        for u, d, v, (lo, hi) in zip(res.unknowns, res.defaults, res.values[b], ranges,
                                     strict=True)))
    edge, lost = at_bounds(res), lost_claims(res)
    keep = (f"Misfit at the defaults {_factor(float(res.misfit[0]))}; at the best fit "
            f"{_factor(float(res.misfit[b]))}. The defaults are kept unchanged")
    reasons = []
    if edge:
        reasons.append("the best fit lies at the end of the searched interval of "
                       + ", ".join(_NAMES[k] for k in edge)
                       + ", so it is not a located optimum but the edge of the box")
    if lost:
        reasons.append("at the best fit these claims no longer agree: " + ", ".join(lost))
    if not reasons:
        reasons.append("a default changes only by a decision recorded in the theory "
                       "document (calibration), not by the fit alone")
    keep += ": " + "; ".join(reasons) + "."
    claims = Table(("claim", "paper", "default", "verdict", "best fit", "verdict"),
                   _claim_rows(res.default_claims, res.best_claims))
    blocks: list[str | Table] = [intro, values, keep,
                                 "Calibrated claims at the defaults and at the best fit "
                                 "(same measurements as the claims table; Figs. 13, 14, 19 "
                                 "and 20 qualitative claims judged on the same runs):", claims]
    blocks += _evidence(res)
    return Section("Calibration", tuple(blocks))


def _claim_rows(default: Sequence[Claim], best: Sequence[Claim]
                ) -> tuple[tuple[str, ...], ...]:
    """Rows of the claims at the defaults beside the best fit; a side whose judging run
    diverged (no claims) shows that instead of values."""
    n = max(len(default), len(best))
    rows = []
    for i in range(n):
        d = default[i] if i < len(default) else None
        f = best[i] if i < len(best) else None
        ref = d if d is not None else f
        assert ref is not None
        rows.append((f"{ref.key}: {ref.statement}", ref.paper,
                     d.ours if d is not None else "run diverged",
                     d.verdict if d is not None else "n/a",
                     f.ours if f is not None else "run diverged",
                     f.verdict if f is not None else "n/a"))
    return tuple(rows)


def _evidence(res: CalibrationResult) -> list[str | Table]:
    ranges = claim_ranges(res)
    never = [r for r in ranges if not r.agrees_somewhere]
    alone = [r for r in ranges if r.agrees_somewhere and abs(r.best - 1) > AGREE]
    n = len(res.stages)
    out: list[str | Table] = [
        f"Claims that no setting in the searched box reproduces: {len(never)} of "
        f"{len(ranges)} calibrated claims agree (within {100 * AGREE:g} %) at none of the "
        f"{n} candidates; {len(alone)} more agree at some candidate but not at the best fit, "
        "that is alone but not together with the others. model / paper over all candidates:",
        Table(("claim", "paper", "at the defaults", "at the best fit", "over all candidates",
               "reproduced by some setting"), tuple(
            (r.key, BY_KEY[r.key].paper or metres(BY_KEY[r.key].value[0]), _num(r.default),
             _num(r.best), f"{_num(r.lo)} to {_num(r.hi)}",
             "yes" if r.agrees_somewhere else "no") for r in ranges))]
    ev = ratio_evidence(res)
    names = [u.key for u in res.unknowns]
    z0 = ([float(res.values[i][names.index("preload_z0_mm")]) for i in res.line]
          if "preload_z0_mm" in names else [])
    out += [
        "Ratios of printed amplitudes. A preload that scales every amplitude alike leaves "
        "their ratios where they are: the z0 line"
        + (f" (z0 from {_num(min(z0))} to {_num(max(z0))} mm, the other unknowns at their "
           "defaults)" if z0 else " (not run)")
        + " shows how little z0 alone moves each ratio, the range over all candidates how "
        "far the unknowns together move it. A paper ratio outside the latter (by more than "
        f"{100 * AGREE:g} %) is a shape no setting of the unknowns gives; the two claims "
        "cannot both agree:",
        Table(("ratio", "paper", "default", "best fit", "along the z0 line",
               "over all candidates", "reachable"), tuple(
            (f"{e.numerator} / {e.denominator}", _num(e.paper), _num(e.default),
             _num(e.best), f"{_num(e.line_lo)} to {_num(e.line_hi)}",
             f"{_num(e.lo)} to {_num(e.hi)}", "yes" if e.reachable else "no")
            for e in ev))]
    fr = frequency_ratio(res)
    out.append(
        f"Natural frequency ratio f2/f1, the ratio of a line's resonance speeds at the two "
        f"modes: paper {fr.paper:.3f} (from its 10x and 6x f_axis resonance speeds), ours "
        f"{fr.default:.3f} at the defaults and {_num(fr.lo)} to {_num(fr.hi)} over all "
        f"candidates ({fr.candidates}). The mill structure (Table 1) sets it; "
        "the preloads move it only through the bearing spring of a horizontal preload"
        + (", and no candidate reaches the paper's ratio: no setting of the unknowns brings "
           "the f2 resonance speeds onto the paper's." if not fr.lo <= fr.paper <= fr.hi
           else "; some candidates reach the paper's ratio."))
    return out
