"""Raceway faults: outer-pit release (eqs. 13-19) and inner-pit contact length (eqs. 2-8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.bearing import faults

TWO_PI = 2 * math.pi
R0 = 845.0 / 2  # outer raceway radius r0 [mm], Table 2
D0 = 845.0
DB = 49.8
LE = 53.64
CENTRE = 1.5 * math.pi

#: Hand formulas and code evaluate the same few operations in double precision.
RTOL = 1e-12


# --- outer pit -------------------------------------------------------------------------

def test_max_release_eq14_by_hand():
    # b = 1 mm, Db = 49.8 mm: 24.9 - sqrt(24.9^2 - 0.5^2) = 24.9 - sqrt(619.76) = 0.0050206.
    hand = 24.9 - math.sqrt(24.9**2 - 0.25)
    assert hand == pytest.approx(0.0050206, abs=5e-8)
    assert faults.max_outer_release(1.0, DB) == pytest.approx(hand, rel=RTOL)


def test_outer_angular_width_eq13():
    assert faults.outer_fault_angular_width(1.0, R0) == pytest.approx(
        2 * math.asin(1.0 / R0), rel=RTOL
    )
    # Small pit: 2 asin(b/r0) ~ 2 b / r0 = 2/422.5 = 4.7337e-3 rad.
    assert faults.outer_fault_angular_width(1.0, R0) == pytest.approx(4.7337e-3, rel=1e-4)


@pytest.mark.parametrize("width", [1.0, 2.0, 3.0, 6.0])
def test_outer_release_at_pit_centre_equals_eq14(width):
    gamma = faults.outer_release(CENTRE, width, R0, DB)
    r = DB / 2
    assert float(gamma) == pytest.approx(r - math.sqrt(r * r - (width / 2) ** 2), rel=1e-9)
    # Also after whole extra turns of the roller angle (phi_j is not wrapped by eq. 22).
    gamma_turned = faults.outer_release(CENTRE + 3 * TWO_PI, width, R0, DB)
    # 3 turns add ~19 rad, so theta is known to ~4e-15 rad: gamma ~ p^2 keeps 1e-9.
    assert float(gamma_turned) == pytest.approx(float(gamma), rel=1e-9)


def test_outer_release_midway_into_the_pit_by_hand():
    width = 2.0
    half = math.asin(width / R0)  # phi_do / 2
    p = half / 2
    theta = CENTRE - half + p  # entry half, p1 = p
    c = R0 * math.sin(p) / 2  # half chord
    hand = DB / 2 - math.sqrt((DB / 2) ** 2 - c * c)
    # theta ~ 4.7 rad carries ~1e-15 rad of rounding against p ~ 2.4e-3 rad: ~1e-12 in p,
    # 2e-12 in gamma ~ p^2.
    assert float(faults.outer_release(theta, width, R0, DB)) == pytest.approx(hand, rel=1e-9)


def test_outer_release_is_zero_just_outside_the_pit():
    width = 2.0
    half = math.asin(width / R0)
    eps = 1e-9
    outside = np.array([CENTRE - half - eps, CENTRE + half + eps, 0.0, math.pi / 2, math.pi])
    assert np.all(faults.outer_release(outside, width, R0, DB) == 0.0)
    inside = np.array([CENTRE - half + 1e-6, CENTRE + half - 1e-6])
    assert np.all(faults.outer_release(inside, width, R0, DB) > 0.0)


def test_outer_release_is_symmetric_and_peaks_at_the_centre():
    width = 3.0
    half = math.asin(width / R0)
    x = np.linspace(0.0, half, 201)[1:-1]
    entry = faults.outer_release(CENTRE - x, width, R0, DB)
    leave = faults.outer_release(CENTRE + x, width, R0, DB)
    # Same p on both sides up to ~1e-15 rad of rounding of theta (see above).
    assert leave == pytest.approx(entry, rel=1e-9)
    assert np.all(np.diff(entry) < 0)  # falls from the centre towards the edge
    assert np.all(entry < faults.max_outer_release(width, DB))


def test_outer_release_is_continuous_across_the_pit():
    width = 1.0
    half = math.asin(width / R0)
    theta = np.linspace(CENTRE - 1.2 * half, CENTRE + 1.2 * half, 24001)
    gamma = faults.outer_release(theta, width, R0, DB)
    step = np.max(np.abs(np.diff(gamma)))
    # Largest slope of gamma = c dc/dp / sqrt(r^2 - c^2) ~ (b/2)(r0/2)/r at the centre,
    # times the grid spacing.
    slope = (width / 2) * (R0 / 2) / (DB / 2)
    assert step <= 1.01 * slope * (theta[1] - theta[0])


def test_no_outer_pit_means_no_release():
    theta = np.linspace(0, TWO_PI, 50)
    assert np.all(faults.outer_release(theta, 0.0, R0, DB) == 0.0)


def test_release_components_eq18_eq19():
    alpha = math.radians(13.0)
    tx, tz = faults.release_components(np.array([0.01, 0.02]), alpha)
    assert tx == pytest.approx([0.01 * math.cos(alpha), 0.02 * math.cos(alpha)], rel=RTOL)
    assert tz == pytest.approx([0.01 * math.sin(alpha), 0.02 * math.sin(alpha)], rel=RTOL)


# --- angles and the load zone ----------------------------------------------------------

def test_wrapped_distance_across_zero():
    assert float(faults.wrapped_distance(0.1, TWO_PI - 0.1)) == pytest.approx(0.2, rel=1e-12)
    assert float(faults.wrapped_distance(TWO_PI - 0.1, 0.1)) == pytest.approx(0.2, rel=1e-12)
    assert float(faults.wrapped_distance(0.0, math.pi)) == pytest.approx(math.pi, rel=1e-15)
    assert float(faults.wrapped_distance(1.0, 1.0)) == 0.0
    d = faults.wrapped_distance(np.linspace(-10, 10, 101), 2.5)
    assert np.all((d >= 0) & (d <= math.pi))


def test_inner_fault_angle_eq4_turns_with_the_roll():
    omega_s = 2 * math.pi * 1000 / 60
    t = (TWO_PI + 0.3) / omega_s
    assert float(faults.inner_fault_angle(t, omega_s)) == pytest.approx(0.3, rel=1e-12)
    assert float(faults.inner_fault_angle(0.0, omega_s, start_rad=-0.5)) == pytest.approx(
        TWO_PI - 0.5, rel=1e-15
    )


def test_load_zone_bounds():
    lo, hi = 1.25 * math.pi, 1.75 * math.pi
    eps = 1e-9
    phi = np.array([lo - eps, lo, lo + eps, 1.5 * math.pi, hi - eps, hi, hi + eps, 0.0])
    assert faults.in_load_zone(phi).tolist() == [False, False, True, True, True, False,
                                                 False, False]


def test_inner_angular_width_eq7():
    assert faults.inner_fault_angular_width(3.5, D0) == pytest.approx(4 * 3.5 / 845.0,
                                                                      rel=RTOL)


# --- inner pit -------------------------------------------------------------------------

def _length(phi_roller, phi_de, a=2.5, b=3.5):
    return faults.effective_contact_length(phi_roller, phi_de, LE, a, b, D0)


def test_contact_length_at_the_pit_centre_in_the_load_zone():
    a = 5.0
    assert float(_length(CENTRE, CENTRE, a=a)) == pytest.approx(LE - 2 * a, rel=RTOL)


def test_contact_length_off_the_pit_or_outside_the_load_zone():
    b = 3.5
    half = 0.5 * 4 * b / D0
    # The pit outside the load zone, a roller right on it.
    assert float(_length(0.5 * math.pi, 0.5 * math.pi, b=b)) == LE
    # The pit in the load zone, a roller just beyond its half width.
    assert float(_length(CENTRE + half + 1e-9, CENTRE, b=b)) == LE
    assert float(_length(CENTRE - half - 1e-9, CENTRE, b=b)) == LE


def test_contact_length_part_way_across_the_pit_eq8_by_hand():
    a, b = 10.0, 14.0
    d = 0.01  # rad, within phi_di/2 = 2*14/845 = 0.0331
    y = 2 * a * math.sqrt(1 - d**2 * D0**2 / (4 * b**2))  # 20*sqrt(1-0.0911)= 19.067
    assert y == pytest.approx(19.067, abs=1e-3)
    assert float(_length(CENTRE + d, CENTRE, a=a, b=b)) == pytest.approx(LE - y, rel=1e-9)
    # Rollers are matched by wrapped angle: + 2 turns gives the same length.
    assert float(_length(CENTRE + d + 2 * TWO_PI, CENTRE, a=a, b=b)) == pytest.approx(
        LE - y, rel=1e-9
    )


def test_contact_length_never_negative():
    # A pit as long as the roller (2a == Le) removes the whole contact line at its centre.
    assert float(_length(CENTRE, CENTRE, a=LE / 2)) == 0.0


def test_contact_length_broadcasts_rollers_against_pit_angles():
    phi = np.linspace(0, TWO_PI, 42, endpoint=False)[None, :]
    phi_de = np.array([[0.0], [CENTRE]])
    out = _length(phi, phi_de)
    assert out.shape == (2, 42)
    assert np.all(out[0] == LE)
    # 42 rollers are 0.1496 rad apart, wider than phi_di = 0.0166: at most one is on the pit.
    assert np.count_nonzero(out[1] < LE) <= 1


def test_no_inner_pit_means_full_length():
    phi = np.linspace(0, TWO_PI, 100)
    assert np.all(_length(phi, CENTRE, a=0.0) == LE)
    assert np.all(_length(phi, CENTRE, b=0.0) == LE)
