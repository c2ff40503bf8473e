"""After the search: the best candidate looked at again, with simulations of its own.

- :func:`phase_features`: its features at other window phases and noise realisations, and
  on a finer step (the scatter of one candidate, added to the recording's noise);
- :func:`nuisance_ranges`: where the estimate moves when the pit aspect a/b held fixed is
  elsewhere in its plausible range;
- :func:`analyse_best`: the analysis of its window, for the result's views.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np

from millvib.errors import MillvibError, ResolutionWarning
from millvib.identify import features as ft
from millvib.identify.search import Evaluator, Problem, evaluate_points
from millvib.identify.space import apply, base_aspect

#: Step of the discretisation check, relative to the fit's step.
FINE_STEP = 0.5
#: The pit aspect a/b held fixed (not free) is known only to within this factor either way:
#: the ranges of the free parameters include where the estimate moves over that range.
NUISANCE_ASPECT_FACTOR = 1.25
#: Window phases tried at the best candidate (:func:`millvib.identify.uncertainty.assess`).
PHASES = 6


def nuisance_ranges(ev: Evaluator, problem: Problem, jac: np.ndarray | None, best: int
                     ) -> list[np.ndarray]:
    """Where the estimate moves when a parameter held fixed but not known is elsewhere in
    its plausible range: the pit aspect a/b (when the inner area is free and the aspect is
    not) at the config's value divided and multiplied by :data:`NUISANCE_ASPECT_FACTOR`.
    The best candidate is simulated at each (two simulations beyond the budget) and the
    change of its residuals projected through the Jacobian, du = -pinv(J) dr, as for the
    window phases; returns the shifted estimates (physical units), empty without a usable
    Jacobian or when the aspect is free."""
    keys = problem.keys
    if "inner_area_mm2" not in keys or "inner_aspect" in keys or jac is None or not np.all(
            np.isfinite(jac)):
        return []
    theta = ev.thetas[best]
    a0 = base_aspect(problem.base)
    r0 = ev.residuals(ev.feats[best])
    pinv = np.linalg.pinv(jac)
    out = []
    for aspect in (a0 / NUISANCE_ASPECT_FACTOR, a0 * NUISANCE_ASPECT_FACTOR):
        try:
            base = apply(problem.base, ("inner_aspect",), (aspect,))
        except (MillvibError, ValueError):  # a pit longer than the roller
            continue
        f = evaluate_points(dataclasses.replace(problem, base=base), [theta], ev.threads)[0]
        if not np.all(np.isfinite(f)):
            continue
        du = -pinv @ (ev.residuals(f) - r0)
        out.append(ev.space.from_unit(np.clip(ev.units[best] + du, 0.0, 1.0))[0])
    return out


def phase_features(ev: Evaluator, best: int, count: int) -> np.ndarray | None:
    """Features of the best candidate with its window started later by fractions of a
    shaft revolution (golden-ratio steps: cage and inner ring at other phases) and another
    realisation of the added noise, and once on a :data:`FINE_STEP` times finer step (the
    fit's discretisation error, which the recording does not share). These are
    simulations and count against the budget (stage "phase")."""
    if count < 1:
        return None
    from millvib.operating import settling_time

    pr = ev.problem
    p = pr.params_of(ev.thetas[best])
    if p is None:
        return None
    rev = 60.0 / p.operation.speed_rpm
    settle = settling_time(p)
    out = []
    for j in range(1, count + 1):
        shift = rev * ((j * 0.6180339887498949) % 1.0)
        st = dataclasses.replace(pr.settings, settle_s=settle + shift)
        f = evaluate_points(dataclasses.replace(pr, settings=st, seed=pr.seed + j),
                            [ev.thetas[best]], ev.threads)[0]
        ev.units.append(ev.units[best])
        ev.thetas.append(ev.thetas[best])
        ev.feats.append(f)
        ev.stages.append("phase")
        out.append(f)
    # the fit's own discretisation: the same candidate on a finer step
    st = dataclasses.replace(pr.settings, dt_s=FINE_STEP * (pr.settings.dt_s or 0.0))
    out.append(evaluate_points(dataclasses.replace(pr, settings=st), [ev.thetas[best]],
                               ev.threads)[0])
    ev.units.append(ev.units[best])
    ev.thetas.append(ev.thetas[best])
    ev.feats.append(out[-1])
    ev.stages.append("fine step")
    if ev.progress is not None:
        ev.progress(ev.count, ev.budget)
    return np.array(out)


def analyse_best(problem: Problem, theta: np.ndarray) -> Any:
    """Analysis of the best candidate's window (one more simulation, for the views)."""
    from millvib.integrate import kernels
    from millvib.mill import model
    from millvib.simulate import plan_run

    p = problem.params_of(theta)
    if p is None:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResolutionWarning)  # see _fit_step
        plan = plan_run(p, problem.settings)
    noise = problem.noise()

    def reduce(_: int, x2: np.ndarray, a2: np.ndarray) -> Any:
        q = ft.quantity_of(x2, a2, plan.dt_s, problem.analysis.quantity)
        x = ft.to_recording_rate(q, plan.dt_s, problem.analysis.fs_hz, problem.n_samples)
        return problem.analysis.analyse(x + problem.noise_std * noise[0])

    return kernels.map_batch([model.prepare(p)], [plan], reduce, threads=1)[0]
