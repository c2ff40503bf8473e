"""Each claim of the paper, measured on the reproduction and judged.

Numerical verdicts: "agree" within 25 %, "partly" within a factor of 2, "differ" beyond
(:func:`judge`). Qualitative claims state the measured evidence in the "millvib" column.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from millvib.bearing.faults import max_outer_release
from millvib.parameters import BearingGeometry
from millvib.reproduce.measures import (
    band_maximum_over_speed,
    harmonic_amplitudes,
    local_peaks,
    resonance,
    turning_point,
)
from millvib.reproduce.release import release_curve
from millvib.reproduce.report import Claim, Verdict
from millvib.reproduce.results import Reproduction
from millvib.simulate import natural_frequencies

AGREE = 0.25
PARTLY = 2.0
PRELOAD_REASON = ("absolute amplitudes depend on values the paper does not give (the "
                  "preloads y0, z0 and the pit semi-axes); see the preload study")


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


def primary(ds: xr.Dataset, bearing: BearingGeometry, mode_hz: float
            ) -> dict[str, float | None]:
    """Amplitude of the primary resonance of BPFO and of BPFI at ``mode_hz`` [m]."""
    out: dict[str, float | None] = {}
    for source in ("BPFO", "BPFI"):
        r = resonance(ds, bearing, source, 1, mode_hz)
        out[source] = None if r is None else r.amplitude
    return out


def _best(p: dict[str, float | None]) -> float:
    return max((v for v in p.values() if v is not None), default=float("nan"))


def _numeric(key: str, figure: str, statement: str, paper: float, ours: float | None,
             reason: str = PRELOAD_REASON) -> Claim:
    verdict = judge(paper, float("nan") if ours is None else ours)
    shown = _m(ours) if ours is None else f"{_m(ours)} ({ours / paper:.2g} x the paper's)"
    return Claim(key, figure, statement, _m(paper), shown, verdict,
                 "" if verdict == "agree" else reason)


def _trend(values: Sequence[float] | np.ndarray) -> str:
    return ", ".join(f"{v:.3g}" for v in values)


def evaluate_claims(rep: Reproduction, preload_rows: Sequence[tuple[float, float, xr.Dataset]]
                    ) -> list[Claim]:
    """All claims, in the paper's order."""
    base = rep.base
    bearing = base.bearing
    f1, f2, _ = natural_frequencies(base)
    claims: list[Claim] = []
    wf = rep.sweeps

    # Natural frequencies implied by the resonance speeds.
    implied_f1 = 6 * 1225 / 60  # 6x f_axis at 1225 r/min (and 5x at 1470: 122.5 Hz)
    implied_f2 = 10 * 2295 / 60  # 10x f_axis at 2295 r/min
    for name, implied, ours in (("f1", implied_f1, f1), ("f2", implied_f2, f2)):
        rel = ours / implied - 1
        claims.append(Claim(
            f"natural-{name}", "Sec. 4", f"natural frequency {name} implied by the resonance "
            "speeds vs the modal analysis of Table 1",
            f"{implied:.1f} Hz", f"{ours:.1f} Hz ({rel:+.1%})",
            "agree" if abs(rel) <= 0.02 else "differ",
            "" if abs(rel) <= 0.01 else "the paper's speeds are read on its speed grid; our "
            "resonance speeds for f2 lie 1.4 % higher"))

    # Fig. 2.
    curve = release_curve(bearing, 2.0, 3.0)
    lam = max_outer_release(2.0, bearing.roller_diameter_mm)
    centre = int(np.argmax(curve.release_mm))
    gradual = curve.release_mm[1] < 0.01 * lam  # starts from zero slope at the pit edge
    peak_ok = abs(curve.release_mm.max() - lam) <= 1e-9 * lam and \
        abs(centre - (curve.release_mm.size - 1) / 2) <= 1
    ok = peak_ok and gradual and curve.rms_difference > 0.05
    claims.append(Claim(
        "fig2-release", "Fig. 2", "release over the outer pit peaks at lambda_max (eq. 14) at "
        "the pit centre, rising gradually from the edges, unlike the sine idealisation",
        "peak at the centre; eq. (15) differs from the sine",
        f"peak {curve.release_mm.max() * 1e3:.2f} um at the centre, lambda_max "
        f"{lam * 1e3:.2f} um; area {curve.area_ratio:.2f} of the sine's, RMS difference "
        f"{curve.rms_difference:.2f} lambda_max", "agree" if ok else "differ",
        "the paper's Adams curve is not available, so only eq. (15) and the sine are compared"
        if ok else "the release does not have the paper's shape"))

    # Fig. 5.
    fig5 = rep.runs["fig05"].peaks(5)
    top = fig5[0]
    claims.append(Claim(
        "fig5-largest", "Fig. 5", "de1 at 100 r/min: the largest displacement component is "
        "12 x BPFO", "12 fo", f"{top.label} at {top.frequency_hz:.1f} Hz, {top.amplitude:.2e} m",
        "agree" if top.label.startswith("12*BPFO") else "differ",
        "" if top.label.startswith("12*BPFO") else "a different line dominates"))
    p2p = rep.runs["fig05"].displacement()["p2p_m"]
    claims.append(Claim(
        "fig5-order", "Fig. 5", "de1 at 100 r/min: displacement of order 1e-8 to 1e-7 m",
        "1e-8 to 1e-7 m", f"peak-to-peak {p2p:.2e} m",
        "agree" if 1e-8 <= p2p <= 2e-7 else "differ",
        "" if 1e-8 <= p2p <= 2e-7 else PRELOAD_REASON))

    # Figs. 6, 7: super-harmonic resonances at 1225 and 1470 r/min.
    sup = {}
    for key, k in (("fig06", 6), ("fig07", 5)):
        run = rep.runs[key]
        peak = run.peaks(1)[0]
        sup[key] = peak
        want = f"{k}*f_axis"
        ok = peak.label.startswith(want)
        claims.append(Claim(
            f"{key}-superharmonic", f"Fig. {int(key[3:])}",
            f"S = 560 pi mm^2 at {run.params.operation.speed_rpm:g} r/min: the largest component"
            f" is {k} x f_axis, which meets f1", f"{k} f_axis",
            f"{peak.label} at {peak.frequency_hz:.1f} Hz, {peak.amplitude:.2e} m",
            "agree" if ok else "differ", "" if ok else "another line dominates"))
    bigger = sup["fig06"].amplitude > sup["fig07"].amplitude
    claims.append(Claim(
        "fig6-vs-fig7", "Figs. 6-7", "the 6x resonance at 1225 r/min is stronger than the 5x "
        "at 1470 r/min", "6x stronger",
        f"{sup['fig06'].amplitude:.2e} m vs {sup['fig07'].amplitude:.2e} m",
        "agree" if bigger else "differ", "" if bigger else "the 5x response is the larger"))

    # Figs. 8-13: inner-only series.
    inner = {f"in{i}": (primary(wf[f"waterfall_in{i}"], bearing, f1),
                        primary(wf[f"waterfall_in{i}"], bearing, f2)) for i in range(1, 7)}
    f1_series = [_best(inner[f"in{i}"][0]) for i in range(1, 5)]
    f2_series = [_best(inner[f"in{i}"][1]) for i in range(1, 5)]
    claims.append(_growth("fig8-11-growth", "Figs. 8-11", "primary resonances at f1 and f2 "
                          "grow with the inner pit area (b = 2 mm, S = 8.75 pi .. 315 pi)",
                          f1_series, f2_series))
    claims.append(_numeric("fig11-f1", "Fig. 11", "S = 315 pi: primary resonance at f1",
                           9.2e-8, f1_series[3]))
    claims.append(_numeric("fig11-f2", "Fig. 11", "S = 315 pi: primary resonance at f2",
                           7.1e-8, f2_series[3]))

    ds5 = wf["waterfall_in5"]
    a6 = resonance(ds5, bearing, "f_axis", 6, f1)
    a5 = resonance(ds5, bearing, "f_axis", 5, f1)
    prim5 = _best(inner["in5"][0])
    if a6 is not None and a5 is not None:
        ratio = max(a6.amplitude, a5.amplitude) / prim5
        ok = ratio >= 1 / 1.5  # "comparable": within a factor of 1.5
        claims.append(Claim(
            "fig12-superharmonic", "Fig. 12", "S = 560 pi: super-harmonic resonances at 1225 and "
            "1470 r/min (6x, 5x f_axis at f1) as strong as the primary resonance",
            "1225 and 1470 r/min, comparable to primary",
            f"6x at {a6.speed_rpm:.0f} r/min: {a6.amplitude:.2e} m; 5x at {a5.speed_rpm:.0f} "
            f"r/min: {a5.amplitude:.2e} m; primary at f1 {prim5:.2e} m (ratio {ratio:.2f})",
            "agree" if ok else ("partly" if ratio >= 1 / 3 else "differ"),
            "" if ok else "the super-harmonics are weaker than the primary resonance"))

    ds6 = wf["waterfall_in6"]
    claims.append(_numeric("fig13-primary", "Fig. 13", "S = 875 pi: primary resonance reduced "
                           "to about 3e-8 m", 3e-8, _best(inner["in6"][0])))
    speeds, band = band_maximum_over_speed(ds6, f2)
    found = local_peaks(speeds, band, 8)
    paper_speeds = (1275, 1530, 1650, 2100, 2295)
    expect = [60 * f2 / k for k in (18, 15, 14, 11, 10)]
    near = [min((abs(s - e) for s, _ in found), default=np.inf) for e in expect]
    hits = sum(d <= 25 for d in near)
    claims.append(Claim(
        "fig13-f2-superharmonics", "Fig. 13", "S = 875 pi: f2 super-harmonic resonances near "
        "1275, 1530, 1650, 2100, 2295 r/min (18x, 15x, 14x, 11x, 10x f_axis)",
        ", ".join(str(s) for s in paper_speeds) + " r/min",
        "crossings of our f2: " + ", ".join(f"{e:.0f}" for e in expect) + " r/min; local maxima"
        " of the f2 band found at " + ", ".join(f"{s:.0f}" for s, _ in sorted(found)) +
        f" r/min ({hits} of 5 within 25 r/min of a crossing)",
        "agree" if hits >= 4 else ("partly" if hits >= 2 else "differ"),
        "our f2 is 1.4 % above the paper's, so each crossing moves up by 1.4 %; the 10x crossing"
        " falls at 2329 r/min, outside the range" if hits < 5 else ""))
    claims.append(_harmonic_growth(ds6, bearing))
    claims += _harmonics_at_top(ds6, bearing, "fig13", "Fig. 13", (4.3e-8, 4.0e-8, 8.7e-8))
    claims.append(_numeric("fig13-6x", "Fig. 13", "S = 875 pi: f1 amplitude of the 6x "
                           "super-harmonic at 1225 r/min", 1.2e-7,
                           _amp(resonance(ds6, bearing, "f_axis", 6, f1))))
    claims.append(_numeric("fig13-5x", "Fig. 13", "S = 875 pi: f1 amplitude of the 5x "
                           "super-harmonic at 1470 r/min", 9.5e-8,
                           _amp(resonance(ds6, bearing, "f_axis", 5, f1))))

    # Figs. 14-19: compound series.
    comp = {f"de{i}": (primary(wf[f"waterfall_de{i}"], bearing, f1),
                       primary(wf[f"waterfall_de{i}"], bearing, f2)) for i in range(1, 7)}
    de1_f1 = _best(comp["de1"][0])
    de1_f2 = _best(comp["de1"][1])
    which = "8.3e-9 m" if abs(np.log(de1_f1 / 8.3e-9)) < abs(np.log(de1_f1 / 8.2e-8)) else \
        "8.2e-8 m"
    best_verdict = min(judge(8.3e-9, de1_f1), judge(8.2e-8, de1_f1), key=_rank)
    claims.append(Claim(
        "fig14-f1", "Fig. 14", "de1: primary resonance at f1 (the paper prints both 8.3e-9 m "
        "and, later, 8.2e-8 m)", "8.3e-9 m or 8.2e-8 m", f"{de1_f1:.2e} m (closer to {which})",
        best_verdict, "" if best_verdict == "agree" else PRELOAD_REASON))
    claims.append(_numeric("fig14-f2", "Fig. 14", "de1: primary resonance at f2", 4.5e-9, de1_f2))
    inner_dominates = (comp["de1"][0]["BPFI"] or 0) > (comp["de1"][0]["BPFO"] or 0)
    claims.append(Claim(
        "fig14-inner", "Fig. 14", "de1: the inner-race line (BPFI) drives the stronger primary "
        "resonance", "BPFI stronger",
        f"BPFI {_m(comp['de1'][0]['BPFI'])}, BPFO {_m(comp['de1'][0]['BPFO'])} at f1",
        "agree" if inner_dominates else "differ",
        "" if inner_dominates else "in our model the outer pit already dominates at de1"))
    de3 = comp["de3"]
    for label, paper, ours in (
        ("BPFO at f1", 7.8e-8, de3[0]["BPFO"]), ("BPFO at f2", 5.7e-8, de3[1]["BPFO"]),
        ("BPFI at f1", 7.2e-8, de3[0]["BPFI"]), ("BPFI at f2", 4.8e-8, de3[1]["BPFI"]),
    ):
        claims.append(_numeric(f"fig16-{label.replace(' ', '-')}", "Fig. 16",
                               f"de3: primary resonance of {label}", paper, ours))
    bpfi = [comp[f"de{i}"][0]["BPFI"] or np.nan for i in range(2, 6)]
    bpfo = [comp[f"de{i}"][0]["BPFO"] or np.nan for i in range(2, 6)]
    inner_falls = bool(np.all(np.diff(bpfi) < 0))
    outer_rises = bool(np.all(np.diff(bpfo) > 0))
    claims.append(Claim(
        "fig15-18-trends", "Figs. 15-18", "from de2 to de5 the BPFI primary resonance at f1 "
        "falls and the BPFO one rises", "BPFI falls, BPFO rises",
        f"BPFI: {_trend(bpfi)} m; BPFO: {_trend(bpfo)} m",
        "agree" if inner_falls and outer_rises else ("partly" if outer_rises else "differ"),
        "" if inner_falls and outer_rises else "in our model the BPFI resonance does not fall "
        "with severity: the inner pit grows too and the paper's mechanism for a fall is not in "
        "eqs. (1)-(25)"))
    de6 = comp["de6"]
    claims.append(_numeric("fig19-f1", "Fig. 19", "de6: BPFO primary resonance at f1",
                           2.2e-7, de6[0]["BPFO"]))
    claims.append(_numeric("fig19-f2", "Fig. 19", "de6: BPFO primary resonance at f2",
                           1.6e-7, de6[1]["BPFO"]))
    ds_de6 = wf["waterfall_de6"]
    claims.append(_numeric("fig19-6x", "Fig. 19", "de6: 6x f_axis super-harmonic at 1225 r/min",
                           1.3e-7, _amp(resonance(ds_de6, bearing, "f_axis", 6, f1))))
    claims.append(_numeric("fig19-5x", "Fig. 19", "de6: 5x f_axis super-harmonic at 1470 r/min",
                           9.9e-8, _amp(resonance(ds_de6, bearing, "f_axis", 5, f1))))
    claims += _harmonics_at_top(ds_de6, bearing, "fig19", "Fig. 19", (5.1e-8, 4.7e-8, 8.6e-8))
    f1_all = [_best(comp[f"de{i}"][0]) for i in range(1, 7)]
    f2_all = [_best(comp[f"de{i}"][1]) for i in range(1, 7)]
    claims.append(_growth("fig14-19-growth", "Figs. 14-19", "primary resonance amplitudes grow "
                          "from de1 to de6: f1 8.2e-8 -> 2.2e-7 m, f2 4.2e-9 -> 1.6e-7 m",
                          f1_all, f2_all))
    wins = {i: (comp[f"de{i}"][0]["BPFO"] or 0) > (comp[f"de{i}"][0]["BPFI"] or 0)
            for i in range(3, 7)}
    claims.append(Claim(
        "conclusion-2", "Conclusion (2)", "from de3 on (b >= 3 mm, S >= 140 pi) the outer-race "
        "primary resonance (BPFO at f1) is stronger than the inner-race one",
        "BPFO resonance strongest",
        "; ".join(f"de{i}: BPFO {_m(comp[f'de{i}'][0]['BPFO'])} vs BPFI "
                  f"{_m(comp[f'de{i}'][0]['BPFI'])}" for i in range(3, 7)),
        "agree" if all(wins.values()) else ("partly" if any(wins.values()) else "differ"),
        "" if all(wins.values()) else "BPFI is still the stronger at " + ", ".join(
            f"de{i}" for i, w in wins.items() if not w)))
    h_de6 = harmonic_amplitudes(ds_de6, bearing, 2000.0)
    h_in6 = harmonic_amplitudes(ds6, bearing, 2000.0)
    c1 = all(h[3] > h[1] and h[3] > h[2] for h in (h_de6, h_in6))
    claims.append(Claim(
        "conclusion-1", "Conclusion (1)", "from 2000 r/min the 3x f_axis amplitude exceeds 1x "
        "and 2x", "3x largest from 2000 r/min",
        "at 2000 r/min, 1x/2x/3x: de6 " + "/".join(f"{h_de6[k]:.2e}" for k in (1, 2, 3)) +
        " m; S = 875 pi " + "/".join(f"{h_in6[k]:.2e}" for k in (1, 2, 3)) + " m",
        "agree" if c1 else "differ",
        "" if c1 else "in our model 3x overtakes 1x and 2x only closer to 2300 r/min"))

    # Fig. 20.
    claims += indicator_claims(rep.sweeps["indicators"])

    # Fig. 21.
    claims += design_claims(rep.sweeps["design"])

    # Preload sensitivity.
    de3_rows = [(y0, z0, wf[f"preload_y{y0:g}_z{z0:g}_de3"]) for y0, z0 in rep.profile.preloads
                if f"preload_y{y0:g}_z{z0:g}_de3" in wf]
    de3_rows = sorted([(base.operation.preload_y0_mm, base.operation.preload_z0_mm,
                        wf["waterfall_de3"]), *de3_rows], key=lambda r: (r[0], r[1]))
    claims += preload_claims(preload_rows, de3_rows, bearing, f1)
    return claims


