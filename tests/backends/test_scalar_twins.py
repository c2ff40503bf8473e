"""Each scalar twin of the compiled engine against its reference function, on random inputs
and on the edges: pit edges, load-zone edges, zero and negative deformation, NaN. Eq. (25)
is one function for both engines (model.eom); its matrices form in mill/structure.py is paired
here too."""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib._compiled import forces, scalars
from millvib.bearing import contact, faults
from millvib.mill import model, structure
from millvib.parameters import MillStructure, Parameters

RNG = np.random.default_rng(11)
B = Parameters().bearing
R0 = 0.5 * B.outer_race_diameter_mm


def test_outer_release_twin_including_the_pit_edges() -> None:
    width = 3.0
    half = 0.5 * faults.outer_fault_angular_width(width, R0)
    centre = faults.OUTER_FAULT_CENTRE
    edges = np.array([centre - half, centre + half, centre])
    theta = np.concatenate([RNG.uniform(0, 2 * np.pi, 3000),
                            RNG.uniform(centre - 1.2 * half, centre + 1.2 * half, 3000),
                            *[e + np.arange(-20, 21) * np.spacing(e) for e in edges]])
    ref = faults.outer_release(theta, width, R0, B.roller_diameter_mm)
    twin = np.array([scalars._outer_release(float(x), centre, half, B.roller_diameter_mm, R0)
                     for x in theta])
    on = twin >= 0.0  # -1 off the pit; at the very edge gamma itself may round to 0
    assert np.any(on) and not np.all(on)
    assert np.array_equal(np.where(on, twin, 0.0), ref)  # the same floats everywhere
    assert np.all(on[ref > 0.0])


@pytest.mark.parametrize("phi_de", [1.3 * np.pi, 1.25 * np.pi + 0.01, 1.75 * np.pi - 0.02])
def test_inner_length_and_stiffness_twins(phi_de: float) -> None:
    a, b = 2.0, 14.0
    half = 0.5 * faults.inner_fault_angular_width(b, B.outer_race_diameter_mm)
    edges = np.array([phi_de - half, phi_de + half])
    theta = np.concatenate([RNG.uniform(0, 2 * np.pi, 2000),
                            RNG.uniform(phi_de - 1.2 * half, phi_de + 1.2 * half, 2000),
                            *[e + np.arange(-20, 21) * np.spacing(e) for e in edges]]) % (2 * np.pi)
    ref = faults.effective_contact_length(theta, phi_de, B.roller_length_mm, a, b,
                                          B.outer_race_diameter_mm)
    twin = np.array([scalars._inner_length(float(x), phi_de, half, a, b,
                                           B.outer_race_diameter_mm, B.roller_length_mm)
                     for x in theta])
    on = twin >= 0.0
    assert np.any(on) and not np.all(on)
    assert np.array_equal(twin[on], ref[on])
    assert np.all(ref[~on] == B.roller_length_mm)
    lengths = np.concatenate([ref[on], [0.0, B.roller_length_mm]])
    k_ref = contact.roller_stiffness(lengths, B.stiffness_coefficient)
    k_twin = np.array([scalars.inner_stiffness(float(x), B.stiffness_coefficient)
                       for x in lengths])
    np.testing.assert_allclose(k_twin, k_ref, rtol=1e-15, atol=0.0)


def test_load_zone_twin_at_its_edges() -> None:
    lo, hi = faults.LOAD_ZONE
    phi = np.concatenate([RNG.uniform(0, 2 * np.pi, 1000),
                          lo + np.arange(-5, 6) * np.spacing(lo),
                          hi + np.arange(-5, 6) * np.spacing(hi), [np.nan]])
    twin = np.array([scalars.in_load_zone(float(x), lo, hi) for x in phi])
    assert np.array_equal(twin, faults.in_load_zone(phi))


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_deformation_twin_with_zero_negative_and_nan(formulation: str) -> None:
    alpha = B.alpha_rad
    ca, sa = math.cos(alpha), math.sin(alpha)
    phi = RNG.uniform(0, 2 * np.pi, 500)
    gamma = np.where(RNG.random(500) < 0.3, RNG.uniform(0, 0.05, 500), 0.0)
    tau_x, tau_z = faults.release_components(gamma, alpha)
    for u in (0.0, -3e-4, 2e-4, float("nan")):
        ref = contact.contact_deformation(phi, u, tau_x, tau_z, 0.01, 0.02, alpha, formulation)
        twin = scalars.contact_deformation(np.sin(phi), np.cos(phi), u, gamma, 0.01, 0.02, ca,
                                           sa, formulation == "consistent")
        if math.isnan(u):
            if formulation == "paper":
                assert np.all(np.isnan(twin)) and np.all(np.isnan(ref))
            else:  # the consistent form multiplies u by sin(phi): NaN as well
                assert np.array_equal(np.isnan(twin), np.isnan(ref))
            continue
        np.testing.assert_allclose(twin, ref, rtol=0.0, atol=1e-15)
        assert np.any(ref < 0.0) and np.any(ref > 0.0)


