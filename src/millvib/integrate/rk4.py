"""The classical fourth-order Runge-Kutta method with a fixed step, written to be read.

A Runge-Kutta method is data (its Butcher tableau) plus a stepping function. The compiled
twin in :mod:`millvib.integrate.kernels` unrolls the same tableau.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
RHS = Callable[[float, Array], Array]


@dataclass(frozen=True)
class ButcherTableau:
    """c (nodes), A (stage coefficients, strictly lower triangular) and b (weights)."""

    c: Array
    A: Array
    b: Array
    order: int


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
)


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
    boundaries: Array,
    kinds: NDArray[np.int64],
    tableau: ButcherTableau = RK4,
    progress: Callable[[int], None] | None = None,
) -> Array:
    """States at the output samples of a grid of step boundaries (see
    :class:`millvib.integrate.plan.RunPlan`): one step from each boundary [s] to the next;
    the state at a boundary of kind k >= 0 is row k of the result. A stage at the start or end
    of a step whose boundary is an event (kind -1) is evaluated ``EVENT_NUDGE`` of the step
    inside it, so it sees the right-hand side of the step's own side of a jump."""
    from millvib.errors import IntegrationError
    from millvib.integrate.plan import EVENT, EVENT_NUDGE

    n_out = int(np.max(kinds)) + 1
    out = np.empty((n_out, len(y0)))
    y = np.asarray(y0, dtype=float)
    if kinds[0] >= 0:
        out[kinds[0]] = y
    for i in range(boundaries.size - 1):
        t, t1 = float(boundaries[i]), float(boundaries[i + 1])
        h = t1 - t
        stages: list[Array] = []
        for s in range(len(tableau.b)):
            yi = y + h * sum((tableau.A[s, j] * stages[j] for j in range(s)), np.zeros_like(y))
            ti = t + tableau.c[s] * h
            if s == 0:
                ti = t + (EVENT_NUDGE * h if kinds[i] == EVENT else 0.0)
            elif tableau.c[s] == 1.0 == tableau.c[-1]:
                ti = t1 - (EVENT_NUDGE * h if kinds[i + 1] == EVENT else 0.0)
            stages.append(f(ti, yi))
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
