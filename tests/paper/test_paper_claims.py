"""The paper's claims that the model reproduces, each with its tolerance and why.

Each test runs the fast backend on the few speeds the claim is about (the full waterfalls
are in ``millvib reproduce``). Amplitudes are compared as orderings or ratios, not with the
paper's printed values: those scale with the preload z0, which the paper does not give.
"""

from __future__ import annotations

import numpy as np
import pytest

from millvib import CompoundFault, Parameters, SolverSettings, simulate
from millvib.bearing.kinematics import characteristic_frequencies
from millvib.simulate import natural_frequencies, run_many

FAST = SolverSettings(backend="fast")
#: Sweep-like settings: 0.3 s settling, 1 s steady window (1 Hz bins).
WINDOW = SolverSettings(backend="fast", duration_s=1.3, settle_s=0.3)
F1, F2, F3 = natural_frequencies(Parameters())


def _line(point, frequency_hz: float) -> float:
    """Amplitude of the bin nearest a line (largest of it and its neighbours) [m]."""
    i = int(np.argmin(np.abs(point.frequency_hz - frequency_hz)))
    return float(point.amplitude[max(i - 1, 0): i + 2].max())


def test_natural_frequencies_match_the_resonance_speeds() -> None:
    # 6x f_axis at 1225 r/min and 5x at 1470 r/min both give 122.5 Hz: f1 within 1 %
    # (the paper reads its speeds on a grid of a few r/min, about 0.5 %).
    assert F1 == pytest.approx(6 * 1225 / 60, rel=0.01)
    assert F1 == pytest.approx(5 * 1470 / 60, rel=0.01)
    # 10x f_axis at 2295 r/min gives 382.5 Hz; our f2 is 1.5 % higher (within 2 %).
    assert F2 == pytest.approx(10 * 2295 / 60, rel=0.02)


def test_fig5_largest_component_is_12_bpfo() -> None:
    result = simulate(Parameters(), FAST)
    top = result.peaks(1)[0]
    assert top.label.startswith("12*BPFO")
    # Of the paper's order of magnitude: 1e-8 to 1e-7 m (factor 2 margin at the top).
    assert 1e-8 <= result.displacement()["p2p_m"] <= 2e-7


@pytest.mark.parametrize(("speed", "k"), [(1225.0, 6), (1470.0, 5)])
def test_fig6_fig7_superharmonic_resonance_dominates(speed: float, k: int) -> None:
    params = Parameters(fault=CompoundFault.preset("in5")).with_speed(speed)
    top = simulate(params, FAST).peaks(1)[0]
    assert top.label.startswith(f"{k}*f_axis")
    assert "near f1" in top.label


def test_fig6_resonance_stronger_than_fig7() -> None:
    base = Parameters(fault=CompoundFault.preset("in5"))
    a6 = simulate(base.with_speed(1225.0), FAST).peaks(1)[0].amplitude
    a5 = simulate(base.with_speed(1470.0), FAST).peaks(1)[0].amplitude
    assert a6 > a5


def _primary(preset: str, source: str, mode_hz: float) -> float:
    """Largest amplitude of the 1x ``source`` line over speeds within 3 % of its crossing
    of ``mode_hz`` (a resonance peak of damping ratio ~2 % is about that wide)."""
    base = Parameters(fault=CompoundFault.preset(preset))
    per_rpm = getattr(characteristic_frequencies(base.bearing, 1.0), source.lower())
    crossing = mode_hz / per_rpm
    speeds = crossing * np.array([0.985, 1.0, 1.015])
    points = run_many([base.with_speed(float(n)) for n in speeds], WINDOW, 1000.0)
    return max(_line(p, n * per_rpm) for p, n in zip(points, speeds, strict=True))


def test_primary_resonances_grow_with_the_inner_pit_area() -> None:
    # Figs. 8-11: b = 2 mm, S from 8.75 pi to 315 pi.
    for mode in (F1, F2):
        series = [_primary(f"in{i}", "BPFI", mode) for i in (1, 2, 3, 4)]
        assert np.all(np.diff(series) > 0), series


def test_primary_resonances_grow_with_compound_severity() -> None:
    # Figs. 14-19: the strongest primary resonance at f1 and at f2 grows from de1 to de6.
    for mode in (F1, F2):
        series = [max(_primary(f"de{i}", "BPFO", mode), _primary(f"de{i}", "BPFI", mode))
                  for i in range(1, 7)]
        assert np.all(np.diff(series) > 0), series


