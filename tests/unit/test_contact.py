"""Contact stiffness (eqs. 9-12), deformation (eq. 20) and bearing force (eqs. 21, 24)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from millvib.bearing import contact
from millvib.mill import model
from millvib.parameters import CompoundFault, Operation, Parameters

LE = 53.64
ALPHA = math.radians(13.0 + 8.0 / 60.0 + 21.0 / 3600.0)
Z = 42
ROWS = 8

#: Hand formulas and code evaluate the same few operations in double precision.
RTOL = 1e-12


def test_line_contact_stiffness_eq9():
    assert float(contact.line_contact_stiffness(LE)) == pytest.approx(8.06e4 * LE ** (8 / 9),
                                                                      rel=RTOL)


def test_roller_stiffness_eq12_equals_series_of_two_equal_contacts_eq11():
    lengths = np.array([LE, 40.0, 12.5, 1.0])
    k_line = contact.line_contact_stiffness(lengths)
    series = contact.series_stiffness(k_line, k_line)
    roller = contact.roller_stiffness(lengths)
    assert roller == pytest.approx(series, rel=RTOL)
    # By hand: 8.06e4 * L^(8/9) / 2^(10/9); for L = Le: 8.06e4 * 34.4 / 2.160 = 1.29e6.
    hand = 8.06e4 * lengths ** (8 / 9) / 2 ** (10 / 9)
    assert roller == pytest.approx(hand, rel=RTOL)
    assert float(roller[0]) == pytest.approx(1.29e6, rel=5e-3)


def test_series_stiffness_of_unequal_contacts_by_hand():
    ko, ki = 2.0e6, 3.0e6
    hand = (1.0 / (ko ** (-0.9) + ki ** (-0.9))) ** (10 / 9)
    assert float(contact.series_stiffness(ko, ki)) == pytest.approx(hand, rel=RTOL)
    # Softer than either contact alone.
    assert hand < ko


def test_contact_deformation_paper_formulation_eq20():
    phi = np.array([0.3, 2.0, 4.5])
    u, tx, tz, y0, z0 = 1e-3, 2e-4, 5e-5, 3e-3, 0.02
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    hand = y0 * np.sin(phi) * ca + (u - tx) * np.cos(phi) * ca + (z0 - tz) * sa
    out = contact.contact_deformation(phi, u, tx, tz, y0, z0, ALPHA, "paper")
    assert out == pytest.approx(hand, rel=RTOL)


def test_contact_deformation_consistent_formulation():
    phi = np.array([0.3, 2.0, 4.5])
    u, tx, tz, y0, z0 = 1e-3, 2e-4, 5e-5, 3e-3, 0.02
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    gamma = tx * ca + tz * sa
    hand = (y0 * np.cos(phi) - u * np.sin(phi)) * ca + z0 * sa - gamma
    out = contact.contact_deformation(phi, u, tx, tz, y0, z0, ALPHA, "consistent")
    assert out == pytest.approx(hand, rel=RTOL)
    # A downward (positive) u loads the bottom roller (phi = 3 pi / 2).
    bottom = contact.contact_deformation(1.5 * math.pi, 1e-3, 0, 0, 0, 0, ALPHA, "consistent")
    assert float(bottom) == pytest.approx(1e-3 * ca, rel=RTOL)


def test_contact_deformation_refuses_unknown_formulation():
    with pytest.raises(ValueError, match="formulation"):
        contact.contact_deformation(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ALPHA, "other")


def test_bearing_force_of_one_roller_by_hand():
    k, d, phi = 1.29e6, 4.5e-3, 1.5 * math.pi
    hand = ROWS * k * d ** (10 / 9) * math.cos(ALPHA) * math.sin(phi)
    out = contact.bearing_force(np.array([k]), np.array([d]), np.array([phi]), ALPHA, ROWS)
    assert float(out) == pytest.approx(hand, rel=RTOL)


def test_bearing_force_ignores_rollers_out_of_contact():
    phi = np.array([0.5 * math.pi, 1.5 * math.pi])
    out = contact.bearing_force(np.ones(2), np.array([-0.01, 0.0]), phi, ALPHA, ROWS)
    assert float(out) == 0.0


def test_evenly_spaced_healthy_rollers_with_u_zero_cancel():
    phi = 2 * math.pi * np.arange(Z) / Z + 0.123
    z0 = 0.02
    delta = contact.contact_deformation(phi, 0.0, 0.0, 0.0, 0.0, z0, ALPHA, "paper")
    k = contact.roller_stiffness(np.full(Z, LE))
    force = contact.bearing_force(k, delta, phi, ALPHA, ROWS)
    single = ROWS * float(k[0]) * (z0 * math.sin(ALPHA)) ** (10 / 9) * math.cos(ALPHA)
    # sum_j sin(phi_j) = 0 for evenly spaced rollers; rounding of 42 terms ~ 42 * 1e-16.
    assert abs(float(force)) < 1e-13 * single


def test_bearing_force_sums_over_the_last_axis():
    phi = np.tile(2 * math.pi * np.arange(Z) / Z, (3, 1))
    delta = np.full((3, Z), 1e-3)
    out = contact.bearing_force(np.full((3, Z), 1e6), delta, phi, ALPHA, ROWS)
    assert out.shape == (3,)


def _healthy_constants(formulation: str) -> model.ModelConstants:
    params = dataclasses.replace(
        Parameters(fault=CompoundFault.preset("healthy"), formulation=formulation),
        operation=Operation(speed_rpm=100.0),
    )
    return model.prepare(params)


def test_linear_bearing_stiffness_consistent_matches_hand_value():
    c = _healthy_constants("consistent")
    # -dF/du of F = rows cos(a) sum K (d0 - u sin(phi) cos(a))^(10/9) sin(phi) at u = 0:
    # (10/9) K d0^(1/9) cos^2(a) rows sum sin^2(phi), with sum sin^2 = Z/2; u in mm, so
    # x 1e3 for N/m.
    K = 8.06e4 * LE ** (8 / 9) / 2 ** (10 / 9)
    d0 = 0.02 * math.sin(ALPHA)
    hand = (10 / 9) * K * d0 ** (1 / 9) * math.cos(ALPHA) ** 2 * Z / 2 * ROWS * 1e3
    assert hand == pytest.approx(1.25e11, rel=5e-3)
    # Central difference with du = 1e-6 mm against d0 = 4.5e-3 mm: curvature error
    # ~ (du/d0)^2 ~ 5e-8.
    assert model.linear_bearing_stiffness(c) == pytest.approx(hand, rel=1e-6)


def test_linear_bearing_stiffness_paper_is_negligible():
    paper = model.linear_bearing_stiffness(_healthy_constants("paper"))
    consistent = model.linear_bearing_stiffness(_healthy_constants("consistent"))
    # Exactly 0 in exact arithmetic (sum sin(phi) cos(phi) = 0); what is left is rounding
    # of the cancelling roller sums (~1e-10 N) over 2 du = 2e-9 m, ~0.1 N/m.
    assert abs(paper) < 1e-9 * consistent