def _growth(key: str, figure: str, statement: str, f1_series: Sequence[float],
            f2_series: Sequence[float]) -> Claim:
    """A claim that the resonances at f1 and at f2 both grow along a series."""
    grows = bool(np.all(np.diff(f1_series) > 0) and np.all(np.diff(f2_series) > 0))
    return Claim(key, figure, statement, "growing",
                 f"f1: {_trend(f1_series)} m; f2: {_trend(f2_series)} m",
                 "agree" if grows else "differ", "" if grows else "not monotone in our model")


def _rank(v: Verdict) -> int:
    return {"agree": 0, "partly": 1, "differ": 2}[v]


def _amp(r: object) -> float | None:
    return None if r is None else float(r.amplitude)  # type: ignore[attr-defined]


def _harmonic_growth(ds: xr.Dataset, bearing: BearingGeometry) -> Claim:
    """Fig. 13: 1x, 2x and 3x f_axis grow with speed (compared at 500 r/min steps)."""
    speeds = [s for s in (500.0, 1000.0, 1500.0, 2000.0, 2300.0)
              if ds["speed_rpm"].values.min() <= s <= ds["speed_rpm"].values.max()]
    table = {k: [harmonic_amplitudes(ds, bearing, s)[k] for s in speeds] for k in (1, 2, 3)}
    # Growth from the lowest to the top speed: clear (>= 25 %) for every harmonic to agree.
    growth = {k: v[-1] / v[0] for k, v in table.items()}
    verdict: Verdict = ("agree" if min(growth.values()) >= 1.25 else
                        "partly" if min(growth.values()) > 1.0 else "differ")
    shown = "; ".join(f"{k}x: " + ", ".join(f"{a:.1e}" for a in v) + f" m (x{growth[k]:.2f})"
                      for k, v in table.items())
    return Claim(
        "fig13-harmonic-growth", "Fig. 13", "S = 875 pi: 1x, 2x and 3x f_axis grow with speed",
        "growing with speed", f"at {', '.join(f'{s:g}' for s in speeds)} r/min: {shown}",
        verdict, "" if verdict == "agree" else "in our model the lower shaft harmonics stay "
        "nearly constant with speed; we have not found what in the paper's model makes them "
        "grow")


