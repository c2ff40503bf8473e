"""Each claim of the paper, measured on the reproduction and judged.

:func:`evaluate_claims` iterates over the table
:data:`millvib.reproduce.paper_values.PAPER_CLAIMS`: each row names its measurement (a
function of :mod:`millvib.reproduce.measures`) and its verdict rule, a key of :data:`RULES`.
Numerical verdicts ("ratio"): "agree" within 25 %, "partly" within a factor of 2, "differ"
beyond (:func:`judge`). Qualitative claims state the measured evidence in the "millvib" column.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from millvib.parameters import BearingGeometry, Parameters
from millvib.reproduce import measures as m
from millvib.reproduce.paper_values import BY_KEY, PAPER_CLAIMS, PaperValue
from millvib.reproduce.report import Claim, Verdict
from millvib.reproduce.results import Reproduction
from millvib.simulate import natural_frequencies

AGREE = 0.25
PARTLY = 2.0

#: (y0, z0) [mm] and the sweep made with them.
PreloadRows = Sequence[tuple[float, float, xr.Dataset]]


def judge(paper: float, ours: float) -> Verdict:
    """agree within 25 %, partly within a factor of 2, else differ."""
    if paper == 0 or not np.isfinite(ours) or ours <= 0:
        return "differ"
    ratio = ours / paper
    if abs(ratio - 1) <= AGREE:
        return "agree"
    if 1 / PARTLY <= ratio <= PARTLY:
        return "partly"
    return "differ"


def _m(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2e} m"


def _trend(values: Sequence[float] | np.ndarray) -> str:
    return ", ".join(f"{v:.3g}" for v in values)


def _rank(v: Verdict) -> int:
    return {"agree": 0, "partly": 1, "differ": 2}[v]


def _graded(full: bool, some: bool) -> Verdict:
    return "agree" if full else ("partly" if some else "differ")


@dataclass
class Context:
    """What the rules measure on: the reproduction's base parameters, natural frequencies,
    runs and sweeps, and the preload study's sweeps."""

    rep: Reproduction
    indicator_rows: PreloadRows = ()  #: the Fig. 20 series for each preload tried
    de3_rows: PreloadRows = ()  #: the de3 waterfall for each preload tried
    modes: dict[str, float] = field(default_factory=dict)  #: f1, f2 [Hz]
    _primary: dict[tuple[int, str, str | None], float | None] = field(default_factory=dict)

    @property
    def bearing(self) -> BearingGeometry:
        return self.rep.base.bearing

    def series(self, name: str) -> xr.Dataset:
        """The waterfall sweep of a fault preset (``in1`` .. ``de6``)."""
        return self.rep.sweeps[f"waterfall_{name}"]

    def primary(self, ds: xr.Dataset, mode: str, source: str | None = None) -> float | None:
        """:func:`measures.primary_resonance` at mode ``f1`` or ``f2`` (kept once measured)."""
        key = (id(ds), mode, source)
        if key not in self._primary:
            self._primary[key] = m.primary_resonance(ds, self.bearing, self.modes[mode], source)
        return self._primary[key]


Rule = Callable[[PaperValue, Context], list[Claim]]


def paper_text(row: PaperValue) -> str:
    """The "paper" cell of a row: its own text, else its value in its unit."""
    if row.paper:
        return row.paper
    return _m(row.value[0]) if row.unit == "m" else f"{row.value[0]:.1f} {row.unit}"


def _claim(row: PaperValue, ours: str, verdict: Verdict, reason: str | None = None,
           **fill: Any) -> list[Claim]:
    """The row's claim; ``reason`` defaults to the row's "why" unless it agrees."""
    if reason is None:
        reason = "" if verdict == "agree" else row.why
    return [Claim(row.key, row.figure, row.statement.format(**fill), paper_text(row), ours,
                  verdict, reason)]


def _words(row: PaperValue, name: str) -> list[str]:
    return str(row.at(name)).split()


def _amplitude(row: PaperValue, ctx: Context) -> tuple[float | None, dict[str, Any]]:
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
    ours, fill = _amplitude(row, ctx)
    if fill.pop("skip", False):
        return []
    paper = row.value[0]
    verdict = judge(paper, float("nan") if ours is None else ours)
    shown = _m(ours) if ours is None else f"{_m(ours)} ({ours / paper:.2g} x the paper's)"
    return _claim(row, shown, verdict, **fill)


