"""Fast backend == reference backend: every severity (healthy, de1..de6), low and high speed,
several roller counts and contact angles, both formulations of eq. (20).

Compared through :func:`millvib.simulate.run_many` (the batched fast path) and
:func:`millvib.simulate.simulate` (the whole run): a2 indicators, x2 mean and peak-to-peak,
and the x2 spectrum (its largest peaks, and every bin against the largest) agree within
1e-9 relative. Observed differences are ~1e-13 (rounding: angle addition, the contact law
and the summation order differ; the pit tests are bit-identical, see test_kernel_parts).

Runs are short so the reference (about 0.3 ms per RK4 step) stays cheap; the inner pit starts
at 240 deg, inside the load zone, so its branch is exercised from t = 0.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from millvib.analysis import Indicators
from millvib.parameters import (
    PRESETS,
    BearingGeometry,
    CompoundFault,
    Formulation,
    Operation,
    Parameters,
    SolverSettings,
)
from millvib.simulate import PointResult, run_many, simulate

REL = 1e-9
SEVERITIES = ("healthy", "de1", "de2", "de3", "de4", "de5", "de6")
SPEEDS = (100.0, 2300.0)
FORMULATIONS: tuple[Formulation, ...] = ("paper", "consistent")
#: A horizontal preload for the healthy bearing: with y0 = 0 its net force vanishes by the
#: symmetry of Z equally spaced rollers and both backends return rounding noise (tested
#: separately below); with y0 it has a genuine static load and roller-pass ripple.
HEALTHY_Y0_MM = 0.01

assert set(SEVERITIES) <= set(PRESETS)


def settings(speed_rpm: float, backend: str) -> SolverSettings:
    duration = 0.04 if speed_rpm < 1000 else 0.006
    return SolverSettings(duration_s=duration, settle_s=duration / 4, backend=backend)


def point(severity: str, speed_rpm: float, formulation: Formulation, **bearing: Any
          ) -> Parameters:
    y0 = HEALTHY_Y0_MM if severity == "healthy" else 0.0
    return Parameters(
        fault=CompoundFault.preset(severity),
        bearing=BearingGeometry(**bearing),
        operation=Operation(speed_rpm=speed_rpm, preload_y0_mm=y0, inner_fault_start_deg=240.0),
        formulation=formulation,
    )


def assert_scalar(fast: float, ref: float, what: str) -> None:
    if math.isnan(ref):
        assert math.isnan(fast), what
    else:
        assert abs(fast - ref) <= REL * abs(ref), f"{what}: fast {fast!r}, reference {ref!r}"


def assert_indicators(fast: Indicators, ref: Indicators, what: str) -> None:
    for name in ("peak", "rms", "crest", "kurtosis"):
        assert_scalar(getattr(fast, name), getattr(ref, name), f"{what} {name}")


def largest_peaks(amplitude: np.ndarray, count: int = 10) -> np.ndarray:
    """Indices of the ``count`` largest local maxima of a spectrum (DC excluded)."""
    a = amplitude
    interior = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:])) + 1
    return interior[np.argsort(a[interior])[::-1][:count]]


def assert_spectrum(fast: np.ndarray, ref: np.ndarray, what: str) -> None:
    assert fast.shape == ref.shape, what
    top = float(np.max(ref))
    assert float(np.max(np.abs(fast - ref))) <= REL * top, f"{what}: spectrum"
    peaks = largest_peaks(ref)
    assert peaks.size > 0, what
    np.testing.assert_allclose(fast[peaks], ref[peaks], rtol=REL, atol=0.0,
                               err_msg=f"{what}: spectral peaks")


def assert_points(fast: PointResult, ref: PointResult, what: str) -> None:
    assert (fast.dt_s, fast.n_steps) == (ref.dt_s, ref.n_steps), what
    assert np.array_equal(fast.frequency_hz, ref.frequency_hz), what
    assert ref.x2_p2p_m > 0.0, f"{what}: the case has no signal to compare"
    assert_scalar(fast.x2_p2p_m, ref.x2_p2p_m, f"{what} x2 peak-to-peak")
    assert abs(fast.x2_mean_m - ref.x2_mean_m) <= REL * max(abs(ref.x2_mean_m), ref.x2_p2p_m), what
    assert_indicators(fast.indicators, ref.indicators, f"{what} a2")
    assert_spectrum(fast.amplitude, ref.amplitude, what)


@pytest.mark.parametrize("speed_rpm", SPEEDS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_every_severity(formulation: Formulation, speed_rpm: float) -> None:
    points = [point(s, speed_rpm, formulation) for s in SEVERITIES]
    ref = run_many(points, settings(speed_rpm, "reference"), max_frequency_hz=None)
    fast = run_many(points, settings(speed_rpm, "fast"), max_frequency_hz=None)
    for severity, f, r in zip(SEVERITIES, fast, ref, strict=True):
        assert_points(f, r, f"{severity} {formulation} {speed_rpm:g} r/min")


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_roller_counts_and_contact_angles(formulation: Formulation) -> None:
    """The design-sweep geometry (Fig. 21): Z = 34, 46 and alpha = 0, 10, 14 deg at 100 r/min,
    de1. With alpha = 0 the consistent formulation's bearing carries no load at all (delta =
    -gamma <= 0): x2 stays exactly 0 in both backends."""
    geometry = [(z, a) for z in (34, 46) for a in (0.0, 10.0, 14.0)]
    points = [point("de1", 100.0, formulation, rollers=z, contact_angle_deg=a)
              for z, a in geometry]
    ref = run_many(points, settings(100.0, "reference"))
    fast = run_many(points, settings(100.0, "fast"))
    for (z, a), f, r in zip(geometry, fast, ref, strict=True):
        what = f"Z = {z}, alpha = {a:g} deg, {formulation}"
        if formulation == "consistent" and a == 0.0:
            assert r.x2_p2p_m == 0.0 and f.x2_p2p_m == 0.0, what
            continue
        assert_points(f, r, what)


@pytest.mark.parametrize("speed_rpm", SPEEDS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_simulate_whole_run(formulation: Formulation, speed_rpm: float) -> None:
    params = point("de3", speed_rpm, formulation)
    ref = simulate(params, settings(speed_rpm, "reference"))
    fast = simulate(params, settings(speed_rpm, "fast"))
    what = f"de3 {formulation} {speed_rpm:g} r/min"
    assert fast.states.shape == ref.states.shape
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.all(np.abs(fast.states - ref.states) <= REL * scale), f"{what}: states"
    force_scale = float(np.max(np.abs(ref.bearing_force)))
    assert float(np.max(np.abs(fast.bearing_force - ref.bearing_force))) <= REL * force_scale
    assert_indicators(fast.indicators(), ref.indicators(), f"{what} a2")
    for key in ("mean_m", "p2p_m"):
        assert_scalar(fast.displacement()[key], ref.displacement()[key], f"{what} {key}")
    f_peaks, r_peaks = fast.peaks(), ref.peaks()
    assert [p.frequency_hz for p in f_peaks] == [p.frequency_hz for p in r_peaks], what
    for fp, rp in zip(f_peaks, r_peaks, strict=True):
        assert_scalar(fp.amplitude, rp.amplitude, f"{what} peak at {rp.frequency_hz:g} Hz")


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_healthy_without_preload_is_rounding_noise_in_both(formulation: Formulation) -> None:
    """The healthy bearing with y0 = 0 exerts no net force (sum_j sin(phi_j) terms cancel):
    both backends give x2 at the rounding level, far below any fault response (1e-8 m)."""
    params = dataclasses.replace(point("de1", 100.0, formulation),
                                 fault=CompoundFault.preset("healthy"))
    ref = simulate(params, settings(100.0, "reference"))
    fast = simulate(params, settings(100.0, "fast"))
    noise = 1e-18  # [m]
    assert float(np.max(np.abs(ref.state("x2")))) < noise
    assert float(np.max(np.abs(fast.state("x2")))) < noise
