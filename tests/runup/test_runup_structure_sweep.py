"""The linear mill structure (eq. 25 without the bearing: the 3-DOF matrices of
mill/structure.py) driven on the work roll by a swept sine through all three natural
frequencies: millvib's RK4 against scipy's DOP853 at rtol 1e-10, and RK4's fourth order."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from millvib.integrate import rk4
from millvib.mill import structure
from millvib.parameters import MillStructure

MILL = MillStructure()
M = structure.mass_matrix(MILL)
K = structure.stiffness_matrix(MILL)
C = structure.damping_matrix(MILL)
M_INV = np.linalg.inv(M)
F0 = 1e4  # [N]
F_START, F_END, SPAN = 50.0, 800.0, 0.25  # [Hz], [Hz], [s]: f1..f3 = 123, 388, 688 Hz


def force(t: float) -> float:
    """Linear chirp: phase 2*pi*(f0*t + (f1 - f0)*t^2/(2*T)). [N]"""
    return F0 * math.sin(2 * math.pi * (F_START * t + (F_END - F_START) * t * t / (2 * SPAN)))


def rhs(t: float, y: np.ndarray) -> np.ndarray:
    x, v = y[:3], y[3:]
    f = np.array([0.0, force(t), 0.0])
    return np.concatenate([v, M_INV @ (f - C @ v - K @ x)])


def test_rk4_matches_dop853_on_a_swept_sine() -> None:
    dt = 1e-5
    n = round(SPAN / dt)
    ours = rk4.integrate(rhs, np.zeros(6), dt, n)
    t = np.arange(n + 1) * dt
    ref = solve_ivp(rhs, (0.0, SPAN), np.zeros(6), method="DOP853", t_eval=t, rtol=1e-10,
                    atol=1e-20)
    assert ref.success
    # without the bearing the chock (x3) is not coupled: it stays at rest in both
    assert np.all(ours[:, [2, 5]] == 0.0) and np.all(ref.y[[2, 5]] == 0.0)
    coupled = [0, 1, 3, 4]
    ours, exact = ours[:, coupled], ref.y.T[:, coupled]
    scale = np.max(np.abs(exact), axis=0)
    err = np.max(np.abs(ours - exact), axis=0) / scale
    assert np.all(err < 2e-6), err
    # the sweep really excites the structure: x2 reaches beyond its static F0/k deflection
    assert scale[1] > 2 * F0 / MILL.k0
    # fourth order: halving the step divides the error by about 16
    half = rk4.integrate(rhs, np.zeros(6), dt / 2, 2 * n)[::2, coupled]
    err_half = np.max(np.abs(half - exact), axis=0) / scale
    ratio = err[1] / err_half[1]
    assert 12.0 < ratio < 20.0, ratio