def _either(row: PaperValue, ctx: Context) -> list[Claim]:
    ours, _ = _amplitude(row, ctx)
    x = float("nan") if ours is None else ours
    texts = row.paper.split(" or ")
    which = texts[int(np.argmin([abs(np.log(x / v)) for v in row.value]))]
    verdict = min((judge(v, x) for v in row.value), key=_rank)
    return _claim(row, f"{x:.2e} m (closer to {which})", verdict)


def _relative(row: PaperValue, ctx: Context) -> list[Claim]:
    agree_within, note_beyond = row.limits
    implied = m.implied_frequency(int(row.at("harmonic")), float(row.at("speed_rpm")))
    ours = ctx.modes[str(row.at("mode"))]
    rel = ours / implied - 1
    return _claim(row, f"{ours:.1f} Hz ({rel:+.1%})",
                  "agree" if abs(rel) <= agree_within else "differ",
                  "" if abs(rel) <= note_beyond else row.why)


def _release_shape(row: PaperValue, ctx: Context) -> list[Claim]:
    first_step, rms_min = row.limits
    s = m.release_shape(ctx.bearing, float(row.at("width_mm")), float(row.at("speed_rpm")))
    ok = s.centred and s.first_step < first_step and s.rms_difference > rms_min
    return _claim(row, f"peak {s.peak_mm * 1e3:.2f} um at the centre, lambda_max "
                  f"{s.lambda_max_mm * 1e3:.2f} um; area {s.area_ratio:.2f} of the sine's, RMS "
                  f"difference {s.rms_difference:.2f} lambda_max", "agree" if ok else "differ",
                  row.note if ok else row.why)


def _largest_line(row: PaperValue, ctx: Context) -> list[Claim]:
    run = ctx.rep.runs[str(row.at("run"))]
    top = m.largest_line(run)
    ok = top.label.startswith(str(row.at("line")))
    return _claim(row, f"{top.label} at {top.frequency_hz:.1f} Hz, {top.amplitude:.2e} m",
                  "agree" if ok else "differ", speed_rpm=run.params.operation.speed_rpm)


def _within(row: PaperValue, ctx: Context) -> list[Claim]:
    lo, hi = row.value
    p2p = m.peak_to_peak(ctx.rep.runs[str(row.at("run"))])
    return _claim(row, f"peak-to-peak {p2p:.2e} m", "agree" if lo <= p2p <= hi else "differ")


def _stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    a = m.largest_line(ctx.rep.runs[str(row.at("run"))]).amplitude
    b = m.largest_line(ctx.rep.runs[str(row.at("than"))]).amplitude
    return _claim(row, f"{a:.2e} m vs {b:.2e} m", "agree" if a > b else "differ")


def _growth(row: PaperValue, ctx: Context) -> list[Claim]:
    series = [[ctx.primary(ctx.series(s), mode) for s in _words(row, "series")]
              for mode in ("f1", "f2")]
    ok = all(m.grows(v) for v in series)  # type: ignore[arg-type]
    return _claim(row, f"f1: {_trend(series[0])} m; f2: {_trend(series[1])} m",  # type: ignore[arg-type]
                  "agree" if ok else "differ")


def _comparable(row: PaperValue, ctx: Context) -> list[Claim]:
    ds = ctx.series(str(row.at("series")))
    a6, a5 = (m.resonance(ds, ctx.bearing, "f_axis", k, ctx.modes["f1"]) for k in (6, 5))
    if a6 is None or a5 is None:
        return []
    prim = ctx.primary(ds, "f1")
    ratio = max(a6.amplitude, a5.amplitude) / prim  # type: ignore[operator]
    agree_from, partly_from = row.limits
    return _claim(row, f"6x at {a6.speed_rpm:.0f} r/min: {a6.amplitude:.2e} m; 5x at "
                  f"{a5.speed_rpm:.0f} r/min: {a5.amplitude:.2e} m; primary at f1 {prim:.2e} m"
                  f" (ratio {ratio:.2f})", _graded(ratio >= agree_from, ratio >= partly_from))


