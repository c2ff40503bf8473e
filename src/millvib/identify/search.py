"""The search: candidates simulated in batches, a global design, then a local polish.

* :class:`Problem` holds everything one candidate needs (base parameters, the window, the
  analysis settings, the recording's detection levels and noise); :func:`evaluate_points`
  simulates a list of candidates with the batched fast engine
  (:func:`millvib.integrate.kernels.map_batch`, every core; each window resampled to the
  recording's rate, given the recording's noise level, analysed and reduced to its features
  in the worker thread that ran it), or with the reference engine one by one.
* :class:`Evaluator` counts simulations against the budget, keeps every candidate, and sends
  batches to the local pool or to a dask cluster (chunks submitted to the client).
* :func:`global_search`: a coarse scrambled Sobol design (:class:`scipy.stats.qmc.Sobol`)
  over the unit cube of the free parameters, then finer Sobol designs in boxes around its best
  points; :func:`polish`: :func:`scipy.optimize.least_squares` on
  the noise-weighted feature residuals from the best design points, its forward-difference
  Jacobian evaluated as one batch.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import NDArray
from pydantic import ValidationError
from scipy.stats import qmc

from millvib.errors import MillvibError, ResolutionWarning
from millvib.identify import features as ft
from millvib.identify.space import Space, apply
from millvib.parameters import Parameters, SolverSettings

Array = NDArray[np.float64]

#: Share of the budget spent on the global design (the rest polishes).
GLOBAL_SHARE = 0.6
#: Share of the global design spent on its coarse stage; the rest refines boxes around its
#: best points (:func:`global_search`).
COARSE_SHARE = 0.4
#: Boxes the refined stage spreads over, and the fewest points a box gets.
REFINE_BOXES = 4
MIN_BOX = 8
#: The coarse stage has at least 2^this points where the global design allows (below, the
#: coarse points are too few to mark the basins).
MIN_COARSE_LOG2 = 5
#: Forward-difference step of the polish in unit-cube coordinates.
JAC_STEP = 0.02
#: Polish starts: the best candidates more than this far apart (max-norm, unit cube), so that
#: separate basins of the misfit (a large and a small inner pit can both explain part of the
#: spectrum) each get a start.
START_SEPARATION = 0.25
#: ... except the second and third starts, which only need to be more than this far from
#: those before them (a neighbouring, narrow basin).
NEAR_SEPARATION = 0.1
#: Budget a polish start needs; a smaller budget polishes fewer starts.
EVALS_PER_START = 8
#: Candidates per dask task.
DASK_CHUNK = 8
#: The spawn key of the candidates' noise draws (:meth:`Problem.noise`).
NOISE_STREAM = 0x6D696C6C
#: Noise draws a candidate's features are averaged over. Each costs one analysis, and the
#: analyses hold the interpreter while the other runs of a batch integrate: four draws more
#: than doubled the time of the 9-case verification grid (over 24 min against 11.6), so a
#: candidate carries one draw, as the residuals' scale assumes.
NOISE_DRAWS = 1


@dataclass(frozen=True)
class Problem:
    """One fit: how to turn free-parameter values into a feature vector."""

    base: Parameters
    keys: tuple[str, ...]
    settings: SolverSettings  #: its steady window is n_samples / fs_hz long
    analysis: ft.WindowAnalysis
    n_samples: int
    levels: Array  #: detection levels of the recording's line features
    names: tuple[str, ...]  #: feature names
    noise_std: float  #: recording noise level [unit]
    seed: int = 0  #: seeds the noise draw added to every candidate's window

    def params_of(self, theta: Array) -> Parameters | None:
        """Parameters of one candidate, or None where the values do not make a valid
        bearing (an inner pit longer than the roller)."""
        try:
            return apply(self.base, self.keys, [float(v) for v in theta])
        except (ValidationError, MillvibError, ValueError):
            return None

    def noise(self) -> Array:
        """The :data:`NOISE_DRAWS` noise draws of unit std (rows) added (times
        ``noise_std``) to every candidate's window: the same for every candidate of one
        ``seed``, from a stream of their own (a seed sequence with a spawn key of millvib's),
        so that they are never a plain ``default_rng(seed)`` stream a recording's noise may
        have come from."""
        seq = np.random.SeedSequence(self.seed, spawn_key=(NOISE_STREAM,))
        return np.random.default_rng(seq).standard_normal((NOISE_DRAWS, self.n_samples))

    def reduce(self, x2: Array, a2: Array, dt_s: float, noise: Array) -> Array:
        """The candidate's features: the mean of those of its window with each noise draw
        added (:mod:`millvib.identify.features`)."""
        q = ft.quantity_of(x2, a2, dt_s, self.analysis.quantity)
        x = ft.to_recording_rate(q, dt_s, self.analysis.fs_hz, self.n_samples)
        return np.mean([ft.feature_vector(self.analysis.analyse(x + self.noise_std * row),
                                          self.levels, self.names) for row in noise], axis=0)


def evaluate_points(problem: Problem, thetas: list[Array], threads: int | None = None
                    ) -> list[Array]:
    """Feature vectors of the candidates (NaN for invalid values); one simulation each."""
    from millvib.integrate.engines import engine
    from millvib.mill import model
    from millvib.simulate import plan_run

    noise = problem.noise()
    nan = np.full(len(problem.names), np.nan)
    params = [problem.params_of(t) for t in thetas]
    valid = [i for i, p in enumerate(params) if p is not None]
    out = [nan] * len(thetas)
    pts: list[Parameters] = [params[i] for i in valid]  # type: ignore[misc]
    with warnings.catch_warnings():
        # the fit's common step may be coarser than the rule for a pit below the resolved
        # size (see millvib.identify.core._fit_step); such a pit's response is small
        warnings.simplefilter("ignore", ResolutionWarning)
        plans = [plan_run(p, problem.settings) for p in pts]
    res = engine(problem.settings.backend, "settings.backend").map_batch(
        [model.prepare(p) for p in pts], plans,
        lambda i, x2, a2: problem.reduce(x2, a2, plans[i].dt_s, noise), threads=threads)
    for i, f in zip(valid, res, strict=True):
        out[i] = f
    return out


def _evaluate_chunk(problem: Problem, thetas: list[Array]) -> list[Array]:
    """A dask task: one chunk of candidates on one worker thread."""
    return evaluate_points(problem, thetas, threads=1)


class BudgetSpentError(Exception):
    """Raised inside the polish when the budget of simulations is used up."""


@dataclass
class Evaluator:
    """Evaluates candidates in batches, counts them against ``budget`` and keeps them all."""

    problem: Problem
    space: Space
    target: Array  #: the recording's features
    sigma: Array  #: noise level of each residual
    budget: int
    client: Any = None  #: a dask.distributed Client, or None for the local cores
    threads: int | None = None
    progress: Callable[[int, int], None] | None = None
    units: list[Array] = dataclasses.field(default_factory=list)
    thetas: list[Array] = dataclasses.field(default_factory=list)
    feats: list[Array] = dataclasses.field(default_factory=list)
    stages: list[str] = dataclasses.field(default_factory=list)
    #: row of each unit-cube point that :meth:`run` evaluated (by its bytes); rows appended
    #: by other means (another realisation of a point: window phase, finer step) stay out
    _index: dict[bytes, int] = dataclasses.field(default_factory=dict, init=False,
                                                 repr=False)

    def __post_init__(self) -> None:
        for k, u in enumerate(self.units):
            self._index.setdefault(np.asarray(u, dtype=np.float64).tobytes(), k)

    @property
    def count(self) -> int:
        return len(self.units)

    @property
    def left(self) -> int:
        return self.budget - self.count

    def residuals(self, f: Array) -> Array:
        """Noise-weighted residuals; those of the envelope features less their weighted
        mean: the gain of the sensor and the DAQ in the demodulation band is not known (an
        anti-alias filter, a mounting resonance), so only the envelope lines' pattern, not
        their common level, is fitted."""
        r = (f - self.target) / self.sigma
        env = self.envelope
        if env.any():
            w = 1.0 / self.sigma[env] ** 2
            offset = np.sum(w * (f[env] - self.target[env])) / np.sum(w)
            r[env] = (f[env] - self.target[env] - offset) / self.sigma[env]
        return r

    @property
    def envelope(self) -> NDArray[np.bool_]:
        return np.array([n.startswith("envelope:") for n in self.problem.names])

    def cost(self, f: Array) -> float:
        """Sum of squared noise-weighted residuals (inf for an invalid candidate)."""
        r = self.residuals(f)
        return float(np.sum(r * r)) if np.all(np.isfinite(r)) else math.inf

    def run(self, units: Array, stage: str) -> list[Array]:
        """Evaluate the unit-cube points (in order, as many as the budget allows); their
        features. A point evaluated before (a polish starting at a design point) is taken
        from the candidates kept, without a simulation or a budget unit."""
        units = np.atleast_2d(np.asarray(units, dtype=np.float64))
        fresh: dict[bytes, Array] = {}
        take = 0  # rows answered: known ones, and new ones while the budget lasts
        for u in units:
            key = u.tobytes()
            if key not in self._index and key not in fresh:
                if len(fresh) >= self.left:
                    break
                fresh[key] = u
            take += 1
        if take == 0:
            raise BudgetSpentError
        if fresh:
            new = np.array(list(fresh.values()))
            thetas = [t for t in self.space.from_unit(new)]
            if self.client is None:
                feats = evaluate_points(self.problem, thetas, self.threads)
            else:
                futures = [self.client.submit(_evaluate_chunk, self.problem,
                                              thetas[k:k + DASK_CHUNK], pure=False)
                           for k in range(0, len(thetas), DASK_CHUNK)]
                feats = [f for fut in futures for f in fut.result()]
            for u, t, f in zip(new, thetas, feats, strict=True):
                self._index[u.tobytes()] = len(self.units)
                self.units.append(u)
                self.thetas.append(t)
                self.feats.append(f)
                self.stages.append(stage)
            if self.progress is not None:
                self.progress(self.count, self.budget)
        return [self.feats[self._index[u.tobytes()]] for u in units[:take]]

    def costs(self) -> Array:
        return np.array([self.cost(f) for f in self.feats])


def _sobol(d: int, n: int, seed: int) -> Array:
    """The first ``n`` points of a scrambled Sobol sequence in d dimensions (drawn as the
    next power of two, so the sequence keeps its balance)."""
    m = max(0, math.ceil(math.log2(max(n, 1))))
    return np.asarray(qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(m)[:n])


def separated(ev: Evaluator, costs: Array, order: NDArray[np.intp], count: int,
              gap: Callable[[int], float]) -> list[int]:
    """Indices of the candidates ``order`` (best first) each at least ``gap(k)`` from every
    one chosen before it (max-norm, unit cube; k: how many are chosen so far), at most
    ``count``; the first invalid one (infinite cost) ends the list."""
    chosen: list[int] = []
    for i in order:
        if len(chosen) >= count or not math.isfinite(costs[i]):
            break
        if all(np.max(np.abs(ev.units[i] - ev.units[c])) >= gap(len(chosen)) for c in chosen):
            chosen.append(int(i))
    return chosen


def global_search(ev: Evaluator, n: int, seed: int) -> None:
    """About ``n`` simulations in two stages, each one batch.

    1. Coarse: a scrambled Sobol design of 2^m points, the largest power of two below
       :data:`COARSE_SHARE` * n (at least 2^:data:`MIN_COARSE_LOG2` where n allows), plus
       the lower corner of the bounds (for the default sizes: no pit at all, so a healthy
       recording finds its answer exactly).
    2. Refined: the rest, split over boxes (at most :data:`REFINE_BOXES`, each of at least
       :data:`MIN_BOX` points) around the best coarse points at least one coarse spacing
       h = 2^(-m/d) apart; each box spans +/- h (shifted to stay inside the cube) and gets
       its own scrambled Sobol design.

    The misfit has narrow basins (a smaller and a larger inner pit can each explain part of
    the spectrum, and the true one holds only a few per cent of the area's range), which the
    coarse design straddles; its best points mark the neighbourhoods, and a box of k points
    resolves its neighbourhood sqrt(k)/2 times finer in each coordinate (for d = 2). What the
    stages leave of ``n`` goes to the polish."""
    d = ev.space.dim
    start = ev.count
    top = max(1, math.floor(math.log2(max(n - 1, 2))))
    m = max(min(MIN_COARSE_LOG2, top),
            math.floor(math.log2(max(COARSE_SHARE * n - 1, 2))))
    ev.run(np.vstack([np.zeros((1, d)), _sobol(d, 2 ** m, seed)]), "sobol")
    left = n - (ev.count - start)
    h = 2.0 ** (-m / d)
    costs, coarse = ev.costs(), np.arange(start, ev.count)
    centres = separated(ev, costs, coarse[np.argsort(costs[coarse], kind="stable")],
                        min(REFINE_BOXES, left // MIN_BOX), lambda k: h)
    if not centres:
        return  # what is left goes to the polish
    side = min(1.0, 2.0 * h)
    boxes = []
    for k, c in enumerate(centres):
        share = left // len(centres) + (1 if k < left % len(centres) else 0)
        lo = np.clip(ev.units[c] - 0.5 * side, 0.0, 1.0 - side)
        boxes.append(lo + side * _sobol(d, share, seed + 1 + k))
    ev.run(np.vstack(boxes), "refine")


def polish(ev: Evaluator, starts: int = 6) -> Array | None:
    """Least-squares polish from the ``starts`` best candidates so far (each more than
    :data:`START_SEPARATION` from those before it, the second and third more than
    :data:`NEAR_SEPARATION`; fewer when the budget left is short), then on from the best
    point found, until the budget is spent; returns the Jacobian (residuals per unit-cube
    coordinate) at the best point found, or None when the budget left no room for one."""
    d = ev.space.dim
    best_jac: dict[str, Any] = {}

    def fun(u: Array) -> Array:
        f = ev.run(u[None, :], "polish")[0]
        r = ev.residuals(f)
        return np.where(np.isfinite(r), r, 1e3)

    def jac(u: Array) -> Array:
        base = fun(u)  # evaluated by least_squares just before: kept, not simulated again
        steps = np.where(u + JAC_STEP <= 1.0, JAC_STEP, -JAC_STEP)
        pts = np.repeat(u[None, :], d, axis=0) + np.diag(steps)
        fs = ev.run(pts, "jacobian")
        cols = [(np.where(np.isfinite(ev.residuals(f)), ev.residuals(f), 1e3) - base)
                / steps[k] for k, f in enumerate(fs)]
        j = np.column_stack(cols)
        best_jac.update(u=u.copy(), j=j)
        return j

    starts = max(1, min(starts, ev.left // EVALS_PER_START))
    costs = ev.costs()
    # more than the separation apart (the float just above it, as "at least")
    chosen = [ev.units[i] for i in separated(
        ev, costs, np.argsort(costs), starts,
        lambda k: math.nextafter(NEAR_SEPARATION if k < 3 else START_SEPARATION, math.inf))]
    # where the budget allows, a last part polishes on from the best point found (which a
    # start's share may have left short of its minimum); else the last start takes the rest
    parts = len(chosen) + (1 if ev.left >= (len(chosen) + 1) * EVALS_PER_START else 0)
    for k in range(parts):
        if k < len(chosen):
            u0 = chosen[k]
        else:
            u0 = ev.units[int(np.argmin(ev.costs()))]
        share = ev.left if k == parts - 1 else ev.left // (parts - k)
        if share < d + 2:
            break
        nfev = max(1, share // (d + 2))
        try:
            scipy.optimize.least_squares(fun, np.clip(u0, 0, 1), jac=jac, bounds=(0.0, 1.0),
                                         method="trf", max_nfev=nfev, x_scale=1.0,
                                         diff_step=None, xtol=1e-3, ftol=1e-4)
        except BudgetSpentError:
            break
    # Jacobian at the best point: reuse the last one computed there, else compute if possible
    costs = ev.costs()
    best = ev.units[int(np.argmin(costs))]
    if best_jac and np.allclose(best_jac["u"], best):
        return np.asarray(best_jac["j"])
    if ev.left >= d:
        steps = np.where(best + JAC_STEP <= 1.0, JAC_STEP, -JAC_STEP)
        pts = np.repeat(best[None, :], d, axis=0) + np.diag(steps)
        fs = ev.run(pts, "jacobian")
        r0 = ev.residuals(ev.feats[int(np.argmin(costs))])
        return np.column_stack([(ev.residuals(f) - r0) / steps[k] for k, f in enumerate(fs)])
    return None