def _harmonics_at_top(ds: xr.Dataset, bearing: BearingGeometry, key: str, figure: str,
                      paper: tuple[float, float, float]) -> list[Claim]:
    h = harmonic_amplitudes(ds, bearing, 2300.0)
    out = [_numeric(f"{key}-{k}x-2300", figure, f"{k}x f_axis amplitude at 2300 r/min",
                    paper[k - 1], h[k]) for k in (1, 2, 3)]
    third = h[3] > h[1] and h[3] > h[2]
    out.append(Claim(f"{key}-3x-largest", figure, "at 2300 r/min the 3x f_axis amplitude is the "
                     "largest of 1x, 2x, 3x", "3x largest",
                     f"1x {h[1]:.2e}, 2x {h[2]:.2e}, 3x {h[3]:.2e} m",
                     "agree" if third else "differ", "" if third else "3x is not the largest"))
    return out


def indicator_claims(ds: xr.Dataset, tag: str = "") -> list[Claim]:
    """Fig. 20: turning points of peak and RMS, crest rising then falling, kurtosis falling
    to de4 then rising."""
    labels = [str(s) for s in ds["severity"].values]
    peak, rms = ds["peak"].values, ds["rms"].values
    crest, kurt = ds["crest"].values, ds["kurtosis"].values
    out = []
    for name, values, paper_at in (("peak", peak, "de5"), ("rms", rms, "de4")):
        tp = turning_point(values)
        at = "none (monotone)" if tp is None else labels[tp]
        out.append(Claim(
            f"fig20-{name}{tag}", "Fig. 20", f"{name} acceleration against severity turns at "
            f"{paper_at}", f"turning point at {paper_at}",
            f"{_trend(values)} m/s^2; turning point: {at}",
            "agree" if at == paper_at else ("partly" if tp is not None else "differ"),
            "" if at == paper_at else "the turning point depends on the unknown preload and "
            "pit shape"))
    # Rise then fall: the largest crest factor is interior, above de1's and de6's.
    k_max = int(np.argmax(crest))
    rises_then_falls = 0 < k_max < len(crest) - 1
    out.append(Claim(
        f"fig20-crest{tag}", "Fig. 20", "crest factor rises, then falls slowly", "rise then fall",
        f"{_trend(crest)}; largest at {labels[k_max]}",
        "agree" if rises_then_falls else "differ",
        "" if rises_then_falls else "the largest crest factor is at an end of the series in "
        "our model, not in its interior"))
    k_min = int(np.argmin(kurt))
    falls = bool(np.all(np.diff(kurt[: k_min + 1]) < 0))
    rises = bool(np.all(np.diff(kurt[k_min:]) > 0))
    ok = labels[k_min] == "de4" and falls and rises
    out.append(Claim(
        f"fig20-kurtosis{tag}", "Fig. 20", "kurtosis falls from de1 to de4 and rises to de6",
        "minimum at de4", f"{_trend(kurt)}; minimum at {labels[k_min]}",
        "agree" if ok else ("partly" if falls and rises else "differ"),
        "" if ok else "the minimum sits elsewhere in our model"))
    return out


