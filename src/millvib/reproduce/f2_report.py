"""The f2 study's section of the reproduction report: the table of every variant and what it
finds, in words from its numbers (:mod:`millvib.reproduce.f2_study` measures them)."""

from __future__ import annotations

import math
import re

from millvib.mill.structure import modal_analysis
from millvib.parameters import Parameters
from millvib.reproduce.f2_study import (
    COMBINED_Z0_MM,
    FACTORS,
    RATIOS,
    ROWS,
    SCALINGS,
    F2Study,
    StudyRow,
    paper_ratio,
    rk4_damping_ratio,
)
from millvib.reproduce.report import Section, Table

# --------------------------------------------------------------------------- report


def _num(x: float, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}g}"


def _count(a: int | None, n: int | None) -> str:
    return "not run" if a is None or n is None else f"{a} of {n}"


def f2_section(study: F2Study, base: Parameters | None = None) -> Section:
    """The report's section: the table of every variant and what it finds."""
    base = Parameters() if base is None else base
    paper = [paper_ratio(num, den) for _, num, den in RATIOS]
    d = study.rows[0]
    intro = (
        "The f2 question: the paper prints the f2 primary resonance below the f1 one (f2/f1 "
        + ", ".join(f"{fig} {p:.2f}" for (fig, _, _), p in zip(RATIOS, paper, strict=True))
        + "); the model gives about three times that, and no preload changes it (a preload "
        "scales both alike). The study changes one input the paper states or implies at a "
        "time, within what its text allows (each damping, stiffness and mass of Table 1 "
        f"x{' and x'.join(f'{f:g}' for f in FACTORS)}; the contact coefficient of eq. (9) "
        f"likewise; {', '.join(str(r) for r in ROWS)} roller rows for the printed 8 of eq. "
        "(21); a fixed RK4 step, the paper naming none; the coarsest step also together with "
        f"the calibration's z0 = {COMBINED_Z0_MM:g} mm), and reads what the waterfalls plot "
        "in other ways (x2 relative to x1 or x3; a line's peak-to-peak, RMS or two-sided "
        "amplitude). Each variant is run and measured as a calibration candidate "
        f"({study.profile} profile: the series in4, in6, de1, de3, de6 at the crossings "
        "with the variant's own natural frequencies, the de1 design at Z = 35, 37, 46) and "
        f"judged by the claims' rules on those runs ({d.judged} claims: the 24 printed "
        "amplitudes and the qualitative claims of Figs. 13, 14, 19 they carry); a variant "
        "whose Fig. 11 ratio agrees with the paper's within 25 %, and each uniform scaling, "
        "is also reproduced in full and all the report's claims judged on it. Wall time "
        f"{study.wall_s:.0f} s. No default is changed.")
    if math.isfinite(study.table_ratio):
        intro += (f" At the defaults the claims table above gives a Fig. 11 ratio of "
                  f"{study.table_ratio:.2f} (its waterfall grid), the study's runs "
                  f"{d.ratios[0]:.2f}.")
    header = ("change", "f1, f2 [Hz]",
              *(f"{fig} f2/f1 (paper {p:.2f})" for (fig, _, _), p in zip(RATIOS, paper,
                                                                        strict=True)),
              "misfit", f"agree of {d.judged} (calibration runs)", "agree of all claims")
    rows = tuple(
        (r.name + (f" ({r.note})" if r.note else ""), f"{_num(r.f1_hz, 4)}, {_num(r.f2_hz, 4)}",
         *(_num(q) for q in r.ratios), _num(r.misfit), f"{r.agree} of {r.judged}",
         _count(r.full_agree, r.full_claims)) for r in study.rows)
    return Section("f2 study", (intro, Table(header, rows), findings(study, base)))


