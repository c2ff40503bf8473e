"""Each claim of the paper, measured on the reproduction and judged.

:func:`evaluate_claims` iterates over the table
:data:`millvib.reproduce.paper_values.PAPER_CLAIMS`: each row names its measurement (a
function of :mod:`millvib.reproduce.measures`) and its verdict rule, a key of :data:`RULES`.
This module holds the rules of the single runs and the waterfalls (Figs. 2-19, the
conclusions); :mod:`millvib.reproduce.study_rules` those of Figs. 20-21 and the preload study.
Qualitative claims state the measured evidence in the "millvib" column.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from millvib.parameters import Parameters
from millvib.reproduce import measures as m
from millvib.reproduce.paper_values import PAPER_CLAIMS, PaperValue
from millvib.reproduce.report import Claim
from millvib.reproduce.results import Reproduction
from millvib.reproduce.study_rules import STUDY_RULES
from millvib.reproduce.verdicts import (
    Context,
    PreloadRows,
    Rule,
    claim_row,
    graded,
    judge,
    metres,
    rank,
    trend,
    words,
)
from millvib.simulate import natural_frequencies


def measured_amplitude(row: PaperValue, ctx: Context) -> tuple[float | None, dict[str, Any]]:
    """The amplitude [m] a "ratio" or "either" row measures, and what its statement needs."""
    if row.measure == "design_p2p":
        p2p = m.design_p2p(ctx.rep.sweeps["design"])
        z, angles = list(p2p["rollers"].values), p2p["contact_angle_deg"].values
        fill = {"angle_deg": float(angles[-1]), "skip": row.at("rollers") not in z}
        top = p2p.isel(contact_angle_deg=-1).values
        return (None if fill["skip"] else float(top[z.index(row.at("rollers"))])), fill
    ds = ctx.series(str(row.at("series")))
    if row.measure == "primary_resonance":
        source = dict(row.on).get("source")
        return ctx.primary(ds, str(row.at("mode")), None if source is None else str(source)), {}
    if row.measure == "resonance":
        r = m.resonance(ds, ctx.bearing, str(row.at("source")), int(row.at("harmonic")),
                        ctx.modes[str(row.at("mode"))])
        return (None if r is None else r.amplitude), {}
    if row.measure == "harmonic_amplitudes":
        k = int(row.at("harmonic"))
        return m.harmonic_amplitudes(ds, ctx.bearing, float(row.at("speed_rpm")))[k], {}
    raise ValueError(f"claim {row.key!r}: no amplitude measurement {row.measure!r}")


def _ratio(row: PaperValue, ctx: Context) -> list[Claim]:
    ours, fill = measured_amplitude(row, ctx)
    if fill.pop("skip", False):
        return []
    paper = row.value[0]
    verdict = judge(paper, float("nan") if ours is None else ours)
    shown = metres(ours) if ours is None else f"{metres(ours)} ({ours / paper:.2g} x the paper's)"
    return claim_row(row, shown, verdict, **fill)


def _either(row: PaperValue, ctx: Context) -> list[Claim]:
    ours, _ = measured_amplitude(row, ctx)
    x = float("nan") if ours is None else ours
    texts = row.paper.split(" or ")
    which = texts[int(np.argmin([abs(np.log(x / v)) for v in row.value]))]
    verdict = min((judge(v, x) for v in row.value), key=rank)
    return claim_row(row, f"{x:.2e} m (closer to {which})", verdict)


def _relative(row: PaperValue, ctx: Context) -> list[Claim]:
    agree_within, note_beyond = row.limits
    implied = m.implied_frequency(int(row.at("harmonic")), float(row.at("speed_rpm")))
    ours = ctx.modes[str(row.at("mode"))]
    rel = ours / implied - 1
    return claim_row(row, f"{ours:.1f} Hz ({rel:+.1%})",
                  "agree" if abs(rel) <= agree_within else "differ",
                  "" if abs(rel) <= note_beyond else row.why)


def _release_shape(row: PaperValue, ctx: Context) -> list[Claim]:
    first_step, rms_min = row.limits
    s = m.release_shape(ctx.bearing, float(row.at("width_mm")), float(row.at("speed_rpm")))
    ok = s.centred and s.first_step < first_step and s.rms_difference > rms_min
    return claim_row(row, f"peak {s.peak_mm * 1e3:.2f} um at the centre, lambda_max "
                  f"{s.lambda_max_mm * 1e3:.2f} um; area {s.area_ratio:.2f} of the sine's, RMS "
                  f"difference {s.rms_difference:.2f} lambda_max", "agree" if ok else "differ",
                  row.note if ok else row.why)


def _largest_line(row: PaperValue, ctx: Context) -> list[Claim]:
    run = ctx.rep.runs[str(row.at("run"))]
    top = m.largest_line(run)
    ok = top.label.startswith(str(row.at("line")))
    return claim_row(row, f"{top.label} at {top.frequency_hz:.1f} Hz, {top.amplitude:.2e} m",
                  "agree" if ok else "differ", speed_rpm=run.params.operation.speed_rpm)


def _within(row: PaperValue, ctx: Context) -> list[Claim]:
    lo, hi = row.value
    p2p = m.peak_to_peak(ctx.rep.runs[str(row.at("run"))])
    return claim_row(row, f"peak-to-peak {p2p:.2e} m", "agree" if lo <= p2p <= hi else "differ")


def _stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    a = m.largest_line(ctx.rep.runs[str(row.at("run"))]).amplitude
    b = m.largest_line(ctx.rep.runs[str(row.at("than"))]).amplitude
    return claim_row(row, f"{a:.2e} m vs {b:.2e} m", "agree" if a > b else "differ")


def _growth(row: PaperValue, ctx: Context) -> list[Claim]:
    series = [[ctx.best(ctx.series(s), mode) for s in words(row, "series")]
              for mode in ("f1", "f2")]
    ok = all(m.grows(v) for v in series)
    return claim_row(row, f"f1: {trend(series[0])} m; f2: {trend(series[1])} m",
                  "agree" if ok else "differ")


def _comparable(row: PaperValue, ctx: Context) -> list[Claim]:
    ds = ctx.series(str(row.at("series")))
    a6, a5 = (m.resonance(ds, ctx.bearing, "f_axis", k, ctx.modes["f1"]) for k in (6, 5))
    if a6 is None or a5 is None:
        return []
    prim = ctx.best(ds, "f1")
    ratio = max(a6.amplitude, a5.amplitude) / prim
    agree_from, partly_from = row.limits
    return claim_row(row, f"6x at {a6.speed_rpm:.0f} r/min: {a6.amplitude:.2e} m; 5x at "
                  f"{a5.speed_rpm:.0f} r/min: {a5.amplitude:.2e} m; primary at f1 {prim:.2e} m"
                  f" (ratio {ratio:.2f})", graded(ratio >= agree_from, ratio >= partly_from))


def _crossings_found(row: PaperValue, ctx: Context) -> list[Claim]:
    within_rpm, agree_hits, partly_hits = row.limits
    ds, mode_hz = ctx.series(str(row.at("series"))), ctx.modes[str(row.at("mode"))]
    speeds, band = m.band_maximum_over_speed(ds, mode_hz)
    found = m.local_peaks(speeds, band, int(row.at("peaks")))
    expect = [60 * mode_hz / int(k) for k in words(row, "harmonics")]
    near = [min((abs(s - e) for s, _ in found), default=np.inf) for e in expect]
    hits = sum(d <= within_rpm for d in near)
    return claim_row(
        row, f"crossings of our {row.at('mode')}: " + ", ".join(f"{e:.0f}" for e in expect) +
        f" r/min; local maxima of the {row.at('mode')} band found at " +
        ", ".join(f"{s:.0f}" for s, _ in sorted(found)) + f" r/min ({hits} of {len(expect)} "
        f"within {within_rpm:g} r/min of a crossing)",
        graded(hits >= agree_hits, hits >= partly_hits),
        row.why if hits < len(expect) else "")


def _harmonic_growth(row: PaperValue, ctx: Context) -> list[Claim]:
    ds = ctx.series(str(row.at("series")))
    lo, hi = ds["speed_rpm"].values.min(), ds["speed_rpm"].values.max()
    speeds = [float(s) for s in words(row, "speeds_rpm") if lo <= float(s) <= hi]
    table = {k: [m.harmonic_amplitudes(ds, ctx.bearing, s)[k] for s in speeds]
             for k in (1, 2, 3)}
    growth = {k: v[-1] / v[0] for k, v in table.items()}
    clear, some = row.limits
    shown = "; ".join(f"{k}x: " + ", ".join(f"{a:.1e}" for a in v) + f" m (x{growth[k]:.2f})"
                      for k, v in table.items())
    return claim_row(row, f"at {', '.join(f'{s:g}' for s in speeds)} r/min: {shown}",
                  graded(min(growth.values()) >= clear, min(growth.values()) > some))


def _third_is_largest(h: dict[int, float]) -> bool:
    return h[3] > h[1] and h[3] > h[2]


def _third_largest(row: PaperValue, ctx: Context) -> list[Claim]:
    h = m.harmonic_amplitudes(ctx.series(str(row.at("series"))), ctx.bearing,
                              float(row.at("speed_rpm")))
    return claim_row(row, f"1x {h[1]:.2e}, 2x {h[2]:.2e}, 3x {h[3]:.2e} m",
                  "agree" if _third_is_largest(h) else "differ")


def _third_largest_in_both(row: PaperValue, ctx: Context) -> list[Claim]:
    speed = float(row.at("speed_rpm"))
    hs = [m.harmonic_amplitudes(ctx.series(s), ctx.bearing, speed) for s in words(row, "series")]
    labels = str(row.at("labels")).split("|")
    shown = "; ".join(f"{label} " + "/".join(f"{h[k]:.2e}" for k in (1, 2, 3)) + " m"
                      for label, h in zip(labels, hs, strict=True))
    return claim_row(row, f"at {speed:g} r/min, 1x/2x/3x: {shown}",
                  "agree" if all(_third_is_largest(h) for h in hs) else "differ")


def _inner_stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    outer, inner = ctx.races(ctx.series(str(row.at("series"))), str(row.at("mode")))
    return claim_row(row, f"BPFI {metres(inner)}, BPFO {metres(outer)} at {row.at('mode')}",
                  "agree" if (inner or 0) > (outer or 0) else "differ")


def _inner_falls_outer_rises(row: PaperValue, ctx: Context) -> list[Claim]:
    races = [ctx.races(ctx.series(s), str(row.at("mode"))) for s in words(row, "series")]
    bpfo = [o or np.nan for o, _ in races]
    bpfi = [i or np.nan for _, i in races]
    ok_in, ok_out = m.falls(bpfi), m.grows(bpfo)
    return claim_row(row, f"BPFI: {trend(bpfi)} m; BPFO: {trend(bpfo)} m",
                  graded(ok_in and ok_out, ok_out))


def _outer_stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    names = words(row, "series")
    races = {s: ctx.races(ctx.series(s), str(row.at("mode"))) for s in names}
    wins = {s: (o or 0) > (i or 0) for s, (o, i) in races.items()}
    verdict = graded(all(wins.values()), any(wins.values()))
    return claim_row(row, "; ".join(f"{s}: BPFO {metres(o)} vs BPFI {metres(i)}"
                                 for s, (o, i) in races.items()), verdict,
                  "" if verdict == "agree" else row.why.format(
                      series=", ".join(s for s, w in wins.items() if not w)))


#: Verdict rules by the name a row of the table gives.
RULES: dict[str, Rule] = {
    "ratio": _ratio, "either": _either, "relative": _relative,
    "release_shape": _release_shape, "largest_line": _largest_line, "within": _within,
    "stronger": _stronger, "growth": _growth, "comparable": _comparable,
    "crossings_found": _crossings_found, "harmonic_growth": _harmonic_growth,
    "third_largest": _third_largest, "third_largest_in_both": _third_largest_in_both,
    "inner_stronger": _inner_stronger, "inner_falls_outer_rises": _inner_falls_outer_rises,
    "outer_stronger": _outer_stronger, **STUDY_RULES,
}


def preload_de3_rows(rep: Reproduction) -> list[tuple[float, float, xr.Dataset]]:
    """The de3 waterfall of the base preload and of every preload of the profile that was
    swept, sorted by (y0, z0)."""
    base: Parameters = rep.base
    rows = [(y0, z0, rep.sweeps[f"preload_y{y0:g}_z{z0:g}_de3"]) for y0, z0 in
            rep.profile.preloads if f"preload_y{y0:g}_z{z0:g}_de3" in rep.sweeps]
    return sorted([(base.operation.preload_y0_mm, base.operation.preload_z0_mm,
                    rep.sweeps["waterfall_de3"]), *rows], key=lambda r: (r[0], r[1]))


def evaluate_claims(rep: Reproduction, preload_rows: PreloadRows) -> list[Claim]:
    """All claims of :data:`PAPER_CLAIMS`, in the paper's order; ``preload_rows`` holds the
    Fig. 20 series of each preload tried."""
    f1, f2, _ = natural_frequencies(rep.base)
    ctx = Context(rep, preload_rows, preload_de3_rows(rep), {"f1": f1, "f2": f2})
    return [claim for row in PAPER_CLAIMS for claim in RULES[row.rule](row, ctx)]