def test_contact_law_twin_on_zero_negative_and_nan() -> None:
    delta = np.concatenate([RNG.uniform(-0.01, 0.01, 2000), [0.0, -0.0, -1.0, np.nan]])
    twin = np.array([scalars._contact_law(float(d)) for d in delta])
    ref = np.maximum(delta, 0.0) ** contact.CONTACT_EXPONENT
    finite = ~np.isnan(delta)
    np.testing.assert_allclose(twin[finite], ref[finite], rtol=4e-15, atol=0.0)
    assert twin[-1] == 0.0 and np.isnan(ref[-1])  # NaN: unloaded in the kernel (documented)


def test_piece_angle_and_index_twins() -> None:
    sched = model.SpeedSchedule(np.array([0.0, 0.3, 1.1, 2.0]), np.array([10.0, 10.0, 80.0, 5.0]),
                                np.array([4.0, 4.0, 32.0, 2.0]))
    table = sched.table()
    t = np.concatenate([RNG.uniform(-0.1, 3.0, 2000), sched.times_s,
                        np.nextafter(sched.times_s, -1.0)])
    roll, cage = sched.angles(t)
    idx = sched.piece(t)
    hint = 0
    for k, tk in enumerate(t):
        hint = forces.piece_index(table, float(tk), hint)
        assert hint == idx[k]
        row = table[hint]
        assert scalars.piece_angle(float(tk), row[0], row[1], row[2], row[3]) == roll[k]
        assert scalars.piece_angle(float(tk), row[0], row[4], row[5], row[6]) == cage[k]


def test_equations_of_motion_once_and_as_matrices() -> None:
    """model.eom (evaluated by both engines) against M^-1 (F - C v - K x) of the structure
    matrices, with the bearing force acting +F_b on the work roll and -F_b on the chock."""
    mill = MillStructure()
    c = model.prepare(Parameters())
    M, C, K = (structure.mass_matrix(mill), structure.damping_matrix(mill),
               structure.stiffness_matrix(mill))
    compiled = forces.eom
    for _ in range(50):
        x, v = RNG.normal(0, 1e-6, 3), RNG.normal(0, 1e-3, 3)
        fb = float(RNG.normal(0, 1e4))
        expect = np.linalg.solve(M, np.array([0.0, fb, -fb]) - C @ v - K @ x)
        ref = np.array(model.accelerations(x, v, fb, c))
        np.testing.assert_allclose(ref, expect, rtol=1e-9, atol=1e-12 * np.abs(expect).max())
        got = compiled(*x, *v, fb, c.m1, c.m2, c.m3, c.k0, c.k1, c.k2, c.k3, c.c1, c.c2, c.c3)
        assert tuple(got) == tuple(ref)  # the same function: the same floats


def test_small_angle_cos_sin_twin() -> None:
    d = np.concatenate([RNG.uniform(-0.05, 0.05, 5000), [0.0, -0.0, 0.0499999, -0.05, 0.05,
                                                          0.3, -2.0, np.nan]])
    got = np.array([scalars.small_cos_sin(float(x)) for x in d])
    finite = ~np.isnan(d)
    np.testing.assert_allclose(got[finite, 0], np.cos(d[finite]), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(got[finite, 1], np.sin(d[finite]), rtol=0, atol=2.3e-16)
    assert np.all(np.isnan(got[~finite]))


def test_pits_near_is_exactly_when_mark_pits_can_mark() -> None:
    """The loops skip mark_pits when pits_near is False and nothing is marked: it must then
    have marked nothing (and it does find a candidate whenever it marks a roller)."""
    from millvib._compiled import packing
    from millvib.parameters import CompoundFault

    p = packing.pack(model.prepare(Parameters(fault=CompoundFault.preset("de6"))))
    args = (int(p[packing.P_Z]), True, p[packing.P_OUT_CENTRE], p[packing.P_OUT_HALF], True,
            p[packing.P_IN_HALF], p[packing.P_ZONE_LO], p[packing.P_ZONE_HI])
    ws0, touched = forces.workspace(p)
    near_count = marked_count = 0
    for theta, phase in zip(RNG.uniform(0, 200.0, 20000), RNG.uniform(0, 200.0, 20000),
                            strict=True):
        ws = ws0.copy()
        n = forces.mark_pits(p, ws, touched, 0, float(theta), float(phase))
        near = forces.pits_near(float(theta), float(phase), *args)
        near_count += near
        marked_count += n > 0
        if not near:
            assert n == 0 and np.array_equal(ws, ws0)
    assert 0 < marked_count <= near_count < 20000