def findings(study: F2Study, base: Parameters | None = None) -> str:
    """What the table shows, in words from its numbers."""
    base = Parameters() if base is None else base
    d, rest = study.rows[0], study.rows[1:]
    p11 = paper_ratio(*RATIOS[0][1:])
    hits = [r for r in rest if r.within(0) and r.group != "combined"]
    finite = [r for r in rest if math.isfinite(r.ratios[0]) and r.group != "combined"]
    if not hits:
        best = min(finite, key=lambda r: abs(math.log(r.ratios[0] / p11)), default=None)
        text = ("No single change or reading brings the Fig. 11 ratio within 25 % of the "
                "paper's" + (f"; the nearest is {best.name} ({best.ratios[0]:.2f})."
                             if best is not None else "."))
    else:
        parts = []
        for r in sorted(hits, key=lambda r: abs(math.log(r.ratios[0] / p11))):
            both = " and ".join(f"{fig} {q:.2f}" for (fig, _, _), q in
                                zip(RATIOS, r.ratios, strict=True))
            parts.append(f"{r.name} ({both}; {r.agree} of {r.judged} claims on the "
                         f"calibration runs, {_count(r.full_agree, r.full_claims)} of the "
                         "report's claims agree" + _changes(r) + ")")
        text = ("Single changes that bring the Fig. 11 ratio within 25 % of the paper's: "
                + "; ".join(parts) + f". At the defaults {d.agree} of {d.judged} and "
                f"{_count(d.full_agree, d.full_claims)} agree.")
        steps = [r for r in hits if r.group == "time step"]
        if steps:
            text += " " + _rk4_note(base, steps[0].name)
    for r in (r for r in rest if r.group == "combined"):
        text += (f" Together, {r.name} (the amplitude scale the calibration fits) gives "
                 + " and ".join(f"{fig} {q:.2f}" for (fig, _, _), q in
                                zip(RATIOS, r.ratios, strict=True))
                 + f", a misfit of {r.misfit:.2f} (defaults {d.misfit:.2f}), {r.agree} of "
                 f"{r.judged} claims on the calibration runs and "
                 f"{_count(r.full_agree, r.full_claims)} of the report's" + _changes(r) + ".")
    scalings = [r for r in rest if r.group == "reading" and r.name in dict(SCALINGS)]
    if scalings:
        text += (" A uniform scaling of the spectrum leaves every ratio where it is and "
                 "changes only how many amplitudes agree ("
                 + ", ".join(f"{r.name}: {_count(r.full_agree, r.full_claims)}"
                             for r in scalings) + ").")
    return text


def _changes(r: StudyRow) -> str:
    if r.full_agree is None:
        return ""
    if not r.gained and not r.lost:
        return ", the same claims as at the defaults"
    return "".join(f"; {what} {', '.join(keys)}" for what, keys in
                   (("newly agree:", r.gained), ("no longer agree:", r.lost)) if keys)


def _rk4_note(base: Parameters, name: str) -> str:
    m = re.search(r"([0-9.]+) ms", name)
    if m is None:
        return ""
    dt = float(m.group(1)) * 1e-3
    modes = modal_analysis(base.mill)
    w1, w2 = (2 * math.pi * f for f in modes.natural_frequencies_hz[:2])
    z1, z2 = modes.damping_ratios[:2]
    return (f"This is numerical, not physical: a fixed classical RK4 step damps a mode by "
            f"-ln|R(i w dt)| / (w dt); at {dt * 1e3:g} ms it adds a damping ratio of "
            f"{rk4_damping_ratio(w2 * dt):.3f} to mode 2 (w2 dt = {w2 * dt:.2f}; its own "
            f"{z2:.4f}) and {rk4_damping_ratio(w1 * dt):.1e} to mode 1 ({z1:.4f}), so the f2 "
            "resonance falls by about the factor of three the paper's ratios ask for, and the "
            "f1 one stays. The paper gives no step; such a step would explain its f2 "
            "amplitudes, but nothing in it says it used one, so the defaults stay.")
