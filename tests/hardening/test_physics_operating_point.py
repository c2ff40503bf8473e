"""With a horizontal preload the bearing carries a static load from t = 0: the settling time
follows the operating point until the step has decayed, and the natural frequencies are
those of the mill linearised there."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.signal

from millvib import CompoundFault, Operation, Parameters, SolverSettings, simulate
from millvib.analysis import amplitude_spectrum
from millvib.mill import model
from millvib.simulate import DEFAULT_SETTLE_S, natural_frequencies, plan_run

HEALTHY_Y0 = Parameters(fault=CompoundFault.preset("healthy"),
                        operation=Operation(preload_y0_mm=0.01))


def _independent_modes(params: Parameters) -> np.ndarray:
    """Static equilibrium of the full three-mass structure under the healthy bearing's force
    averaged over a roller pass (scipy fsolve on all three equations), its numerical
    derivative there, and the eigenvalues of M^-1 K (scipy.linalg.eig)."""
    m = params.mill
    c = dataclasses.replace(model.prepare(params), inner_axial=0.0, inner_circ=0.0,
                            outer_width=0.0)
    t = np.linspace(0.0, 2 * np.pi / c.rollers / c.omega_c, 128, endpoint=False)

    def force(u: float) -> float:
        return float(np.mean(model.bearing_force_at(t, u, c)))

    def equations(x: np.ndarray) -> np.ndarray:
        x1, x2, x3 = x * 1e-5
        f = force(x2 - x3)
        return np.array([m.k1 * x1 + m.k2 * (x1 - x2),
                         m.k2 * (x2 - x1) + m.k0 * x2 - f,
                         m.k3 * x3 + f]) / 1e5

    x = scipy.optimize.fsolve(equations, np.zeros(3), xtol=1e-13) * 1e-5
    u = x[1] - x[2]
    h = 2e-9
    kb = -(force(u + h) - force(u - h)) / (2 * h)
    K = np.array([[m.k1 + m.k2, -m.k2, 0], [-m.k2, m.k2 + m.k0 + kb, -kb], [0, -kb, m.k3 + kb]])
    M = np.diag([m.m1, m.m2, m.m3])
    lam = scipy.linalg.eig(K, M, right=False)
    return np.sort(np.sqrt(lam.real)) / (2 * np.pi)


def test_paper_default_modes_are_unchanged() -> None:
    f = natural_frequencies(Parameters())
    assert f == pytest.approx([122.717, 388.245, 687.783], abs=1e-3)
    assert plan_run(Parameters(), SolverSettings()).settle_s == pytest.approx(DEFAULT_SETTLE_S,
                                                                              rel=1e-3)


def test_modes_at_the_operating_point_match_an_independent_calculation() -> None:
    ours = natural_frequencies(HEALTHY_Y0)
    assert ours == pytest.approx(_independent_modes(HEALTHY_Y0), rel=1e-4)
    assert ours[0] > 124.0 and ours[1] > 392.0  # the bearing spring stiffens f1 and f2


def test_modes_at_the_operating_point_are_those_the_run_rings_at() -> None:
    # The step load at t = 0 rings the mill; the free decay in the first 0.6 s shows its
    # frequencies (zero-padded spectrum, 0.15 Hz bins). Without the bearing spring they would
    # be 122.7 and 388.2 Hz.
    result = simulate(HEALTHY_Y0, SolverSettings(duration_s=0.9, settle_s=0.6))
    x = result.signal("x2")[: result.plan.n_settle]
    x = x - x[-x.size // 4:].mean()
    f, a = amplitude_spectrum(np.concatenate([x, np.zeros(10 * x.size)]), result.plan.dt_s,
                              1000.0)
    ours = natural_frequencies(HEALTHY_Y0)
    for mode in ours[:2]:
        near = (f > mode - 5) & (f < mode + 5)
        seen = f[near][np.argmax(a[near])]
        assert seen == pytest.approx(mode, abs=0.5), (seen, mode)
    assert result.natural_frequencies_hz == pytest.approx(ours)


def test_settling_removes_the_step_transient() -> None:
    # Criterion: the RMS of the first and the last tenth of the steady window agree within 2 %.
    def tenths(settings: SolverSettings) -> float:
        x = simulate(HEALTHY_Y0, settings).steady("x2")
        n = x.size // 10
        first, last = x[:n] - x.mean(), x[-n:] - x.mean()
        return float(np.sqrt(np.mean(first**2)) / np.sqrt(np.mean(last**2)))

    auto = plan_run(HEALTHY_Y0, SolverSettings())
    # Hand: 13.8 decay times (ln 1e6) of the slowest mode at the operating point, 0.0563 s.
    assert auto.settle_s == pytest.approx(np.log(1e6) * 0.05629, rel=1e-3)
    assert tenths(SolverSettings()) == pytest.approx(1.0, abs=0.02)
    # The old fixed 0.3 s leaves the transient in: the test above can fail.
    assert tenths(SolverSettings(settle_s=0.3)) > 1.2
