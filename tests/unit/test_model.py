"""Equations of motion (eq. 25) and the composed bearing force of the mill model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.mill import model
from millvib.mill.structure import damping_matrix, mass_matrix, stiffness_matrix
from millvib.parameters import CompoundFault, MillStructure, Operation, Parameters

M1, M2, M3 = 7.59e4, 1.596e4, 6.34e3
K0, K1, K2, K3 = 2.566e10, 3.241e10, 5.948e10, 1.184e11
C1, C2, C3 = 3e6, 5e5, 3e5
ALPHA = math.radians(13.0 + 8.0 / 60.0 + 21.0 / 3600.0)
LE, DB, R0 = 53.64, 49.8, 422.5

#: Hand formulas and code evaluate the same few operations in double precision.
RTOL = 1e-12


def test_state_labels():
    assert model.STATE_LABELS == ("x1", "x2", "x3", "v1", "v2", "v3")


def test_accelerations_eq25_by_hand():
    c = model.prepare(Parameters())
    x = np.array([1e-8, -2e-8, 3e-8])
    v = np.array([4e-6, 5e-6, -6e-6])
    fb = 1234.0
    a1 = -(C1 * v[0] + C2 * (v[0] - v[1]) + K1 * x[0] + K2 * (x[0] - x[1])) / M1
    a2 = (fb - C2 * (v[1] - v[0]) - K2 * (x[1] - x[0]) - K0 * x[1]) / M2
    a3 = -(C3 * v[2] + K3 * x[2] + fb) / M3
    out = model.accelerations(x, v, fb, c)
    assert [float(a) for a in out] == pytest.approx([a1, a2, a3], rel=RTOL)


def test_structure_matrices_reproduce_eq25_without_the_bearing():
    mill = MillStructure()
    M, C, K = mass_matrix(mill), damping_matrix(mill), stiffness_matrix(mill)
    c = model.prepare(Parameters())
    x = np.array([1e-8, -2e-8, 3e-8])
    v = np.array([4e-6, 5e-6, -6e-6])
    a = np.array(model.accelerations(x, v, 0.0, c))
    assert M @ a == pytest.approx(-(C @ v + K @ x), rel=1e-12, abs=1e-12)


def test_rhs_layout_and_healthy_unloaded_bearing_gives_the_linear_structure():
    # Healthy, no preload and u = x2 - x3 = 0: every roller's deformation is 0, so F_b = 0.
    params = Parameters(fault=CompoundFault.preset("healthy"),
                        operation=Operation(speed_rpm=500.0, preload_z0_mm=0.0))
    c = model.prepare(params)
    y = np.array([1e-8, 3e-8, 3e-8, 4e-6, 5e-6, -6e-6])
    out = model.rhs(0.01, y, c)
    assert out[:3].tolist() == y[3:].tolist()
    assert out[3:] == pytest.approx(model.accelerations(y[:3], y[3:], 0.0, c), rel=RTOL)


def test_bearing_force_with_a_roller_at_the_outer_pit_centre_by_hand():
    # Outer pit only; at t0 = (3 pi/2)/omega_c roller 1 sits at the pit centre. With u = 0
    # and y0 = 0 every other roller has delta = z0 sin(a) = d0 and the evenly spaced sum of
    # d0^(10/9) sin(phi_j) cancels, leaving rows cos(a) K (d_pit^(10/9) - d0^(10/9)) sin(3pi/2)
    # with d_pit = (z0 - gamma sin a) sin a (cos(3pi/2) = 0 removes tau_x).
    width = 2.0
    params = Parameters(
        fault=CompoundFault(outer_width_mm=width, inner_axial_mm=0.0,
                            inner_circumferential_mm=0.0, label=None),
        operation=Operation(speed_rpm=1000.0),
    )
    c = model.prepare(params)
    t0 = 1.5 * math.pi / c.omega_c_rad_s
    K = 8.06e4 * LE ** (8 / 9) / 2 ** (10 / 9)
    gamma = DB / 2 - math.sqrt((DB / 2) ** 2 - (width / 2) ** 2)
    z0 = 0.02
    d0 = z0 * math.sin(ALPHA)
    d_pit = (z0 - gamma * math.sin(ALPHA)) * math.sin(ALPHA)
    hand = 8 * math.cos(ALPHA) * K * (d_pit ** (10 / 9) - d0 ** (10 / 9)) * (-1.0)
    assert hand > 0  # the unloaded bottom roller lets the roll move up (negative x2 force)
    out = float(model.bearing_force_at(t0, 0.0, c))
    # t0 ~ 0.03 s times omega_c ~ 49 rad/s puts roller 1 at 3pi/2 within ~1e-15 rad; the
    # cancelling sum of the other 41 rollers leaves rounding of ~1e-10 of one roller's force.
    assert out == pytest.approx(hand, rel=1e-8)


def test_bearing_force_broadcasts_over_time_and_displacement():
    c = model.prepare(Parameters())
    t = np.linspace(0.0, 0.01, 7)
    out = model.bearing_force_at(t, np.zeros_like(t), c)
    assert out.shape == (7,)
    assert np.all(np.isfinite(out))


def test_prepare_uses_no_inner_pit_when_a_semi_axis_is_zero():
    params = Parameters(fault=CompoundFault(outer_width_mm=1.0, inner_axial_mm=2.0,
                                            inner_circumferential_mm=0.0, label=None))
    c = model.prepare(params)
    assert c.inner_axial_mm == 0.0 and c.inner_circumferential_mm == 0.0
    assert c.omega_s_rad_s == pytest.approx(2 * math.pi * 100 / 60, rel=RTOL)
