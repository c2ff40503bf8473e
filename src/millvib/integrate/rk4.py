"""The classical fourth-order Runge-Kutta method with a fixed step, written to be read.

A Runge-Kutta method is data (its Butcher tableau) plus a stepping function. The compiled
twin in :mod:`millvib.integrate.kernels` unrolls the same tableau.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from millvib.integrate.plan import RunPlan

Array = NDArray[np.float64]
RHS = Callable[[float, Array], Array]


@dataclass(frozen=True)
class ButcherTableau:
    """c (nodes), A (stage coefficients, strictly lower triangular) and b (weights); ``dense``
    the continuous extension: y(t + theta*h) = y + h*sum_i b_i(theta)*k_i with
    b_i(theta) = sum_p dense[i, p]*theta^(p+1) (Horner in theta), so b_i(1) = b_i."""

    c: Array
    A: Array
    b: Array
    order: int
    dense: Array


#: The classical RK4 tableau.
RK4 = ButcherTableau(
    c=np.array([0.0, 0.5, 0.5, 1.0]),
    A=np.array(
        [
            [0.0, 0.0, 0.0, 0.0],
            [0.5, 0.0, 0.0, 0.0],
            [0.0, 0.5, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    ),
    b=np.array([1.0, 2.0, 2.0, 1.0]) / 6.0,
    order=4,
    # the third-order continuous extension of the classical RK4 (Hairer, Norsett and Wanner,
    # Solving ODEs I, sec. II.6): b1 = theta - 3/2 theta^2 + 2/3 theta^3, b2 = b3 = theta^2 -
    # 2/3 theta^3, b4 = -1/2 theta^2 + 2/3 theta^3
    dense=np.array(
        [
            [1.0, -1.5, 2.0 / 3.0],
            [0.0, 1.0, -2.0 / 3.0],
            [0.0, 1.0, -2.0 / 3.0],
            [0.0, -0.5, 2.0 / 3.0],
        ]
    ),
)


def dense_weight(coefficients: Array, theta: float) -> float:
    """b_i(theta) of one row of :attr:`ButcherTableau.dense`, by Horner's rule (the compiled
    engine repeats these operations)."""
    acc = 0.0
    for d in coefficients[::-1]:
        acc = acc * theta + float(d)
    return acc * theta


def step(f: RHS, t: float, y: Array, dt: float, tableau: ButcherTableau = RK4) -> Array:
    """One explicit Runge-Kutta step of size ``dt`` from (t, y)."""
    stages: list[Array] = []
    for i in range(len(tableau.b)):
        yi = y + dt * sum((tableau.A[i, j] * stages[j] for j in range(i)), np.zeros_like(y))
        stages.append(f(t + tableau.c[i] * dt, yi))
    return y + dt * sum((bi * ki for bi, ki in zip(tableau.b, stages, strict=True)),
                        np.zeros_like(y))


def integrate(
    f: RHS,
    y0: Array,
    dt: float,
    n_steps: int,
    t0: float = 0.0,
    tableau: ButcherTableau = RK4,
    progress: Callable[[int], None] | None = None,
) -> Array:
    """States at t0 + k*dt for k = 0..n_steps, shape (n_steps + 1, len(y0)).

    Times are computed as t0 + k*dt (no accumulated round-off). ``progress(k)`` is called
    every 1000 steps if given. A non-finite state stops the integration with
    :class:`~millvib.errors.IntegrationError`.
    """
    from millvib.errors import IntegrationError

    out = np.empty((n_steps + 1, len(y0)))
    out[0] = y0
    y = np.asarray(y0, dtype=float)
    for k in range(n_steps):
        y = step(f, t0 + k * dt, y, dt, tableau)
        if not np.all(np.isfinite(y)):
            raise IntegrationError(
                f"integration diverged at t = {t0 + (k + 1) * dt:.6g} s (state {y.tolist()}); "
                "try a smaller dt_s"
            )
        out[k + 1] = y
        if progress is not None and (k + 1) % 1000 == 0:
            progress(k + 1)
    return out


def integrate_on(
    f: RHS,
    y0: Array,
    plan: RunPlan,
    tableau: ButcherTableau = RK4,
    progress: Callable[[int], None] | None = None,
) -> Array:
    """States at the output samples of a plan with step boundaries (see
    :class:`millvib.integrate.plan.RunPlan`): one step from each boundary [s] to the next;
    row k of the result is the state at sample k, at a boundary of kind k or, for a sample
    inside a step, from the step's continuous extension (:attr:`ButcherTableau.dense`) at
    theta = (k*dt - t)/h. A stage at the start or end of a step whose boundary is on an event
    (``nudge``) is evaluated ``EVENT_NUDGE`` of the step inside it, so it sees the right-hand
    side of the step's own side of a jump."""
    from millvib.errors import IntegrationError
    from millvib.integrate.plan import EVENT_NUDGE

    boundaries, kinds, nudge, dense_steps, dense_samples = plan.grid_arrays()
    out = np.empty((plan.n_steps + 1, len(y0)))
    y = np.asarray(y0, dtype=float)
    if kinds[0] >= 0:
        out[kinds[0]] = y
    j = 0
    for i in range(boundaries.size - 1):
        t, t1 = float(boundaries[i]), float(boundaries[i + 1])
        h = t1 - t
        stages: list[Array] = []
        for s in range(len(tableau.b)):
            yi = y + h * sum((tableau.A[s, m] * stages[m] for m in range(s)), np.zeros_like(y))
            ti = t + tableau.c[s] * h
            if s == 0:
                ti = t + (EVENT_NUDGE * h if nudge[i] else 0.0)
            elif tableau.c[s] == 1.0 == tableau.c[-1]:
                ti = t1 - (EVENT_NUDGE * h if nudge[i + 1] else 0.0)
            stages.append(f(ti, yi))
        while j < dense_steps.size and dense_steps[j] == i:
            theta = (float(dense_samples[j]) * plan.dt_s - t) / h
            out[dense_samples[j]] = y + h * sum(
                (dense_weight(tableau.dense[s], theta) * stages[s] for s in range(len(stages))),
                np.zeros_like(y))
            j += 1
        y = y + h * sum((bi * ki for bi, ki in zip(tableau.b, stages, strict=True)),
                        np.zeros_like(y))
        if not np.all(np.isfinite(y)):
            raise IntegrationError(
                f"integration diverged at t = {t1:.6g} s (state {y.tolist()}); "
                "try a smaller dt_s"
            )
        k = int(kinds[i + 1])
        if k >= 0:
            out[k] = y
            if progress is not None and k % 1000 == 0:
                progress(k)
    return out