def _crossings_found(row: PaperValue, ctx: Context) -> list[Claim]:
    within_rpm, agree_hits, partly_hits = row.limits
    ds, mode_hz = ctx.series(str(row.at("series"))), ctx.modes[str(row.at("mode"))]
    speeds, band = m.band_maximum_over_speed(ds, mode_hz)
    found = m.local_peaks(speeds, band, int(row.at("peaks")))
    expect = [60 * mode_hz / int(k) for k in _words(row, "harmonics")]
    near = [min((abs(s - e) for s, _ in found), default=np.inf) for e in expect]
    hits = sum(d <= within_rpm for d in near)
    return _claim(
        row, f"crossings of our {row.at('mode')}: " + ", ".join(f"{e:.0f}" for e in expect) +
        f" r/min; local maxima of the {row.at('mode')} band found at " +
        ", ".join(f"{s:.0f}" for s, _ in sorted(found)) + f" r/min ({hits} of {len(expect)} "
        f"within {within_rpm:g} r/min of a crossing)",
        _graded(hits >= agree_hits, hits >= partly_hits),
        row.why if hits < len(expect) else "")


def _harmonic_growth(row: PaperValue, ctx: Context) -> list[Claim]:
    ds = ctx.series(str(row.at("series")))
    lo, hi = ds["speed_rpm"].values.min(), ds["speed_rpm"].values.max()
    speeds = [float(s) for s in _words(row, "speeds_rpm") if lo <= float(s) <= hi]
    table = {k: [m.harmonic_amplitudes(ds, ctx.bearing, s)[k] for s in speeds]
             for k in (1, 2, 3)}
    growth = {k: v[-1] / v[0] for k, v in table.items()}
    clear, some = row.limits
    shown = "; ".join(f"{k}x: " + ", ".join(f"{a:.1e}" for a in v) + f" m (x{growth[k]:.2f})"
                      for k, v in table.items())
    return _claim(row, f"at {', '.join(f'{s:g}' for s in speeds)} r/min: {shown}",
                  _graded(min(growth.values()) >= clear, min(growth.values()) > some))


def _third_is_largest(h: dict[int, float]) -> bool:
    return h[3] > h[1] and h[3] > h[2]


def _third_largest(row: PaperValue, ctx: Context) -> list[Claim]:
    h = m.harmonic_amplitudes(ctx.series(str(row.at("series"))), ctx.bearing,
                              float(row.at("speed_rpm")))
    return _claim(row, f"1x {h[1]:.2e}, 2x {h[2]:.2e}, 3x {h[3]:.2e} m",
                  "agree" if _third_is_largest(h) else "differ")


def _third_largest_in_both(row: PaperValue, ctx: Context) -> list[Claim]:
    speed = float(row.at("speed_rpm"))
    hs = [m.harmonic_amplitudes(ctx.series(s), ctx.bearing, speed) for s in _words(row, "series")]
    labels = str(row.at("labels")).split("|")
    shown = "; ".join(f"{label} " + "/".join(f"{h[k]:.2e}" for k in (1, 2, 3)) + " m"
                      for label, h in zip(labels, hs, strict=True))
    return _claim(row, f"at {speed:g} r/min, 1x/2x/3x: {shown}",
                  "agree" if all(_third_is_largest(h) for h in hs) else "differ")


def _races(ctx: Context, ds: xr.Dataset, mode: str) -> tuple[float | None, float | None]:
    return ctx.primary(ds, mode, "BPFO"), ctx.primary(ds, mode, "BPFI")


def _inner_stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    outer, inner = _races(ctx, ctx.series(str(row.at("series"))), str(row.at("mode")))
    return _claim(row, f"BPFI {_m(inner)}, BPFO {_m(outer)} at {row.at('mode')}",
                  "agree" if (inner or 0) > (outer or 0) else "differ")


def _inner_falls_outer_rises(row: PaperValue, ctx: Context) -> list[Claim]:
    races = [_races(ctx, ctx.series(s), str(row.at("mode"))) for s in _words(row, "series")]
    bpfo = [o or np.nan for o, _ in races]
    bpfi = [i or np.nan for _, i in races]
    ok_in, ok_out = m.falls(bpfi), m.grows(bpfo)
    return _claim(row, f"BPFI: {_trend(bpfi)} m; BPFO: {_trend(bpfo)} m",
                  _graded(ok_in and ok_out, ok_out))


def _outer_stronger(row: PaperValue, ctx: Context) -> list[Claim]:
    names = _words(row, "series")
    races = {s: _races(ctx, ctx.series(s), str(row.at("mode"))) for s in names}
    wins = {s: (o or 0) > (i or 0) for s, (o, i) in races.items()}
    verdict = _graded(all(wins.values()), any(wins.values()))
    return _claim(row, "; ".join(f"{s}: BPFO {_m(o)} vs BPFI {_m(i)}"
                                 for s, (o, i) in races.items()), verdict,
                  "" if verdict == "agree" else row.why.format(
                      series=", ".join(s for s, w in wins.items() if not w)))