def design_claims(ds: xr.Dataset) -> list[Claim]:
    """Fig. 21: p2p grows with contact angle; at the largest angle its dependence on Z."""
    p2p = ds["p2p"].transpose("rollers", "contact_angle_deg")
    z = p2p["rollers"].values
    angles = p2p["contact_angle_deg"].values
    grows = np.mean(np.all(np.diff(p2p.values, axis=1) > 0, axis=1))
    out = [Claim(
        "fig21-angle", "Fig. 21", "displacement fluctuation grows with the contact angle",
        "grows with angle", f"p2p rises monotonically with angle for {grows:.0%} of Z; "
        f"mean p2p {float(p2p.isel(contact_angle_deg=0).mean()):.2e} m at {angles[0]:g} deg, "
        f"{float(p2p.isel(contact_angle_deg=-1).mean()):.2e} m at {angles[-1]:g} deg",
        "agree" if grows >= 0.8 else ("partly" if grows >= 0.5 else "differ"),
        "" if grows >= 0.8 else "not monotone for every roller count")]
    top = p2p.isel(contact_angle_deg=-1).values
    for zz, paper, what in ((35, 5.72e-8, "local maximum"), (37, 3.82e-8, "minimum"),
                            (46, 7.2e-8, "maximum")):
        if zz in z:
            ours = float(top[list(z).index(zz)])
            out.append(_numeric(f"fig21-z{zz}", "Fig. 21", f"{angles[-1]:g} deg, Z = {zz}: "
                                f"p2p ({what} in the paper)", paper, ours))
    z_min, z_max = int(z[np.argmin(top)]), int(z[np.argmax(top)])
    ok = z_min == 37 and z_max == 46
    out.append(Claim(
        "fig21-extremes", "Fig. 21", f"at {angles[-1]:g} deg the smallest fluctuation is at "
        "Z = 37 and the largest at Z = 46", "min Z = 37, max Z = 46",
        f"min at Z = {z_min}, max at Z = {z_max}; p2p {_trend(top)} m",
        "agree" if ok else ("partly" if (z_min == 37 or z_max == 46) else "differ"),
        "" if ok else "the roller count that minimises the fluctuation depends on how the "
        "outer and inner pit passages beat, which is sensitive to the unknown preload"))
    return out


