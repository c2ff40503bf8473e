"""The reference RK4: its Butcher tableau, its order, and the real model against scipy.

The tableau is checked against the Runge-Kutta order conditions up to order 4; the measured
order comes from a damped linear oscillator with an exact solution; the mill model
integrated by :func:`millvib.simulate.simulate` is compared with scipy's DOP853 driven by
the same right-hand side :func:`millvib.mill.model.rhs` at a tolerance far below RK4's.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from millvib.errors import IntegrationError
from millvib.integrate import rk4
from millvib.mill import model
from millvib.parameters import CompoundFault, Operation, Parameters, SolverSettings
from millvib.simulate import event_times, plan_run

#: Tableau entries are exact binary fractions or sixths; sums of a few products of them
#: are exact to a few units of double rounding.
TOL_TABLEAU = 1e-15

#: DOP853 settings for the independent solution: rtol 1e-12 with an absolute floor far below
#: the model's displacements (~1e-8 m) and velocities (~1e-5 m/s).
DOP853_RTOL = 1e-12
DOP853_ATOL = np.array([1e-20, 1e-20, 1e-20, 1e-17, 1e-17, 1e-17])


# --- tableau ---------------------------------------------------------------------------

def test_rk4_tableau_is_explicit_and_consistent():
    tab = rk4.RK4
    A, b, c = tab.A, tab.b, tab.c
    assert tab.order == 4
    assert A.shape == (4, 4) and b.shape == (4,) and c.shape == (4,)
    assert np.all(np.triu(A) == 0.0)  # explicit: strictly lower triangular
    assert b.sum() == pytest.approx(1.0, abs=TOL_TABLEAU)
    assert c == pytest.approx(A.sum(axis=1), abs=TOL_TABLEAU)  # c_i = sum_j A_ij


@pytest.mark.parametrize(
    ("name", "value", "exact"),
    [
        ("sum b c", lambda A, b, c: b @ c, 1 / 2),
        ("sum b c^2", lambda A, b, c: b @ c**2, 1 / 3),
        ("sum b A c", lambda A, b, c: b @ A @ c, 1 / 6),
        ("sum b c^3", lambda A, b, c: b @ c**3, 1 / 4),
        ("sum b c A c", lambda A, b, c: (b * c) @ A @ c, 1 / 8),
        ("sum b A c^2", lambda A, b, c: b @ A @ c**2, 1 / 12),
        ("sum b A A c", lambda A, b, c: b @ A @ A @ c, 1 / 24),
    ],
)
def test_rk4_tableau_order_conditions(name, value, exact):
    tab = rk4.RK4
    assert value(tab.A, tab.b, tab.c) == pytest.approx(exact, abs=TOL_TABLEAU), name


def test_one_step_equals_the_classical_formula_written_out():
    def f(t, y):
        return np.array([t * y[0] ** 2 - y[0]])

    t, y, h = 0.3, 0.8, 0.1
    k1 = t * y**2 - y
    k2 = (t + h / 2) * (y + h / 2 * k1) ** 2 - (y + h / 2 * k1)
    k3 = (t + h / 2) * (y + h / 2 * k2) ** 2 - (y + h / 2 * k2)
    k4 = (t + h) * (y + h * k3) ** 2 - (y + h * k3)
    expected = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    # Same arithmetic in a different order: a few units of rounding.
    assert rk4.step(f, t, np.array([y]), h)[0] == pytest.approx(expected, rel=1e-14)


def test_integrate_grid_and_time_argument():
    # y' = cos(t) from t0: y = sin(t) - sin(t0); samples at t0 + k*dt.
    t0, dt, n = 0.5, 0.01, 200
    out = rk4.integrate(lambda t, y: np.array([math.cos(t)]), np.array([0.0]), dt, n, t0=t0)
    assert out.shape == (n + 1, 1)
    assert out[0, 0] == 0.0
    t = t0 + dt * np.arange(n + 1)
    # On a pure quadrature RK4 is Simpson's rule: error <= T dt^4 max|f''''| / 2880
    # = 2 * 1e-8 / 2880 = 7e-12.
    assert out[:, 0] == pytest.approx(np.sin(t) - math.sin(t0), abs=7e-12)


def test_integrate_reports_divergence():
    # y' = y^2 from y = 1 blows up at t = 1 (the overflow itself is expected here).
    with pytest.raises(IntegrationError, match="diverged"), np.errstate(over="ignore",
                                                                        invalid="ignore"):
        rk4.integrate(lambda t, y: y**2, np.array([1.0]), 0.05, 100)


def test_progress_callback_every_1000_steps():
    calls: list[int] = []
    rk4.integrate(lambda t, y: -y, np.array([1.0]), 1e-3, 2500, progress=calls.append)
    assert calls == [1000, 2000]


# --- measured order --------------------------------------------------------------------

def _damped_oscillator_error(n_steps: int) -> float:
    omega, zeta, T = 2 * math.pi, 0.05, 3.0
    wd = omega * math.sqrt(1 - zeta**2)

    def f(t, y):
        return np.array([y[1], -2 * zeta * omega * y[1] - omega**2 * y[0]])

    dt = T / n_steps
    out = rk4.integrate(f, np.array([1.0, 0.0]), dt, n_steps)
    t = dt * np.arange(n_steps + 1)
    exact = np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))
    return float(np.max(np.abs(out[:, 0] - exact)))


def test_measured_order_is_four_on_a_damped_oscillator():
    steps = np.array([60, 120, 240, 480])
    errors = np.array([_damped_oscillator_error(int(n)) for n in steps])
    assert np.all(np.diff(errors) < 0)
    slope = np.polyfit(np.log(1.0 / steps), np.log(errors), 1)[0]
    assert 3.8 <= slope <= 4.2


# --- the real model against DOP853 -----------------------------------------------------

def _dop853_x2(params: Parameters, t: np.ndarray, max_step: float) -> np.ndarray:
    c = model.prepare(params)
    sol = scipy.integrate.solve_ivp(
        lambda tt, y: model.rhs(tt, y, c), (0.0, float(t[-1])), np.zeros(6),
        method="DOP853", rtol=DOP853_RTOL, atol=DOP853_ATOL, max_step=max_step, t_eval=t,
    )
    assert sol.success, sol.message
    return sol.y[1]


def _integrated(params: Parameters, settings: SolverSettings
                ) -> tuple[np.ndarray, np.ndarray, object]:
    """The integration of a run itself (before the accelerometer records it): sample times
    [s], states, and its plan."""
    import warnings

    from millvib.errors import ResolutionWarning
    from millvib.integrate import kernels

    with warnings.catch_warnings():  # (no settling part: the recording is not read here)
        warnings.simplefilter("ignore", ResolutionWarning)
        plan = plan_run(params, settings).integration
    assert plan is not None
    states, _ = kernels.integrate_one(model.prepare(params), plan)
    return np.arange(plan.n_steps + 1) * plan.dt_s, states, plan


def test_faulted_model_agrees_with_dop853():
    """de3 at 1000 r/min over 0.02 s, inner pit starting at 220 deg so that it enters the
    load zone (225 deg) after 0.8 ms: outer-pit passages and inner-pit contacts both occur."""
    params = Parameters(fault=CompoundFault.preset("de3"),
                        operation=Operation(speed_rpm=1000.0, inner_fault_start_deg=220.0))
    time, states, plan = _integrated(params, SolverSettings(duration_s=0.02, settle_s=0.0))
    x2 = states[:, 1]
    reference = _dop853_x2(params, time, max_step=plan.max_step_s)
    error = np.max(np.abs(x2 - reference)) / np.max(np.abs(reference))
    # The bearing force is only piecewise smooth (a kink at each outer-pit centre, a jump
    # when the inner pit enters the load zone under a roller), so fixed-step RK4 is of low
    # order across those events; the step from the resolution rule must still meet the
    # project's accuracy target for analysed quantities, 0.5 %.
    assert error < 5e-3


def test_healthy_preloaded_model_agrees_with_dop853_at_fourth_order():
    """Healthy bearing with y0 = 0.002 mm and z0 = 0.1 mm: every roller stays in contact,
    so the force is smooth and RK4 keeps its full order on the real model."""
    params = dataclasses.replace(
        Parameters(fault=CompoundFault.preset("healthy")),
        operation=Operation(speed_rpm=1000.0, preload_y0_mm=0.002, preload_z0_mm=0.1),
    )
    # the step of the former output grid (highest natural period/40), taken as the fixed step
    # of an accelerometer of 1/(4h) samples a second (its internal grid is then h itself)
    h = event_times(params)["highest natural period"] / 40
    low = SolverSettings(duration_s=0.02, settle_s=0.0, sample_rate_hz=1 / (4 * h),
                         bandwidth_hz=1 / (4 * h) / 2.56)
    t_c, s_c, p_c = _integrated(params, dataclasses.replace(low, dt_s=h))
    t_f, s_f, p_f = _integrated(params, dataclasses.replace(low, dt_s=h / 2))
    assert p_c.dt_s == pytest.approx(h, rel=1e-12) and p_f.dt_s == pytest.approx(h / 2, rel=1e-12)
    n = min(t_c.size, (t_f.size + 1) // 2)
    t_c, s_c, t_f, s_f = t_c[:n], s_c[:n], t_f[:2 * n - 1], s_f[:2 * n - 1]
    assert t_f[::2] == pytest.approx(t_c, rel=1e-12, abs=1e-15)

    class _Run:  # the integration's samples, read as the checks below read a run
        def __init__(self, t: np.ndarray, states: np.ndarray) -> None:
            self.time, self._s = t, states

        def state(self, name: str) -> np.ndarray:
            return self._s[:, model.STATE_LABELS.index(name)]

    coarse, fine = _Run(t_c, s_c), _Run(t_f, s_f)
    reference = _dop853_x2(params, fine.time, max_step=h / 2)
    scale = np.max(np.abs(reference))

    # Precondition of smoothness: the contact deformation of every roller stays positive.
    c = model.prepare(params)
    from millvib.bearing import contact, kinematics

    phi = kinematics.roller_angles(fine.time, c.rollers, c.omega_c_rad_s)
    u_mm = (fine.state("x2") - fine.state("x3"))[:, None] * 1e3
    delta = contact.contact_deformation(phi, u_mm, 0.0, 0.0, c.y0_mm, c.z0_mm, c.alpha_rad)
    assert delta.min() > 0.0

    err_coarse = np.max(np.abs(coarse.state("x2") - reference[::2])) / scale
    err_fine = np.max(np.abs(fine.state("x2") - reference)) / scale

    # A priori error of RK4 on the 388 Hz mode, the fastest in x2 (the 688 Hz mode is the
    # chock's alone): per step, the stability polynomial R(i w h) misses exp(i w h) by
    # |R - exp(i w h)|; over n steps the error grows to about n times that.
    w2 = 2 * math.pi * 388.2
    theta = w2 * h / 2
    R = 1 + 1j * theta - theta**2 / 2 - 1j * theta**3 / 6 + theta**4 / 24
    per_step = abs(R - np.exp(1j * theta))
    estimate_fine = (fine.time.size - 1) * per_step  # ~1.6e-6
    assert err_fine < estimate_fine
    # Halving the step divides a fourth-order error by 2^4 = 16; allow +/- 25 %.
    assert 12.0 < err_coarse / err_fine < 20.0


# --- the continuous extension (samples inside a step) -----------------------------------

def test_continuous_extension_ends_on_the_step_and_is_consistent():
    """b_i(1) = b_i (the extension ends on the step's result) and sum_i b_i(theta) = theta
    (it moves a constant derivative exactly), for the classical RK4."""
    tab = rk4.RK4
    for i in range(4):
        assert rk4.dense_weight(tab.dense[i], 1.0) == pytest.approx(tab.b[i], abs=TOL_TABLEAU)
    for theta in (0.0, 0.25, 0.5, 0.9):
        total = sum(rk4.dense_weight(tab.dense[i], theta) for i in range(4))
        assert total == pytest.approx(theta, abs=TOL_TABLEAU)


def _dense_oscillator_error(n_steps: int) -> float:
    """Largest error of the samples halfway inside the steps on the damped oscillator of
    :func:`_damped_oscillator_error` (steps of two output intervals, odd samples read from
    the continuous extension)."""
    from millvib.integrate.plan import RunPlan

    zeta, omega, T = 0.05, 2 * np.pi, 2.0
    wd = omega * math.sqrt(1 - zeta**2)

    def f(t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[1], -2 * zeta * omega * y[1] - omega**2 * y[0]])

    h = T / n_steps
    dt = h / 2
    n_out = 2 * n_steps
    odd = np.arange(1, n_out, 2, dtype=np.int64)
    plan = RunPlan(dt_s=dt, n_steps=n_out, n_settle=0, n_window=n_out, dt_rule_s=dt,
                   rule="test", boundaries=np.arange(n_steps + 1) * h,
                   kinds=np.arange(0, n_out + 1, 2, dtype=np.int64),
                   nudge=np.zeros(n_steps + 1, dtype=bool), dense_samples=odd,
                   dense_steps=(odd - 1) // 2)
    out = rk4.integrate_on(f, np.array([1.0, 0.0]), plan)
    t = odd * dt
    exact = np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))
    return float(np.max(np.abs(out[odd, 0] - exact)))


def test_samples_inside_steps_converge_at_fourth_order():
    """The third-order continuous extension has a local error O(h^4), the order of RK4's
    global error, so the samples inside the steps keep the fourth order."""
    steps = np.array([60, 120, 240, 480])
    errors = np.array([_dense_oscillator_error(int(n)) for n in steps])
    assert np.all(np.diff(errors) < 0)
    slope = np.polyfit(np.log(1.0 / steps), np.log(errors), 1)[0]
    assert 3.7 <= slope <= 4.3, slope
