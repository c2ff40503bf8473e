"""The paper's claims that the model reproduces, each with its tolerance and why.

Each test runs the fast backend on the few speeds the claim is about (the full waterfalls
are in ``millvib reproduce``) and measures with the report's own functions
(:mod:`millvib.reproduce.measures`, on a small waterfall built by
:func:`~millvib.reproduce.measures.spectra_over_speed`), reading the paper's values from the
report's table (:data:`~millvib.reproduce.paper_values.BY_KEY`), so the report and these
tests cannot disagree about how a claim is measured. Amplitudes are compared as orderings or
ratios, not with the paper's printed values: those scale with the preload z0, which the paper
does not give.
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest
import xarray as xr

from millvib import CompoundFault, Parameters, SolverSettings, simulate
from millvib.reproduce import measures as m
from millvib.reproduce.paper_values import BY_KEY
from millvib.simulate import natural_frequencies, run_many

FAST = SolverSettings(backend="fast")
#: Sweep-like settings: 0.3 s settling, 1 s steady window (1 Hz bins).
WINDOW = SolverSettings(backend="fast", duration_s=1.3, settle_s=0.3)
F1, F2, F3 = natural_frequencies(Parameters())
MODES = {"f1": F1, "f2": F2}
BEARING = Parameters().bearing
SLOPES = m.source_slopes(BEARING)


def _waterfall(preset: str, speeds: np.ndarray | list[float]) -> xr.Dataset:
    base = Parameters(fault=CompoundFault.preset(preset))
    points = run_many([base.with_speed(float(n)) for n in speeds], WINDOW, 1000.0)
    return m.spectra_over_speed(speeds, points)


@cache
def _near_crossings(preset: str, mode: str) -> xr.Dataset:
    """Speeds within 1.5 % of where BPFO and BPFI meet ``mode`` (a resonance peak of damping
    ratio ~2 % is about 3 % wide; :func:`measures.resonance` looks within 3 %)."""
    speeds = sorted(float(MODES[mode] / SLOPES[source] * r) for source in ("BPFO", "BPFI")
                    for r in (0.985, 1.0, 1.015))
    return _waterfall(preset, speeds)


def test_natural_frequencies_match_the_resonance_speeds() -> None:
    # The paper reads its speeds on a grid of a few r/min (about 0.5 %): f1 agrees within 1 %
    # (no caveat in the report) from 6x f_axis at 1225 r/min and from 5x at 1470 r/min;
    # our f2 is 1.5 % above 10x f_axis at 2295 r/min (agrees within 2 %).
    f1, f2 = BY_KEY["natural-f1"], BY_KEY["natural-f2"]
    assert F1 == pytest.approx(m.implied_frequency(6, 1225.0), rel=f1.limits[1])
    assert F1 == pytest.approx(m.implied_frequency(5, 1470.0), rel=f1.limits[1])
    assert F1 == pytest.approx(f1.value[0], rel=f1.limits[1])
    assert F2 == pytest.approx(m.implied_frequency(10, 2295.0), rel=f2.limits[0])


def test_fig5_largest_component_is_12_bpfo() -> None:
    result = simulate(Parameters(), FAST)
    assert m.largest_line(result).label.startswith(str(BY_KEY["fig5-largest"].at("line")))
    # Of the paper's order of magnitude: 1e-8 to 1e-7 m (factor 2 margin at the top).
    lo, hi = BY_KEY["fig5-order"].value
    assert lo <= m.peak_to_peak(result) <= hi


@pytest.mark.parametrize(("key", "speed"), [("fig06-superharmonic", 1225.0),
                                            ("fig07-superharmonic", 1470.0)])
def test_fig6_fig7_superharmonic_resonance_dominates(key: str, speed: float) -> None:
    params = Parameters(fault=CompoundFault.preset("in5")).with_speed(speed)
    top = m.largest_line(simulate(params, FAST))
    assert top.label.startswith(str(BY_KEY[key].at("line")))
    assert "near f1" in top.label


def test_fig6_resonance_stronger_than_fig7() -> None:
    base = Parameters(fault=CompoundFault.preset("in5"))
    a6 = m.largest_line(simulate(base.with_speed(1225.0), FAST)).amplitude
    a5 = m.largest_line(simulate(base.with_speed(1470.0), FAST)).amplitude
    assert a6 > a5


def test_primary_resonances_grow_with_the_inner_pit_area() -> None:
    # Figs. 8-11: b = 2 mm, S from 8.75 pi to 315 pi; the stronger of BPFO and BPFI, as in
    # the report.
    presets = str(BY_KEY["fig8-11-growth"].at("series")).split()
    for mode in ("f1", "f2"):
        series = [m.primary_resonance(_near_crossings(p, mode), BEARING, MODES[mode])
                  for p in presets]
        assert m.grows(series), (mode, series)


def test_primary_resonances_grow_with_compound_severity() -> None:
    # Figs. 14-19: the strongest primary resonance at f1 and at f2 grows from de1 to de6.
    presets = str(BY_KEY["fig14-19-growth"].at("series")).split()
    for mode in ("f1", "f2"):
        series = [m.primary_resonance(_near_crossings(p, mode), BEARING, MODES[mode])
                  for p in presets]
        assert m.grows(series), (mode, series)


def test_fig14_inner_line_drives_the_de1_resonance() -> None:
    ds = _near_crossings("de1", "f1")
    inner = m.primary_resonance(ds, BEARING, F1, "BPFI")
    outer = m.primary_resonance(ds, BEARING, F1, "BPFO")
    assert inner is not None and outer is not None
    assert inner > outer


@pytest.mark.parametrize("key", ["fig13-3x-largest", "fig19-3x-largest"])
def test_third_shaft_harmonic_largest_at_2300(key: str) -> None:
    row = BY_KEY[key]
    speed = float(row.at("speed_rpm"))
    h = m.harmonic_amplitudes(_waterfall(str(row.at("series")), [speed]), BEARING, speed)
    assert h[3] > h[1] and h[3] > h[2], h


def test_fig13_f2_superharmonics_at_the_crossings() -> None:
    # Local maxima of the response near f2 sit at the crossings k*f_axis = f2 for
    # k = 18, 15, 14, 11 (the paper's 1275, 1530, 1650, 2100 r/min, 1.4 % lower with its f2;
    # the 10x crossing is above the range): on a 10 r/min grid around each crossing, the
    # f2-band maximum peaks within 10 r/min (the report counts a hit within 25 r/min).
    row = BY_KEY["fig13-f2-superharmonics"]
    assert row.limits[0] >= 10.0
    for k in (18, 15, 14, 11):
        crossing = 60 * F2 / k
        speeds, band = m.band_maximum_over_speed(
            _waterfall("in6", np.round(crossing) + np.arange(-30.0, 31.0, 10.0)), F2)
        best = float(speeds[int(np.argmax(band))])
        assert abs(best - crossing) <= 10.0, (k, crossing, speeds, band)


def test_fig20_rms_turns_at_de4() -> None:
    base = Parameters().with_speed(100.0)
    points = run_many([base.with_fault(CompoundFault.preset(f"de{i}")) for i in range(1, 7)],
                      SolverSettings(backend="fast", duration_s=1.5, settle_s=0.3), 1000.0)
    rms = np.array([p.indicators.rms for p in points])
    at = int(str(BY_KEY["fig20-rms"].at("at"))[2:]) - 1  # "de4" -> index 3
    assert m.turning_point(rms) == at, rms
    assert m.grows(rms[: at + 1]) and int(np.argmax(rms)) == at, rms


def test_fig21_fluctuation_grows_with_contact_angle() -> None:
    base = Parameters().with_speed(100.0)
    settings = SolverSettings(backend="fast", duration_s=1.5, settle_s=0.3)
    for z in (35, 37, 46):
        points = [dataclasses.replace(base, bearing=dataclasses.replace(
            base.bearing, rollers=z, contact_angle_deg=a)) for a in (10.0, 12.0, 14.0)]
        p2p = [p.x2_p2p_m for p in run_many(points, settings, 1000.0)]
        assert m.grows(p2p), (z, p2p)


@pytest.mark.parametrize(("source", "mode"), [("BPFO", "f1"), ("BPFI", "f1"), ("BPFO", "f2"),
                                              ("BPFI", "f2")])
def test_de3_waterfall_primary_resonances(source: str, mode: str) -> None:
    # Fig. 16: along the line of BPFO or BPFI, the response peaks where it meets f1 or f2.
    # At 15 % off the crossing the line is several half-power bandwidths (2 zeta ~ 2-5 %)
    # away from the mode, so the crossing must stand out by a factor of 2 at least.
    assert BY_KEY[f"fig16-{source}-at-{mode}"].at("series") == "de3"
    speeds = MODES[mode] / SLOPES[source] * np.array([0.85, 1.0, 1.15])
    ds = _waterfall("de3", speeds)
    below, at, above = (m.line_amplitude(ds, float(n), float(n) * SLOPES[source])
                        for n in speeds)
    assert at > 2 * below and at > 2 * above, (below, at, above)