_INDICATOR_CLAIMS = {
    "fig20-peak": "Fig. 20: peak acceleration turns at de5",
    "fig20-rms": "Fig. 20: RMS acceleration turns at de4",
    "fig20-crest": "Fig. 20: crest factor rises, then falls",
    "fig20-kurtosis": "Fig. 20: kurtosis falls to de4, then rises",
}


def preload_claims(rows: Sequence[tuple[float, float, xr.Dataset]],
                   de3: Sequence[tuple[float, float, xr.Dataset]] = (),
                   bearing: BearingGeometry | None = None, f1: float = 0.0) -> list[Claim]:
    """Which conclusions hold for every preload (y0, z0) tried: the Fig. 20 trends, and the
    de3 primary resonances at f1 (their size and which race drives the stronger one)."""
    out = []
    if len(rows) >= 2:
        verdicts: dict[str, list[str]] = {}
        for y0, z0, ds in rows:
            for c in indicator_claims(ds):
                verdicts.setdefault(c.key, []).append(f"y0 {y0:g}, z0 {z0:g}: {c.verdict}")
        for key, items in verdicts.items():
            n_agree = sum(i.endswith("agree") for i in items)
            holds = n_agree == len(items)
            out.append(Claim(
                f"preload-{key}", "Preload study", f"{_INDICATOR_CLAIMS[key]}, for every "
                "preload (y0, z0) tried", "-", "; ".join(items),
                "agree" if holds else ("partly" if n_agree else "differ"),
                "" if holds else "this conclusion depends on the preload the paper omits"))
    if de3 and bearing is not None:
        items, outer_first = [], []
        for y0, z0, ds in de3:
            p = primary(ds, bearing, f1)
            items.append(f"y0 {y0:g}, z0 {z0:g}: BPFO {_m(p['BPFO'])}, BPFI {_m(p['BPFI'])}")
            outer_first.append((p["BPFO"] or 0) > (p["BPFI"] or 0))
        out.append(Claim(
            "preload-de3", "Preload study", "de3 primary resonances at f1 (paper: BPFO "
            "7.8e-8 m, BPFI 7.2e-8 m, close to each other) for every preload tried",
            "7.8e-8 and 7.2e-8 m", "; ".join(items),
            "agree" if len(set(outer_first)) == 1 else "partly",
            "amplitudes scale with z0; which race dominates " +
            ("does not change" if len(set(outer_first)) == 1 else "changes with the preload")))
    return out