def _indicator(row: PaperValue, ds: xr.Dataset) -> tuple[list[str], np.ndarray]:
    return [str(s) for s in ds["severity"].values], ds[str(row.at("indicator"))].values


def _turning_point(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    tp = m.turning_point(values)
    at = "none (monotone)" if tp is None else labels[tp]
    return _claim(row, f"{_trend(values)} {row.unit}; turning point: {at}",
                  _graded(at == row.at("at"), tp is not None))


def _interior_maximum(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    k = int(np.argmax(values))
    return _claim(row, f"{_trend(values)}; largest at {labels[k]}",
                  "agree" if m.interior_maximum(values) is not None else "differ")


def _minimum_at(row: PaperValue, ds: xr.Dataset) -> list[Claim]:
    labels, values = _indicator(row, ds)
    k, falls_then_rises = m.interior_minimum(values)
    return _claim(row, f"{_trend(values)}; minimum at {labels[k]}",
                  _graded(labels[k] == row.at("at") and falls_then_rises, falls_then_rises))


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
    return _claim(row, "; ".join(items), _graded(n_agree == len(items), n_agree > 0))


def _same_race_dominates(row: PaperValue, ctx: Context) -> list[Claim]:
    if not ctx.de3_rows:
        return []
    items, outer_first = [], set()
    for y0, z0, ds in ctx.de3_rows:
        outer, inner = _races(ctx, ds, str(row.at("mode")))
        items.append(f"y0 {y0:g}, z0 {z0:g}: BPFO {_m(outer)}, BPFI {_m(inner)}")
        outer_first.add((outer or 0) > (inner or 0))
    same = len(outer_first) == 1
    return _claim(row, "; ".join(items), "agree" if same else "partly", row.why.format(
        changes="does not change" if same else "changes with the preload"))


def _grows_with_angle(row: PaperValue, ctx: Context) -> list[Claim]:
    p2p = m.design_p2p(ctx.rep.sweeps["design"])
    angles = p2p["contact_angle_deg"].values
    share = m.monotone_fraction(p2p)
    agree_from, partly_from = row.limits
    return _claim(row, f"p2p rises monotonically with angle for {share:.0%} of Z; mean p2p "
                  f"{float(p2p.isel(contact_angle_deg=0).mean()):.2e} m at {angles[0]:g} deg, "
                  f"{float(p2p.isel(contact_angle_deg=-1).mean()):.2e} m at {angles[-1]:g} deg",
                  _graded(share >= agree_from, share >= partly_from))


def _extremes(row: PaperValue, ctx: Context) -> list[Claim]:
    p2p = m.design_p2p(ctx.rep.sweeps["design"])
    z, angles = p2p["rollers"].values, p2p["contact_angle_deg"].values
    top = p2p.isel(contact_angle_deg=-1).values
    z_min, z_max = int(z[np.argmin(top)]), int(z[np.argmax(top)])
    want_min, want_max = (int(v) for v in row.value)
    return _claim(row, f"min at Z = {z_min}, max at Z = {z_max}; p2p {_trend(top)} m",
                  _graded(z_min == want_min and z_max == want_max,
                          z_min == want_min or z_max == want_max), angle_deg=float(angles[-1]))


def _on_indicators(rule: Callable[[PaperValue, xr.Dataset], list[Claim]]) -> Rule:
    return lambda row, ctx: rule(row, ctx.rep.sweeps["indicators"])


#: Verdict rules by the name a row of the table gives.
RULES: dict[str, Rule] = {
    "ratio": _ratio, "either": _either, "relative": _relative,
    "release_shape": _release_shape, "largest_line": _largest_line, "within": _within,
    "stronger": _stronger, "growth": _growth, "comparable": _comparable,
    "crossings_found": _crossings_found, "harmonic_growth": _harmonic_growth,
    "third_largest": _third_largest, "third_largest_in_both": _third_largest_in_both,
    "inner_stronger": _inner_stronger, "inner_falls_outer_rises": _inner_falls_outer_rises,
    "outer_stronger": _outer_stronger, "every_preload": _every_preload,
    "same_race_dominates": _same_race_dominates, "grows_with_angle": _grows_with_angle,
    "extremes": _extremes,
    **{name: _on_indicators(rule) for name, rule in INDICATOR_RULES.items()},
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
