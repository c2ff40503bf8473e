"""The engines that integrate a run, by the name ``settings.backend`` gives them.

:data:`ENGINES` maps each backend to an engine (the pattern of scipy's ``solve_ivp``
method table); a run looks its engine up once with :func:`engine` and calls it for what it
needs. Every engine offers the same two jobs:

* ``integrate_one(c, plan, schedule=None, progress=None)``: the states (n_steps + 1, 6)
  [m, m/s] at t_k = k*dt from rest and the bearing force F_b [N] at each sample, at constant
  speed or along a speed ``schedule``; ``progress(k)`` is told the steps done now and then;
* ``map_batch(constants, plans, reduce, threads=None, cancel=None)``: every run from rest,
  each steady window of x2 [m] and a2 [m/s^2] handed to ``reduce(i, x2, a2)``; the
  reductions in input order. A run that diverges raises
  :class:`~millvib.errors.IntegrationError` with ``run_index`` i.

``reference`` is the readable RK4 on the numpy right-hand side (:func:`integrate_reference`,
one run after the other); ``fast`` the compiled twin in :mod:`millvib.integrate.kernels`
(batches on a thread pool; it is imported, and compiled, on first use).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from millvib.errors import IntegrationError, MillvibError
from millvib.integrate import rk4
from millvib.integrate.plan import RunPlan
from millvib.mill import model

Array = NDArray[np.float64]
_T = TypeVar("_T")

#: Samples of the bearing force evaluated at once after a reference run.
FORCE_CHUNK = 20000


def _force_chunked(t: Array, u: Array, c: model.ModelConstants,
                   schedule: model.SpeedSchedule | None, chunk: int = FORCE_CHUNK) -> Array:
    out = np.empty_like(t)
    for i in range(0, t.size, chunk):
        if schedule is None:
            out[i : i + chunk] = model.bearing_force_at(t[i : i + chunk], u[i : i + chunk], c)
        else:
            out[i : i + chunk] = model.bearing_force_at(t[i : i + chunk], u[i : i + chunk], c,
                                                        schedule)
    return out


def integrate_reference(
    c: model.ModelConstants, plan: RunPlan, progress: Callable[[int], None] | None = None,
    schedule: model.SpeedSchedule | None = None,
) -> tuple[Array, Array]:
    """Reference path: readable RK4 on :func:`millvib.mill.model.rhs`, at constant speed or
    along ``schedule``. Returns the states (n_steps + 1, 6) and the bearing force at each
    sample (of a recorded plan: what its accelerometer records of its integration)."""
    if plan.integration is not None:
        from millvib.integrate.accelerometer import record_run

        m = plan.integration.n_steps / max(plan.n_steps, 1)
        cb = None if progress is None else (lambda k: progress(min(plan.n_steps, int(k / m))))
        states_i, force_i = integrate_reference(c, plan.integration, cb, schedule)
        return record_run(plan, states_i, c, force_i)
    def steady(t: float, y: Array) -> Array:
        return model.rhs(t, y, c)

    def along(t: float, y: Array) -> Array:
        return model.rhs(t, y, c, schedule)

    f = steady if schedule is None else along

    if plan.boundaries is None:
        states = rk4.integrate(f, np.zeros(6), plan.dt_s, plan.n_steps, progress=progress)
    else:
        states = rk4.integrate_on(f, np.zeros(6), plan, progress=progress)
    t = np.arange(plan.n_steps + 1, dtype=np.float64) * plan.dt_s
    force = _force_chunked(t, states[:, 1] - states[:, 2], c, schedule)
    return states, force


class Engine(Protocol):
    """What every engine of :data:`ENGINES` offers (see the module docstring)."""

    name: str
    #: whether ``map_batch`` runs its plans as one batch on a thread pool keeping only each
    #: steady window (plans of different settings may share a batch); otherwise it runs one
    #: whole run after the other
    batched: bool

    def integrate_one(self, c: model.ModelConstants, plan: RunPlan,
                      schedule: model.SpeedSchedule | None = None,
                      progress: Callable[[int], None] | None = None) -> tuple[Array, Array]:
        ...

    def map_batch(self, constants: list[model.ModelConstants], plans: list[RunPlan],
                  reduce: Callable[[int, Array, Array], _T], threads: int | None = None,
                  cancel: threading.Event | None = None) -> list[_T]:
        ...


class ReferenceEngine:
    """The readable numpy RK4, one run after the other (``threads`` and ``cancel`` unused)."""

    name = "reference"
    batched = False

    def integrate_one(self, c: model.ModelConstants, plan: RunPlan,
                      schedule: model.SpeedSchedule | None = None,
                      progress: Callable[[int], None] | None = None) -> tuple[Array, Array]:
        return integrate_reference(c, plan, progress, schedule)

    def map_batch(self, constants: list[model.ModelConstants], plans: list[RunPlan],
                  reduce: Callable[[int, Array, Array], _T], threads: int | None = None,
                  cancel: threading.Event | None = None) -> list[_T]:
        out: list[_T] = []
        for c, plan in zip(constants, plans, strict=True):
            try:
                states, force = integrate_reference(c, plan)
            except IntegrationError as exc:
                exc.run_index = len(out)  # as the fast batch names it
                raise
            window = slice(plan.n_settle, plan.n_settle + plan.n_window)
            _, a2, _ = model.accelerations(states[window, :3].T, states[window, 3:].T,
                                           force[window], c)
            out.append(reduce(len(out), states[window, 1], a2))
        return out


class FastEngine:
    """The compiled kernels of :mod:`millvib.integrate.kernels`; batches on a thread pool."""

    name = "fast"
    batched = True

    def integrate_one(self, c: model.ModelConstants, plan: RunPlan,
                      schedule: model.SpeedSchedule | None = None,
                      progress: Callable[[int], None] | None = None) -> tuple[Array, Array]:
        from millvib.integrate import kernels

        return kernels.integrate_one(c, plan, schedule, progress=progress)

    def map_batch(self, constants: list[model.ModelConstants], plans: list[RunPlan],
                  reduce: Callable[[int, Array, Array], _T], threads: int | None = None,
                  cancel: threading.Event | None = None) -> list[_T]:
        from millvib.integrate import kernels

        return kernels.map_batch(constants, plans, reduce, threads=threads, cancel=cancel)


#: The engines by backend name (``settings.backend``).
ENGINES: dict[str, Engine] = {"reference": ReferenceEngine(), "fast": FastEngine()}


def engine(name: object, key: str = "backend") -> Engine:
    """The engine named ``name``; any other name is refused in one line naming ``key``."""
    found = ENGINES.get(name) if isinstance(name, str) else None
    if found is None:
        raise MillvibError(f"{key} = {name!r}: allowed {', '.join(ENGINES)}")
    return found


__all__ = ["ENGINES", "Engine", "FastEngine", "ReferenceEngine", "engine",
           "integrate_reference"]
