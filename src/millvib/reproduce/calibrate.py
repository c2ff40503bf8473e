"""The calibration: fit the unknowns to the paper's printed amplitudes.

The misfit of a candidate is the root mean square of log(model / paper) over the printed
amplitudes of Figs. 11-19 and 21 (:data:`~millvib.reproduce.calib_runs.CALIBRATED`), each
measured as the report's claims measure it. The search evaluates the defaults, then a
scrambled Sobol design (:class:`scipy.stats.qmc.Sobol`) over the unit cube of the unknowns
(:mod:`~millvib.reproduce.calib_space`), then polishes the best design point with
:func:`scipy.optimize.least_squares` on the log-ratios (its forward-difference Jacobian
evaluated as one batch); integer unknowns stay at the best design point's value.

Every evaluated candidate is kept in ``DIR/data/calibration_<profile>.nc``, written
atomically after each batch. The search is deterministic, so a rerun (after an interrupt)
asks for the same candidates again and takes the finished ones from that file.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import scipy.optimize
import xarray as xr
from scipy.stats import qmc

from millvib.integrate.plan import NUMERICS_REVISION
from millvib.io import (
    KIND_ATTR,
    SCHEMA_VERSION,
    check_output_path,
    provenance_attrs,
    read_dataset,
    save_figure,
    write_dataset,
)
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce import calib_runs as cr
from millvib.reproduce.calib_space import (
    CalibrationProfile,
    Unknown,
    default_unknowns,
    default_values,
    with_unknowns,
)
from millvib.reproduce.report import Claim
from millvib.reproduce.verdicts import Context

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Forward-difference step of the polish in unit-cube coordinates.
JAC_STEP = 0.02
#: Candidates simulated in one batch (a batch is also how often the store is written).
BATCH = 8
#: Candidates within this rms log-ratio of the best one give the reported ranges.
RANGE_MISFIT = 0.05
#: Version of the stored candidates: 2 since the runs settle as the reproduction's sweeps
#: (the profile's settling time without a horizontal preload, no longer at least 0.3 s).
_FORMAT = 2

Notify = Callable[[str], None]


class _BudgetSpentError(Exception):
    pass


@dataclass
class CalibrationResult:
    """Every candidate evaluated, the best one, and the claims at the defaults and there."""

    profile: CalibrationProfile
    unknowns: tuple[Unknown, ...]
    defaults: tuple[float, ...]  #: the base parameters' values of the unknowns
    keys: tuple[str, ...]  #: the calibrated claims, in order
    targets: tuple[tuple[float, ...], ...]  #: the printed value(s) of each
    values: np.ndarray  #: (candidate, unknown)
    model: np.ndarray  #: (candidate, claim) amplitude [m], NaN for none
    misfit: np.ndarray  #: (candidate,) rms log-ratio
    natural_hz: np.ndarray  #: (candidate, 2) f1, f2
    stages: list[str]
    wall_s: float
    reused: int  #: candidates taken from an earlier run's file
    #: the candidates of the z0 line, in order of z0; a point of it evaluated before (in the
    #: default box its midpoint: the defaults) is among them, though made by another stage
    line: tuple[int, ...] = ()
    default_claims: list[Claim] = field(default_factory=list)
    best_claims: list[Claim] = field(default_factory=list)
    #: The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`).
    kind: ClassVar[str] = "calibration"

    def to_dict(self) -> dict[str, Any]:
        """The calibration part of ``millvib reproduce --calibrate --json``."""
        best = self.best
        return {"profile": self.profile.name, "candidates": len(self.stages),
                "candidates_by_stage": self.stage_counts(),
                "wall_s": self.wall_s, "misfit_default": float(self.misfit[0]),
                "misfit_best": float(self.misfit[best]),
                "best": {u.key: float(v) for u, v in zip(self.unknowns, self.values[best],
                                                          strict=True)}}

    def to_xarray(self) -> xr.Dataset:
        """Every candidate: the unknowns' values, the claims' amplitudes, f1 and f2, the
        misfit (the variables of the calibration's store)."""
        return xr.Dataset(
            {"value": (("candidate", "unknown"), self.values),
             "model": (("candidate", "claim"), self.model, {"units": "m"}),
             "natural_hz": (("candidate", "mode"), self.natural_hz, {"units": "Hz"}),
             "misfit": (("candidate",), self.misfit)},
            coords={"unknown": [u.key for u in self.unknowns], "claim": list(self.keys),
                    "mode": ["f1", "f2"]},
            attrs={"millvib_schema_version": SCHEMA_VERSION, KIND_ATTR: self.kind,
                   "profile": self.profile.name, "stages": ",".join(self.stages)})

    def plot(self, path: str | None = None) -> Figure:
        """The misfit of every candidate and each unknown against it."""
        from millvib.plotting.calibration import plot_calibration

        fig = plot_calibration(self.to_xarray())
        if path is not None:
            save_figure(fig, path)
        return fig

    @property
    def best(self) -> int:
        return int(np.nanargmin(self.misfit))

    def stage_counts(self) -> dict[str, int]:
        """How many candidates each stage evaluated, in the order the stages ran."""
        return dict(Counter(self.stages))

    def ranges(self) -> list[tuple[float, float]]:
        """Per unknown, its range over the candidates within :data:`RANGE_MISFIT` of the
        best misfit."""
        near = self.misfit <= self.misfit[self.best] + RANGE_MISFIT
        return [(float(self.values[near, j].min()), float(self.values[near, j].max()))
                for j in range(len(self.unknowns))]


class Calibrator:
    """Runs the search for one profile, keeping every candidate in ``store``."""

    def __init__(self, base: Parameters, settings: SolverSettings, profile: CalibrationProfile,
                 store: Path | None = None, unknowns: Sequence[Unknown] | None = None,
                 targets: Mapping[str, Sequence[float]] | None = None,
                 notify: Notify | None = None) -> None:
        self.base, self.settings, self.profile = base, settings, profile
        self.unknowns = tuple(default_unknowns(base) if unknowns is None else unknowns)
        self.keys = tuple(u.key for u in self.unknowns)
        given = dict(targets or {})
        self.targets = tuple(tuple(float(v) for v in given.get(r.key, r.value))
                             for r in cr.CALIBRATED)
        self.store, self.notify = store, notify or (lambda message: None)
        self.units: list[np.ndarray] = []
        self.values: list[np.ndarray] = []
        self.model: list[np.ndarray] = []
        self.natural: list[np.ndarray] = []
        self.stages: list[str] = []
        self._cache: dict[bytes, int] = {}
        self._old: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.reused = 0
        self.line: list[int] = []

    # -- candidates ---------------------------------------------------------------------

    def digest(self) -> str:
        """What the stored candidates depend on: the unknowns' box, how the runs are made
        (window, settling, offsets), the base parameters and settings, the calibrated claims;
        not the budget (a candidate is found by its unit-cube point, and the Sobol points of
        a smaller design are the first of a larger one)."""
        runs = {k: v for k, v in asdict(self.profile).items()
                if k in ("window_s", "settle_s", "offsets")}
        text = json.dumps([_FORMAT, NUMERICS_REVISION, [asdict(u) for u in self.unknowns],
                           runs, repr(self.base), repr(self.settings),
                           [r.key for r in cr.CALIBRATED]], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def candidate(self, values: Sequence[float] | np.ndarray) -> cr.Candidate:
        base, aspect = with_unknowns(self.base, self.keys, values)
        return cr.Candidate(base, aspect)

    def _key(self, u: np.ndarray) -> bytes:
        return np.asarray(u, dtype=np.float64).tobytes()

    def run(self, units: Sequence[np.ndarray], stage: str,
            values: Sequence[np.ndarray] | None = None) -> list[int]:
        """The candidates (indices) of the unit-cube points: one evaluated before answers
        for its point; new ones are simulated unless stored, as many as the budget allows
        (else :class:`_BudgetSpentError`) and recorded as made by ``stage``."""
        units = [np.asarray(u, dtype=np.float64) for u in units]
        if values is None:
            values = [np.array([x.value(v) for x, v in zip(self.unknowns, u, strict=True)])
                      for u in units]
        new = [i for i, u in enumerate(units) if self._key(u) not in self._cache]
        spent = sum(s != "z0-line" for s in self.stages)
        if stage != "z0-line" and spent + len(new) > self.profile.budget:
            raise _BudgetSpentError
        for start in range(0, len(new), BATCH):
            part = new[start:start + BATCH]
            todo = [i for i in part if self._key(units[i]) not in self._old]
            ctxs = dict(zip(todo, cr.evaluate([self.candidate(values[i]) for i in todo],
                                              self.settings, self.profile), strict=True))
            for i in part:
                if i in ctxs:
                    model, natural = self._measure(ctxs[i])
                else:
                    model, natural = self._old[self._key(units[i])]
                    self.reused += 1
                self._cache[self._key(units[i])] = len(self.stages)
                self.units.append(units[i])
                self.values.append(np.asarray(values[i], dtype=float))
                self.model.append(model)
                self.natural.append(natural)
                self.stages.append(stage)
            if todo:
                self._save()
                self.notify(f"calibration ({self.profile.name}): {self._count()}, best rms "
                            f"log-ratio {min(self.misfits()):.3f}")
        return [self._cache[self._key(u)] for u in units]

    def _count(self) -> str:
        """Where the search stands, counting what it runs: the design (the defaults and the
        Sobol points, a known number), then the polish (at most ``polish_evals``; it stops
        when it converges, often well before)."""
        design = 1 + self.profile.sobol_points
        done = sum(s in ("default", "sobol") for s in self.stages)
        polish = sum(s == "polish" for s in self.stages)
        if not polish:
            return f"{done}/{design} design candidates"
        return (f"{design} design candidates and {polish} polish candidates (at most "
                f"{self.profile.polish_evals}; the polish stops when it converges)")

    def _measure(self, ctx: Context | None) -> tuple[np.ndarray, np.ndarray]:
        if ctx is None:
            return np.full(len(cr.CALIBRATED), np.nan), np.full(2, np.nan)
        return cr.model_values(ctx), np.array([ctx.modes["f1"], ctx.modes["f2"]])

    def residuals(self, index: int) -> np.ndarray:
        return cr.log_ratios(self.model[index], self.targets)

    def misfits(self) -> list[float]:
        return [float(np.sqrt(np.mean(self.residuals(i) ** 2)))
                for i in range(len(self.stages))]

    # -- store --------------------------------------------------------------------------

    def load(self) -> None:
        """Take the candidates of an earlier run with the same digest from the store."""
        if self.store is None or not self.store.exists():
            return
        try:
            ds = read_dataset(self.store)
            if ds.attrs.get("calibration_digest") == self.digest():
                for u, m, f in zip(ds["unit"].values, ds["model"].values,
                                   ds["natural_hz"].values, strict=True):
                    self._old[self._key(u)] = (np.asarray(m, dtype=float),
                                               np.asarray(f, dtype=float))
            ds.close()
        except Exception:  # an unreadable or foreign file is simply recomputed
            self._old.clear()

    def _save(self) -> None:
        if self.store is None:
            return
        ds = xr.Dataset(
            {"unit": (("candidate", "unknown"), np.stack(self.units)),
             "value": (("candidate", "unknown"), np.stack(self.values)),
             "model": (("candidate", "claim"), np.stack(self.model), {"units": "m"}),
             "natural_hz": (("candidate", "mode"), np.stack(self.natural), {"units": "Hz"}),
             "misfit": (("candidate",), np.array(self.misfits()))},
            coords={"unknown": list(self.keys), "claim": [r.key for r in cr.CALIBRATED],
                    "mode": ["f1", "f2"]},
            attrs={**provenance_attrs(self.base, self.settings),
                   "millvib_kind": "calibration", "calibration_digest": self.digest(),
                   "profile": self.profile.name, "stages": ",".join(self.stages)})
        write_dataset(ds, self.store)

    # -- search -------------------------------------------------------------------------

    def search(self) -> None:
        """Defaults, Sobol design, polish; stops where the budget is spent."""
        d = len(self.unknowns)
        default = np.array(default_values(self.base, self.keys))
        unit0 = np.array([u.unit(v) for u, v in zip(self.unknowns, default, strict=True)])
        self.run([unit0], "default", [default])
        m = max(0, math.floor(math.log2(max(1, self.profile.sobol_points))))
        design = qmc.Sobol(d, scramble=True, seed=self.profile.seed).random_base2(m)
        self.run(list(design[: self.profile.sobol_points]), "sobol")
        if "preload_z0_mm" in self.keys and self.profile.z0_line > 1:
            j = self.keys.index("preload_z0_mm")
            line = [unit0.copy() for _ in range(self.profile.z0_line)]
            for k, u in enumerate(line):
                u[j] = k / (self.profile.z0_line - 1)
            self.line = self.run(
                line, "z0-line", [np.where(np.arange(d) == j, self.unknowns[j].value(u[j]),
                                           default) for u in line])
        free = [j for j, u in enumerate(self.unknowns) if not u.integer]
        if not free or self.profile.polish_evals < len(free) + 1:
            return
        start = self.units[int(np.nanargmin(self.misfits()))].copy()

        def full(x: np.ndarray) -> np.ndarray:
            u = start.copy()
            u[free] = np.clip(x, 0.0, 1.0)
            return u

        def fun(x: np.ndarray) -> np.ndarray:
            return self.residuals(self.run([full(x)], "polish")[0])

        def jac(x: np.ndarray) -> np.ndarray:
            steps = [JAC_STEP if x[k] + JAC_STEP <= 1.0 else -JAC_STEP
                     for k in range(len(free))]
            pts = [full(x)]
            for k, h in enumerate(steps):
                y = x.copy()
                y[k] += h
                pts.append(full(y))
            r = [self.residuals(i) for i in self.run(pts, "polish")]
            return np.stack([(r[k + 1] - r[0]) / h for k, h in enumerate(steps)], axis=1)

        x0 = np.clip(start[free], 1e-6, 1 - 1e-6)
        try:
            scipy.optimize.least_squares(fun, x0, jac=jac, bounds=(0.0, 1.0), method="trf",
                                         xtol=1e-3, ftol=1e-4, max_nfev=100)
        except _BudgetSpentError:
            pass

    def result(self, wall_s: float) -> CalibrationResult:
        return CalibrationResult(
            profile=self.profile, unknowns=self.unknowns,
            defaults=tuple(default_values(self.base, self.keys)),
            keys=tuple(r.key for r in cr.CALIBRATED), targets=self.targets,
            values=np.stack(self.values), model=np.stack(self.model),
            misfit=np.array(self.misfits()), natural_hz=np.stack(self.natural),
            stages=list(self.stages), wall_s=wall_s, reused=self.reused,
            line=tuple(self.line))


def calibrate(base: Parameters, settings: SolverSettings, profile: CalibrationProfile,
              store: Path | None = None, unknowns: Sequence[Unknown] | None = None,
              targets: Mapping[str, Sequence[float]] | None = None,
              notify: Notify | None = None, judge: bool = True) -> CalibrationResult:
    """Fit the unknowns to the printed amplitudes (or to ``targets`` by claim key); with
    ``judge``, rerun the defaults and the best fit with the Fig. 20 series and judge the
    calibrated claims there."""
    start = time.perf_counter()
    if store is not None:  # a foreign file there is refused before any work
        check_output_path(store, "store")
    cal = Calibrator(base, settings, profile, store, unknowns, targets, notify)
    cal.load()
    cal.search()
    res = cal.result(0.0)
    if judge:
        picks = [res.values[0], res.values[res.best]]
        ctxs = cr.evaluate([cal.candidate(v) for v in picks], settings, profile,
                           indicators=True)
        res.default_claims, res.best_claims = (
            [] if c is None else cr.judged_claims(c) for c in ctxs)
    res.wall_s = time.perf_counter() - start
    return res