def test_fig14_inner_line_drives_the_de1_resonance() -> None:
    assert _primary("de1", "BPFI", F1) > _primary("de1", "BPFO", F1)


@pytest.mark.parametrize("preset", ["in6", "de6"])
def test_third_shaft_harmonic_largest_at_2300(preset: str) -> None:
    base = Parameters(fault=CompoundFault.preset(preset)).with_speed(2300.0)
    (point,) = run_many([base], WINDOW, 1000.0)
    f_axis = 2300.0 / 60
    a1, a2, a3 = (_line(point, k * f_axis) for k in (1, 2, 3))
    assert a3 > a1 and a3 > a2


def test_fig13_f2_superharmonics_at_the_crossings() -> None:
    # Local maxima of the response near f2 sit at the crossings k*f_axis = f2 for
    # k = 18, 15, 14, 11 (the paper's 1275, 1530, 1650, 2100 r/min, 1.4 % lower with its f2):
    # on a 10 r/min grid around each crossing, the f2-band maximum peaks within 10 r/min.
    base = Parameters(fault=CompoundFault.preset("in6"))
    for k in (18, 15, 14, 11):
        crossing = 60 * F2 / k
        speeds = np.round(crossing) + np.arange(-30.0, 31.0, 10.0)
        points = run_many([base.with_speed(float(n)) for n in speeds], WINDOW, 1000.0)
        band = [float(p.amplitude[(p.frequency_hz > 0.97 * F2)
                                  & (p.frequency_hz < 1.03 * F2)].max()) for p in points]
        best = float(speeds[int(np.argmax(band))])
        assert abs(best - crossing) <= 10.0, (k, crossing, speeds, band)


def _indicator_series() -> dict[str, np.ndarray]:
    base = Parameters().with_speed(100.0)
    points = run_many([base.with_fault(CompoundFault.preset(f"de{i}")) for i in range(1, 7)],
                      SolverSettings(backend="fast", duration_s=1.5, settle_s=0.3), 1000.0)
    return {name: np.array([getattr(p.indicators, name) for p in points])
            for name in ("peak", "rms", "crest", "kurtosis")}


def test_fig20_rms_turns_at_de4() -> None:
    rms = _indicator_series()["rms"]
    assert int(np.argmax(rms)) == 3  # de4: rises to it, falls after it
    assert np.all(np.diff(rms[:4]) > 0)


def test_fig21_fluctuation_grows_with_contact_angle() -> None:
    base = Parameters().with_speed(100.0)
    import dataclasses

    settings = SolverSettings(backend="fast", duration_s=1.5, settle_s=0.3)
    for z in (35, 37, 46):
        points = [dataclasses.replace(base, bearing=dataclasses.replace(
            base.bearing, rollers=z, contact_angle_deg=a)) for a in (10.0, 12.0, 14.0)]
        p2p = [p.p2p for p in run_many(points, settings, 1000.0)]
        assert np.all(np.diff(p2p) > 0), (z, p2p)


@pytest.mark.parametrize(("source", "mode"), [("BPFO", "f1"), ("BPFI", "f1"), ("BPFO", "f2"),
                                              ("BPFI", "f2")])
def test_de3_waterfall_primary_resonances(source: str, mode: str) -> None:
    # Fig. 16: along the line of BPFO or BPFI, the response peaks where it meets f1 or f2.
    # At 15 % off the crossing the line is several half-power bandwidths (2 zeta ~ 2-5 %)
    # away from the mode, so the crossing must stand out by a factor of 2 at least.
    base = Parameters(fault=CompoundFault.preset("de3"))
    per_rpm = getattr(characteristic_frequencies(base.bearing, 1.0), source.lower())
    crossing = {"f1": F1, "f2": F2}[mode] / per_rpm
    speeds = crossing * np.array([0.85, 1.0, 1.15])
    points = run_many([base.with_speed(float(n)) for n in speeds], WINDOW, 1000.0)
    below, at, above = (_line(p, n * per_rpm) for p, n in zip(points, speeds, strict=True))
    assert at > 2 * below and at > 2 * above, (below, at, above)
