"""The paper's claims as data: one row per claim of the reproduction report, in the paper's
order.

Each row says where the paper states the claim, the quantity in our words, the paper's value
(as the report shows it, and as numbers in ``unit``), how millvib's value is measured (the
name of a function of :mod:`millvib.reproduce.measures`, with the series, source, harmonic,
mode or speed it is measured at), the verdict rule (the name of a rule of
:mod:`millvib.reproduce.claims`, with its thresholds) and why: the reason the report gives
when the verdict is not "agree". The claims code iterates over :data:`PAPER_CLAIMS`;
``tests/paper`` reads its paper values and tolerances from the same rows.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Why amplitude claims can at best agree in order of magnitude.
PRELOAD_REASON = ("absolute amplitudes depend on values the paper does not give (the "
                  "preloads y0, z0 and the pit semi-axes); see the preload study")


@dataclass(frozen=True)
class PaperValue:
    """One claim of the paper. ``statement`` may name ``{placeholders}`` the measurement
    fills (a speed, an angle)."""

    key: str  #: the report's identifier of the claim
    figure: str  #: where the paper states it
    statement: str  #: the claim in our words
    measure: str  #: the measurement: a function of :mod:`millvib.reproduce.measures`
    rule: str  #: the verdict rule: a key of :data:`millvib.reproduce.claims.RULES`
    value: tuple[float, ...] = ()  #: the paper's number(s), in ``unit``
    unit: str = ""
    paper: str = ""  #: the paper's value or finding as shown; empty: ``value`` in ``unit``
    on: tuple[tuple[str, str | float], ...] = ()  #: where it is measured (series, mode, ...)
    limits: tuple[float, ...] = ()  #: thresholds of the rule
    why: str = PRELOAD_REASON  #: reason shown when the verdict is not "agree"
    note: str = ""  #: caveat shown when the verdict is "agree" (where a rule shows one)

    def at(self, name: str) -> str | float:
        """The value of one ``on`` entry (KeyError naming it if the row has none)."""
        for key, value in self.on:
            if key == name:
                return value
        raise KeyError(f"claim {self.key!r} has no {name!r} in its 'on' entries")


def _amplitude(key: str, figure: str, statement: str, value: float, measure: str,
               **on: str | float) -> PaperValue:
    """A printed amplitude [m], judged by ratio (agree within 25 %, partly within 2x)."""
    return PaperValue(key, figure, statement, measure, "ratio", (value,), "m",
                      on=tuple(on.items()))


def _harmonics_at_2300(key: str, figure: str, series: str, values: tuple[float, float, float]
                       ) -> tuple[PaperValue, ...]:
    """1x, 2x, 3x f_axis at 2300 r/min (printed amplitudes), then 3x the largest."""
    rows = tuple(_amplitude(f"{key}-{k}x-2300", figure, f"{k}x f_axis amplitude at 2300 r/min",
                            values[k - 1], "harmonic_amplitudes", series=series, harmonic=k,
                            speed_rpm=2300.0) for k in (1, 2, 3))
    return (*rows, PaperValue(
        f"{key}-3x-largest", figure, "at 2300 r/min the 3x f_axis amplitude is the largest of "
        "1x, 2x, 3x", "harmonic_amplitudes", "third_largest", paper="3x largest",
        on=(("series", series), ("speed_rpm", 2300.0)), why="3x is not the largest"))


_INDICATORS = (
    PaperValue("fig20-peak", "Fig. 20", "peak acceleration against severity turns at de5",
               "turning_point", "turning_point", unit="m/s^2", paper="turning point at de5",
               on=(("indicator", "peak"), ("at", "de5")),
               why="the turning point depends on the unknown preload and pit shape"),
    PaperValue("fig20-rms", "Fig. 20", "rms acceleration against severity turns at de4",
               "turning_point", "turning_point", unit="m/s^2", paper="turning point at de4",
               on=(("indicator", "rms"), ("at", "de4")),
               why="the turning point depends on the unknown preload and pit shape"),
    PaperValue("fig20-crest", "Fig. 20", "crest factor rises, then falls slowly",
               "interior_maximum", "interior_maximum", paper="rise then fall",
               on=(("indicator", "crest"),),
               why="the largest crest factor is at an end of the series in our model, not in "
               "its interior"),
    PaperValue("fig20-kurtosis", "Fig. 20", "kurtosis falls from de1 to de4 and rises to de6",
               "interior_minimum", "minimum_at", paper="minimum at de4",
               on=(("indicator", "kurtosis"), ("at", "de4")),
               why="the minimum sits elsewhere in our model"),
)

_PRELOAD_STATEMENTS = {
    "fig20-peak": "Fig. 20: peak acceleration turns at de5",
    "fig20-rms": "Fig. 20: RMS acceleration turns at de4",
    "fig20-crest": "Fig. 20: crest factor rises, then falls",
    "fig20-kurtosis": "Fig. 20: kurtosis falls to de4, then rises",
}

PAPER_CLAIMS: tuple[PaperValue, ...] = (
    # Sec. 4: the natural frequencies implied by the resonance speeds. 6x f_axis at 1225 r/min
    # (and 5x at 1470: 122.5 Hz) and 10x f_axis at 2295 r/min; the paper reads its speeds on
    # a grid of a few r/min (about 0.5 %). Agree within 2 %; the reason shows beyond 1 %.
    PaperValue("natural-f1", "Sec. 4", "natural frequency f1 implied by the resonance speeds "
               "vs the modal analysis of Table 1", "implied_frequency", "relative",
               (6 * 1225 / 60,), "Hz", on=(("mode", "f1"), ("harmonic", 6),
                                            ("speed_rpm", 1225.0)), limits=(0.02, 0.01),
               why="the paper's speeds are read on its speed grid; our resonance speeds for f2"
               " lie 1.4 % higher"),
    PaperValue("natural-f2", "Sec. 4", "natural frequency f2 implied by the resonance speeds "
               "vs the modal analysis of Table 1", "implied_frequency", "relative",
               (10 * 2295 / 60,), "Hz", on=(("mode", "f2"), ("harmonic", 10),
                                             ("speed_rpm", 2295.0)), limits=(0.02, 0.01),
               why="the paper's speeds are read on its speed grid; our resonance speeds for f2"
               " lie 1.4 % higher"),
    PaperValue("fig2-release", "Fig. 2", "release over the outer pit peaks at lambda_max (eq. "
               "14) at the pit centre, rising gradually from the edges, unlike the sine "
               "idealisation", "release_shape", "release_shape", unit="um",
               paper="peak at the centre; eq. (15) differs from the sine",
               on=(("width_mm", 2.0), ("speed_rpm", 3.0)),
               # gradual: the first step is under 1 % of the peak; unlike the sine: RMS
               # difference over 5 % of the peak.
               limits=(0.01, 0.05), why="the release does not have the paper's shape",
               note="the paper's Adams curve is not available, so only eq. (15) and the sine "
               "are compared"),
    PaperValue("fig5-largest", "Fig. 5", "de1 at 100 r/min: the largest displacement component "
               "is 12 x BPFO", "largest_line", "largest_line", paper="12 fo",
               on=(("run", "fig05"), ("line", "12*BPFO")), why="a different line dominates"),
    # The paper's order of magnitude with a factor 2 margin at the top.
    PaperValue("fig5-order", "Fig. 5", "de1 at 100 r/min: displacement of order 1e-8 to 1e-7 m",
               "peak_to_peak", "within", (1e-8, 2e-7), "m", paper="1e-8 to 1e-7 m",
               on=(("run", "fig05"),)),
    PaperValue("fig06-superharmonic", "Fig. 6", "S = 560 pi mm^2 at {speed_rpm:g} r/min: the "
               "largest component is 6 x f_axis, which meets f1", "largest_line",
               "largest_line", paper="6 f_axis", on=(("run", "fig06"), ("line", "6*f_axis")),
               why="another line dominates"),
    PaperValue("fig07-superharmonic", "Fig. 7", "S = 560 pi mm^2 at {speed_rpm:g} r/min: the "
               "largest component is 5 x f_axis, which meets f1", "largest_line",
               "largest_line", paper="5 f_axis", on=(("run", "fig07"), ("line", "5*f_axis")),
               why="another line dominates"),
    PaperValue("fig6-vs-fig7", "Figs. 6-7", "the 6x resonance at 1225 r/min is stronger than "
               "the 5x at 1470 r/min", "largest_line", "stronger", paper="6x stronger",
               on=(("run", "fig06"), ("than", "fig07")), why="the 5x response is the larger"),
    PaperValue("fig8-11-growth", "Figs. 8-11", "primary resonances at f1 and f2 grow with the "
               "inner pit area (b = 2 mm, S = 8.75 pi .. 315 pi)", "primary_resonance",
               "growth", paper="growing", on=(("series", "in1 in2 in3 in4"),),
               why="not monotone in our model"),
    _amplitude("fig11-f1", "Fig. 11", "S = 315 pi: primary resonance at f1", 9.2e-8,
               "primary_resonance", series="in4", mode="f1"),
    _amplitude("fig11-f2", "Fig. 11", "S = 315 pi: primary resonance at f2", 7.1e-8,
               "primary_resonance", series="in4", mode="f2"),
    # "Comparable": the stronger super-harmonic within a factor 1.5 of the primary resonance
    # agrees, within a factor 3 partly.
    PaperValue("fig12-superharmonic", "Fig. 12", "S = 560 pi: super-harmonic resonances at 1225"
               " and 1470 r/min (6x, 5x f_axis at f1) as strong as the primary resonance",
               "resonance", "comparable", paper="1225 and 1470 r/min, comparable to primary",
               on=(("series", "in5"),), limits=(1 / 1.5, 1 / 3),
               why="the super-harmonics are weaker than the primary resonance"),
    _amplitude("fig13-primary", "Fig. 13", "S = 875 pi: primary resonance reduced to about "
               "3e-8 m", 3e-8, "primary_resonance", series="in6", mode="f1"),
    # A crossing k f_axis = f2 (k = 18, 15, 14, 11, 10) is found when a local maximum of the
    # f2 band lies within 25 r/min of it; 4 of 5 agree, 2 partly.
    PaperValue("fig13-f2-superharmonics", "Fig. 13", "S = 875 pi: f2 super-harmonic resonances "
               "near 1275, 1530, 1650, 2100, 2295 r/min (18x, 15x, 14x, 11x, 10x f_axis)",
               "band_maximum_over_speed", "crossings_found",
               (1275.0, 1530.0, 1650.0, 2100.0, 2295.0), "r/min",
               paper="1275, 1530, 1650, 2100, 2295 r/min",
               on=(("series", "in6"), ("mode", "f2"), ("harmonics", "18 15 14 11 10"),
                   ("peaks", 8)), limits=(25.0, 4, 2),
               why="our f2 is 1.4 % above the paper's, so each crossing moves up by 1.4 %; the "
               "10x crossing falls at 2329 r/min, outside the range"),
    # Growth from the lowest to the top speed: clear (>= 25 %) for every harmonic to agree.
    PaperValue("fig13-harmonic-growth", "Fig. 13", "S = 875 pi: 1x, 2x and 3x f_axis grow "
               "with speed", "harmonic_amplitudes", "harmonic_growth",
               paper="growing with speed",
               on=(("series", "in6"), ("speeds_rpm", "500 1000 1500 2000 2300")),
               limits=(1.25, 1.0),
               why="in our model the lower shaft harmonics stay nearly constant with speed; we "
               "have not found what in the paper's model makes them grow"),
    *_harmonics_at_2300("fig13", "Fig. 13", "in6", (4.3e-8, 4.0e-8, 8.7e-8)),
    _amplitude("fig13-6x", "Fig. 13", "S = 875 pi: f1 amplitude of the 6x super-harmonic at "
               "1225 r/min", 1.2e-7, "resonance", series="in6", source="f_axis", harmonic=6,
               mode="f1"),
    _amplitude("fig13-5x", "Fig. 13", "S = 875 pi: f1 amplitude of the 5x super-harmonic at "
               "1470 r/min", 9.5e-8, "resonance", series="in6", source="f_axis", harmonic=5,
               mode="f1"),
    # The paper prints two values for the same resonance; the closer one is judged.
    PaperValue("fig14-f1", "Fig. 14", "de1: primary resonance at f1 (the paper prints both "
               "8.3e-9 m and, later, 8.2e-8 m)", "primary_resonance", "either",
               (8.3e-9, 8.2e-8), "m", paper="8.3e-9 m or 8.2e-8 m",
               on=(("series", "de1"), ("mode", "f1"))),
    _amplitude("fig14-f2", "Fig. 14", "de1: primary resonance at f2", 4.5e-9,
               "primary_resonance", series="de1", mode="f2"),
    PaperValue("fig14-inner", "Fig. 14", "de1: the inner-race line (BPFI) drives the stronger "
               "primary resonance", "primary_resonance", "inner_stronger",
               paper="BPFI stronger", on=(("series", "de1"), ("mode", "f1")),
               why="in our model the outer pit already dominates at de1"),
    *(_amplitude(f"fig16-{source}-at-{mode}", "Fig. 16", f"de3: primary resonance of {source} "
                 f"at {mode}", value, "primary_resonance", series="de3", source=source,
                 mode=mode)
      for source, mode, value in (("BPFO", "f1", 7.8e-8), ("BPFO", "f2", 5.7e-8),
                                  ("BPFI", "f1", 7.2e-8), ("BPFI", "f2", 4.8e-8))),
    PaperValue("fig15-18-trends", "Figs. 15-18", "from de2 to de5 the BPFI primary resonance at "
               "f1 falls and the BPFO one rises", "primary_resonance", "inner_falls_outer_rises",
               paper="BPFI falls, BPFO rises",
               on=(("series", "de2 de3 de4 de5"), ("mode", "f1")),
               why="in our model the BPFI resonance does not fall with severity: the inner pit "
               "grows too and the paper's mechanism for a fall is not in eqs. (1)-(25)"),
    _amplitude("fig19-f1", "Fig. 19", "de6: BPFO primary resonance at f1", 2.2e-7,
               "primary_resonance", series="de6", source="BPFO", mode="f1"),
    _amplitude("fig19-f2", "Fig. 19", "de6: BPFO primary resonance at f2", 1.6e-7,
               "primary_resonance", series="de6", source="BPFO", mode="f2"),
    _amplitude("fig19-6x", "Fig. 19", "de6: 6x f_axis super-harmonic at 1225 r/min", 1.3e-7,
               "resonance", series="de6", source="f_axis", harmonic=6, mode="f1"),
    _amplitude("fig19-5x", "Fig. 19", "de6: 5x f_axis super-harmonic at 1470 r/min", 9.9e-8,
               "resonance", series="de6", source="f_axis", harmonic=5, mode="f1"),
    *_harmonics_at_2300("fig19", "Fig. 19", "de6", (5.1e-8, 4.7e-8, 8.6e-8)),
    PaperValue("fig14-19-growth", "Figs. 14-19", "primary resonance amplitudes grow from de1 to "
               "de6: f1 8.2e-8 -> 2.2e-7 m, f2 4.2e-9 -> 1.6e-7 m", "primary_resonance",
               "growth", paper="growing", on=(("series", "de1 de2 de3 de4 de5 de6"),),
               why="not monotone in our model"),
    PaperValue("conclusion-2", "Conclusion (2)", "from de3 on (b >= 3 mm, S >= 140 pi) the "
               "outer-race primary resonance (BPFO at f1) is stronger than the inner-race one",
               "primary_resonance", "outer_stronger", paper="BPFO resonance strongest",
               on=(("series", "de3 de4 de5 de6"), ("mode", "f1")),
               why="BPFI is still the stronger at {series}"),
    PaperValue("conclusion-1", "Conclusion (1)", "from 2000 r/min the 3x f_axis amplitude "
               "exceeds 1x and 2x", "harmonic_amplitudes", "third_largest_in_both",
               paper="3x largest from 2000 r/min",
               on=(("series", "de6 in6"), ("labels", "de6|S = 875 pi"),
                   ("speed_rpm", 2000.0)),
               why="in our model 3x overtakes 1x and 2x only closer to 2300 r/min"),
    *_INDICATORS,
    # Monotone growth with the angle for at least 80 % of the roller counts agrees, 50 %
    # partly.
    PaperValue("fig21-angle", "Fig. 21", "displacement fluctuation grows with the contact "
               "angle", "monotone_fraction", "grows_with_angle", paper="grows with angle",
               limits=(0.8, 0.5), why="not monotone for every roller count"),
    *(_amplitude(f"fig21-z{z}", "Fig. 21", f"{{angle_deg:g}} deg, Z = {z}: p2p ({what} in the "
                 "paper)", value, "design_p2p", rollers=z)
      for z, value, what in ((35, 5.72e-8, "local maximum"), (37, 3.82e-8, "minimum"),
                             (46, 7.2e-8, "maximum"))),
    PaperValue("fig21-extremes", "Fig. 21", "at {angle_deg:g} deg the smallest fluctuation is "
               "at Z = 37 and the largest at Z = 46", "design_p2p", "extremes",
               (37.0, 46.0), paper="min Z = 37, max Z = 46",
               why="the roller count that minimises the fluctuation depends on how the outer "
               "and inner pit passages beat, which is sensitive to the unknown preload"),
    *(PaperValue(f"preload-{row.key}", "Preload study", f"{_PRELOAD_STATEMENTS[row.key]}, for "
                 "every preload (y0, z0) tried", row.measure, "every_preload", paper="-",
                 on=(("claim", row.key),),
                 why="this conclusion depends on the preload the paper omits")
      for row in _INDICATORS),
    PaperValue("preload-de3", "Preload study", "de3 primary resonances at f1 (paper: BPFO "
               "7.8e-8 m, BPFI 7.2e-8 m, close to each other) for every preload tried",
               "primary_resonance", "same_race_dominates", (7.8e-8, 7.2e-8), "m",
               paper="7.8e-8 and 7.2e-8 m", on=(("mode", "f1"),),
               why="amplitudes scale with z0; which race dominates {changes}"),
)

#: The rows by key.
BY_KEY: dict[str, PaperValue] = {row.key: row for row in PAPER_CLAIMS}
