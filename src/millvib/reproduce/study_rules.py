"""Verdict rules of the Fig. 20 claims (acceleration indicators against severity), the
Fig. 21 claims (design sweep) and the preload study."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import xarray as xr

from millvib.reproduce import measures as m
from millvib.reproduce.paper_values import BY_KEY, PaperValue
from millvib.reproduce.report import Claim
from millvib.reproduce.verdicts import Context, Rule, claim_row, graded, metres, trend


def _indicator(row: PaperValue, ds: xr.Dataset) -> tuple[list[str], np.ndarray]:
    return [str(s) for s in ds["severity"].values], ds[f"a2_{row.at('indicator')}"].values


def _turning_point(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    tp = m.turning_point(values)
    at = "none (monotone)" if tp is None else labels[tp]
    return claim_row(row, f"{trend(values)} {row.unit}; turning point: {at}",
                  graded(at == row.at("at"), tp is not None))


def _interior_maximum(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    k = int(np.argmax(values))
    return claim_row(row, f"{trend(values)}; largest at {labels[k]}",
                  "agree" if m.interior_maximum(values) is not None else "differ")


def _minimum_at(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    k, falls_then_rises = m.interior_minimum(values)
    return claim_row(row, f"{trend(values)}; minimum at {labels[k]}",
                  graded(labels[k] == row.at("at") and falls_then_rises, falls_then_rises))


#: Rules of the Fig. 20 claims: they judge one indicator sweep (also one per preload).
INDICATOR_RULES: dict[str, Callable[[PaperValue, xr.Dataset], list[Claim]]] = {
    "turning_point": _turning_point,
    "interior_maximum": _interior_maximum,
    "minimum_at": _minimum_at,
}


def _every_preload(row: PaperValue, ctx: Context) -> list[Claim]:
    if len(ctx.indicator_rows) < 2:
        return []
    of = BY_KEY[str(row.at("claim"))]
    items = [f"y0 {y0:g}, z0 {z0:g}: {INDICATOR_RULES[of.rule](of, ds)[0].verdict}"
             for y0, z0, ds in ctx.indicator_rows]
    n_agree = sum(i.endswith("agree") for i in items)
    return claim_row(row, "; ".join(items), graded(n_agree == len(items), n_agree > 0))


def _same_race_dominates(row: PaperValue, ctx: Context) -> list[Claim]:
    if not ctx.de3_rows:
        return []
    items, outer_first = [], set()
    for y0, z0, ds in ctx.de3_rows:
        outer, inner = ctx.races(ds, str(row.at("mode")))
        items.append(f"y0 {y0:g}, z0 {z0:g}: BPFO {metres(outer)}, BPFI {metres(inner)}")
        outer_first.add((outer or 0) > (inner or 0))
    same = len(outer_first) == 1
    return claim_row(row, "; ".join(items), "agree" if same else "partly", row.why.format(
        changes="does not change" if same else "changes with the preload"))


def _grows_with_angle(row: PaperValue, ctx: Context) -> list[Claim]:
    p2p = m.design_p2p(ctx.rep.sweeps["design"])
    angles = p2p["contact_angle_deg"].values
    share = m.monotone_fraction(p2p)
    agree_from, partly_from = row.limits
    return claim_row(row, f"p2p rises monotonically with angle for {share:.0%} of Z; mean p2p "
                  f"{float(p2p.isel(contact_angle_deg=0).mean()):.2e} m at {angles[0]:g} deg, "
                  f"{float(p2p.isel(contact_angle_deg=-1).mean()):.2e} m at {angles[-1]:g} deg",
                  graded(share >= agree_from, share >= partly_from))


def _extremes(row: PaperValue, ctx: Context) -> list[Claim]:
    p2p = m.design_p2p(ctx.rep.sweeps["design"])
    z, angles = p2p["rollers"].values, p2p["contact_angle_deg"].values
    top = p2p.isel(contact_angle_deg=-1).values
    z_min, z_max = int(z[np.argmin(top)]), int(z[np.argmax(top)])
    want_min, want_max = (int(v) for v in row.value)
    return claim_row(row, f"min at Z = {z_min}, max at Z = {z_max}; p2p {trend(top)} m",
                  graded(z_min == want_min and z_max == want_max,
                          z_min == want_min or z_max == want_max), angle_deg=float(angles[-1]))


def _on_indicators(rule: Callable[[PaperValue, xr.Dataset], list[Claim]]) -> Rule:
    return lambda row, ctx: rule(row, ctx.rep.sweeps["indicators"])


#: Rules by the name a row of the table gives.
STUDY_RULES: dict[str, Rule] = {
    "every_preload": _every_preload, "same_race_dominates": _same_race_dominates,
    "grows_with_angle": _grows_with_angle, "extremes": _extremes,
    **{name: _on_indicators(rule) for name, rule in INDICATOR_RULES.items()},
}
