"""Modal analysis of the mill structure against closed forms built here from Table 1.

Without a bearing spring the chock (x3) is a single oscillator, and the back-up roll / work
roll pair (x1, x2) is a two-degree-of-freedom system whose eigenvalues follow from the
quadratic formula; with damping, the latter's characteristic quartic
det(M s^2 + C s + K) = 0 is solved by numpy's polynomial roots.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from millvib.analysis.resonance import resonance_speeds
from millvib.mill.structure import modal_analysis
from millvib.parameters import BearingGeometry, MillStructure

#: Table 1 of the paper.
M1, M2, M3 = 7.59e4, 1.596e4, 6.34e3
K0, K1, K2, K3 = 2.566e10, 3.241e10, 5.948e10, 1.184e11
C1, C2, C3 = 3e6, 5e5, 3e5

#: Code and closed form are both double-precision solutions of the same eigenproblem (an
#: eigensolver there, the quadratic formula or polynomial roots here) for well-separated,
#: lightly damped modes; their rounding errors are ~1e-14 relative.
RTOL_EIG = 1e-10


def _undamped_pair_hz() -> tuple[float, float]:
    """Roots of m1 m2 w^4 - (m1 (k2 + k0) + m2 (k1 + k2)) w^2 + (k1 + k2)(k2 + k0) - k2^2."""
    a = M1 * M2
    b = -(M1 * (K2 + K0) + M2 * (K1 + K2))
    c = (K1 + K2) * (K2 + K0) - K2**2
    disc = math.sqrt(b * b - 4 * a * c)
    lam_lo = (-b - disc) / (2 * a)
    lam_hi = (-b + disc) / (2 * a)
    return math.sqrt(lam_lo) / (2 * math.pi), math.sqrt(lam_hi) / (2 * math.pi)


def _damped_pair_roots() -> np.ndarray:
    """Roots with positive imaginary part of
    (m1 s^2 + (c1 + c2) s + k1 + k2)(m2 s^2 + c2 s + k2 + k0) - (c2 s + k2)^2, lowest first."""
    P = np.polynomial.polynomial
    p11 = [K1 + K2, C1 + C2, M1]
    p22 = [K2 + K0, C2, M2]
    p12 = [K2, C2]
    quartic = P.polysub(P.polymul(p11, p22), P.polymul(p12, p12))
    roots = P.polyroots(quartic)
    upper = roots[roots.imag > 0]
    return upper[np.argsort(np.abs(upper))]


def test_natural_frequencies_closed_form():
    f1, f2 = _undamped_pair_hz()
    f3 = math.sqrt(K3 / M3) / (2 * math.pi)
    # The values quoted in the model spec (half a unit of the last digit).
    assert (f1, f2, f3) == pytest.approx((122.7, 388.2, 687.8), abs=0.05)
    modal = modal_analysis(MillStructure())
    assert modal.natural_frequencies_hz == pytest.approx([f1, f2, f3], rel=RTOL_EIG)


def test_damped_frequencies_and_damping_ratios_from_the_characteristic_quartic():
    s1, s2 = _damped_pair_roots()
    # Chock: a single damped oscillator, s = -zeta w + i w sqrt(1 - zeta^2).
    w3 = math.sqrt(K3 / M3)
    zeta3 = C3 / (2 * math.sqrt(K3 * M3))
    s3 = complex(-zeta3 * w3, w3 * math.sqrt(1 - zeta3**2))
    expected = [s1, s2, s3]
    modal = modal_analysis(MillStructure())
    rtol = RTOL_EIG
    for i, s in enumerate(expected):
        omega = abs(s)
        assert modal.damping_ratios[i] == pytest.approx(-s.real / omega, rel=rtol), i
        assert modal.damped_frequencies_hz[i] == pytest.approx(s.imag / (2 * math.pi),
                                                               rel=rtol), i
        assert modal.decay_times_s[i] == pytest.approx(-1.0 / s.real, rel=rtol), i
    assert zeta3 == pytest.approx(0.00547, abs=5e-6)


def test_damping_ratios_against_scipy_state_space_eig():
    import scipy.linalg

    M = np.diag([M1, M2, M3])
    K = np.array([[K1 + K2, -K2, 0.0], [-K2, K2 + K0, 0.0], [0.0, 0.0, K3]])
    C = np.array([[C1 + C2, -C2, 0.0], [-C2, C2, 0.0], [0.0, 0.0, C3]])
    Minv = np.diag(1.0 / np.diag(M))
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ C]])
    lam = scipy.linalg.eig(A, right=False)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(lam.imag)]
    modal = modal_analysis(MillStructure())
    assert modal.damping_ratios == pytest.approx(-lam.real / np.abs(lam), rel=RTOL_EIG)


def test_mode_shapes_closed_form():
    f1, f2 = _undamped_pair_hz()
    modal = modal_analysis(MillStructure())
    shapes = modal.mode_shapes
    # The chock mode moves x3 alone; the other two leave it at rest.
    assert shapes[:, 2] == pytest.approx([0.0, 0.0, 1.0], abs=1e-12)
    assert shapes[2, :2] == pytest.approx([0.0, 0.0], abs=1e-12)
    for i, f in enumerate((f1, f2)):
        lam = (2 * math.pi * f) ** 2
        ratio = (K1 + K2 - lam * M1) / K2  # x2/x1 from the first row of (K - lam M) phi = 0
        x1, x2 = shapes[0, i], shapes[1, i]
        assert max(abs(x1), abs(x2)) == pytest.approx(1.0, rel=1e-12)
        assert x2 / x1 == pytest.approx(ratio, rel=RTOL_EIG)
    # Largest entry of each mode is +1 (the documented normalisation).
    assert np.max(shapes, axis=0) == pytest.approx([1.0, 1.0, 1.0], rel=1e-12)


def test_bearing_spring_couples_the_chock_cubic_characteristic_polynomial():
    kb = 1.25e11
    a1, a2, a3 = K1 + K2, K2 + K0 + kb, K3 + kb
    P = np.polynomial.polynomial
    # det(K - lam M) of the tridiagonal 3x3 system, expanded along the first row.
    d1 = [a1, -M1]
    d2 = [a2, -M2]
    d3 = [a3, -M3]
    cubic = P.polysub(P.polymul(d1, P.polysub(P.polymul(d2, d3), [kb**2])),
                      P.polymul([K2**2], d3))
    lam = np.sort(P.polyroots(cubic).real)
    modal = modal_analysis(MillStructure(), bearing_stiffness=kb)
    assert modal.natural_frequencies_hz == pytest.approx(np.sqrt(lam) / (2 * math.pi),
                                                         rel=RTOL_EIG)


def test_resonance_speeds_of_shaft_harmonics_with_f1():
    f1, f2 = _undamped_pair_hz()
    risks = resonance_speeds(BearingGeometry(), [f1, f2])
    by_key = {(r.source, r.harmonic, r.mode): r for r in risks}
    for k, quoted in ((5, 1472.0), (6, 1227.0)):
        hand = 60.0 * f1 / k  # k * n/60 = f1
        # The quoted speeds are rounded to 1 r/min.
        assert hand == pytest.approx(quoted, abs=1.0)
        r = by_key[("f_axis", k, "f1")]
        assert r.speed_rpm == pytest.approx(hand, rel=1e-12)
        assert r.frequency_hz == pytest.approx(f1, rel=1e-12)
    # Every reported speed is inside the paper's range and sorted.
    speeds = [r.speed_rpm for r in risks]
    assert speeds == sorted(speeds)
    assert all(100.0 <= s <= 2300.0 for s in speeds)
    # BPFO = 0.32892 n (Table 2) reaches f1 at n = f1 / 0.32892: the primary resonance.
    bpfo_per_rpm = 42 * (1 / 120) * (1 - 49.8 * math.cos(math.radians(13.139166666666667)) / 805)
    r = by_key[("BPFO", 1, "f1")]
    assert r.speed_rpm == pytest.approx(f1 / bpfo_per_rpm, rel=1e-12)
