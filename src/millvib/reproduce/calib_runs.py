"""The runs one calibration candidate needs, and what the claims measure on them.

A candidate is the base parameters with the unknowns set (:mod:`millvib.reproduce.calib_space`).
It is simulated only where the calibrated claims look: each waterfall series (``in4``,
``in6``, ``de1``, ``de3``, ``de6``) at the speeds where the lines those claims name cross the
candidate's own natural frequencies (and at the speeds they are printed at, 2300 r/min), and
the Fig. 21 design at the roller counts the paper prints. The results are laid out as the
reproduction's sweeps (:func:`millvib.sweep.assemble`), so that the claims are measured and
judged by the same code as the report's table (:func:`measured_amplitude`, :data:`RULES`).
The runs of a batch of candidates go to the fast engine as one batch on every core.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from millvib.errors import IntegrationError, ResolutionWarning
from millvib.integrate.engines import engine
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce.calib_space import CalibrationProfile, fault
from millvib.reproduce.claims import RULES, measured_amplitude
from millvib.reproduce.measures import source_slopes
from millvib.reproduce.paper_values import BY_KEY, PAPER_CLAIMS, PaperValue
from millvib.reproduce.report import Claim
from millvib.reproduce.results import (
    FULL,
    SPEED_RANGE,
    WATERFALL_MAX_HZ,
    Reproduction,
    settle_for,
)
from millvib.reproduce.verdicts import Context
from millvib.simulate import PointResult, natural_frequencies, run_many
from millvib.sweep import SweepSpec, assemble, make_spec, plan_sweep
from millvib.sweep.run import conform

#: The claims the calibration fits: every printed amplitude (Figs. 11-19 and 21).
CALIBRATED: tuple[PaperValue, ...] = tuple(r for r in PAPER_CLAIMS if r.rule in ("ratio",
                                                                                 "either"))
#: Further claims its runs judge at the defaults and at the best fit (Fig. 20 needs the
#: indicator series, run only for those two).
ALSO_JUDGED = ("fig13-3x-largest", "fig14-inner", "fig19-3x-largest", "fig20-peak",
               "fig20-rms", "fig20-crest", "fig20-kurtosis")
#: Log-ratio given to a printed amplitude the candidate gives none for (a factor 100).
MISSING_LOG_RATIO = math.log(100.0)
#: The Fig. 21 contact angle: the largest of the reproduction's design grid [deg].
DESIGN_ANGLE_DEG = float(FULL.design_angles_deg[-1])
#: Steady window of the 100 r/min runs (Figs. 20-21): as the reproduction's [s].
SLOW_WINDOW_S = 1.2


def series_names(rows: Sequence[PaperValue] = CALIBRATED) -> list[str]:
    """The waterfall series the rows measure on, in order."""
    return list(dict.fromkeys(str(r.at("series")) for r in rows
                              if any(k == "series" for k, _ in r.on)))


def crossing_speeds(rows: Sequence[PaperValue], series: str, modes: Mapping[str, float],
                    slopes: Mapping[str, float], offsets: Sequence[float]) -> list[float]:
    """Speeds [r/min] at which ``series`` is run: each crossing of a line that a row on it
    names with the mode it names, times (1 + offset) for each offset, and each printed speed
    (no offsets), all within the paper's speed range."""
    speeds: list[float] = []
    for r in rows:
        if dict(r.on).get("series") != series:
            continue
        if r.measure == "harmonic_amplitudes":
            speeds.append(float(r.at("speed_rpm")))
            continue
        mode = modes[str(r.at("mode"))]
        if r.measure == "resonance":
            crossings = [mode / (slopes[str(r.at("source"))] * int(r.at("harmonic")))]
        else:
            source = dict(r.on).get("source")
            crossings = [mode / slopes[s] for s in
                         ([str(source)] if source is not None else ["BPFO", "BPFI"])]
        speeds += [c * (1.0 + o) for c in crossings for o in offsets]
    lo, hi = SPEED_RANGE
    return sorted({round(s, 6) for s in speeds if lo <= s <= hi})


@dataclass(frozen=True)
class Candidate:
    """Base parameters with the preloads (and rows) set, and the pit aspect a/b."""

    base: Parameters
    aspect: float


def candidate_specs(c: Candidate, settings: SolverSettings, profile: CalibrationProfile,
                    indicators: bool = False, rows: Sequence[PaperValue] = CALIBRATED
                    ) -> dict[str, SweepSpec]:
    """The small sweeps of one candidate, by the names the reproduction gives its sweeps."""
    f1, f2, _ = natural_frequencies(c.base)
    modes, slopes = {"f1": float(f1), "f2": float(f2)}, source_slopes(c.base.bearing)
    # settled as the reproduction settles its sweeps of the same parameters
    settle = settle_for(c.base, profile.settle_s)
    specs = {}
    for s in series_names(rows):
        speeds = crossing_speeds(rows, s, modes, slopes, profile.offsets)
        specs[f"waterfall_{s}"] = make_spec(
            c.base.with_fault(fault(s, c.aspect)), settings, {"speed_rpm": speeds},
            WATERFALL_MAX_HZ, kind="waterfall", duration_s=settle + profile.window_s,
            settle_s=settle)
    slow = c.base.with_speed(100.0)
    slow_settle = settle_for(slow, 0.3)
    timing = {"kind": "design", "duration_s": slow_settle + SLOW_WINDOW_S,
              "settle_s": slow_settle}
    z = [int(r.at("rollers")) for r in rows if r.measure == "design_p2p"]
    if z:
        specs["design"] = make_spec(slow.with_fault(fault("de1", c.aspect)), settings,
                                    {"rollers": z, "contact_angle_deg": [DESIGN_ANGLE_DEG]},
                                    WATERFALL_MAX_HZ, **timing)  # type: ignore[arg-type]
    if indicators:
        specs["indicators"] = make_spec(
            slow, settings, {"severity": [fault(f"de{i}", c.aspect) for i in range(1, 7)]},
            WATERFALL_MAX_HZ, **{**timing, "kind": "indicators"})  # type: ignore[arg-type]
    return specs


def run_specs(specs: Sequence[SweepSpec], threads: int | None = None) -> list[xr.Dataset]:
    """Run the points of all ``specs`` (the fast engine: as one batch) and assemble each."""
    if not specs:
        return []
    with warnings.catch_warnings():
        # a pit below the resolved size at a high speed: its response is small either way
        warnings.simplefilter("ignore", ResolutionWarning)
        plans = [plan_sweep(s) for s in specs]
    flat = [(k, i) for k, p in enumerate(plans) for i in range(p.spec.size)]
    if all(engine(s.settings.backend, "settings.backend").batched for s in specs):
        out = run_many([plans[k].points[i] for k, i in flat], specs[0].settings,
                       [plans[k].request_max_hz for k, _ in flat], threads,
                       plans=[plans[k].plans[i] for k, i in flat])
    else:
        out = [r for p in plans for r in run_many(list(p.points), p.spec.settings,
                                                   p.request_max_hz)]
    done: list[list[PointResult]] = [[] for _ in plans]
    for (k, i), r in zip(flat, out, strict=True):
        done[k].append(conform(r, plans[k], i))
    return [assemble(p, rs) for p, rs in zip(plans, done, strict=True)]


def context(c: Candidate, settings: SolverSettings, sweeps: dict[str, xr.Dataset]) -> Context:
    """What the claims' rules measure on: the candidate's sweeps and natural frequencies."""
    from millvib.reproduce.results import QUICK

    f1, f2, _ = natural_frequencies(c.base)
    # the rules read the base parameters and the sweeps; the profile is only a placeholder
    rep = Reproduction(out_dir=Path("."), profile=QUICK, base=c.base, settings=settings,
                       sweeps=sweeps)
    return Context(rep, modes={"f1": float(f1), "f2": float(f2)})


def model_values(ctx: Context, rows: Sequence[PaperValue] = CALIBRATED) -> np.ndarray:
    """The amplitude [m] each calibrated row measures on a candidate (NaN for none)."""
    out = []
    for r in rows:
        v, _ = measured_amplitude(r, ctx)
        out.append(np.nan if v is None else float(v))
    return np.asarray(out, dtype=float)


def paper_ratios(values: np.ndarray, targets: Sequence[tuple[float, ...]]) -> np.ndarray:
    """model / target of each row; of two printed values the nearer (by ratio) counts; NaN
    for a missing or non-positive amplitude."""
    out = np.full(len(targets), np.nan)
    for i, (v, t) in enumerate(zip(values, targets, strict=True)):
        if np.isfinite(v) and v > 0:
            out[i] = min((v / x for x in t), key=lambda q: abs(math.log(q)))
    return out


def log_ratios(values: np.ndarray, targets: Sequence[tuple[float, ...]]) -> np.ndarray:
    """log(model / target) of each row (:func:`paper_ratios`); a missing or non-positive
    amplitude gives :data:`MISSING_LOG_RATIO`."""
    return np.array([math.log(q) if math.isfinite(q) else MISSING_LOG_RATIO
                     for q in paper_ratios(values, targets)], dtype=float)


def evaluate(cands: Sequence[Candidate], settings: SolverSettings,
             profile: CalibrationProfile, indicators: bool = False,
             threads: int | None = None) -> list[Context | None]:
    """Simulate every candidate's runs (as one batch) and return each one's context; None
    for a candidate whose runs diverge (the batch is then rerun candidate by candidate)."""
    specs = [candidate_specs(c, settings, profile, indicators) for c in cands]
    flat = [s for d in specs for s in d.values()]
    try:
        done = run_specs(flat, threads)
    except IntegrationError:
        if len(cands) == 1:
            return [None]
        return [x for c in cands for x in evaluate([c], settings, profile, indicators,
                                                   threads)]
    out: list[Context | None] = []
    k = 0
    for c, d in zip(cands, specs, strict=True):
        out.append(context(c, settings, dict(zip(d, done[k:k + len(d)], strict=True))))
        k += len(d)
    return out


def judged_claims(ctx: Context) -> list[Claim]:
    """The calibrated claims and :data:`ALSO_JUDGED`, judged by the report's rules."""
    rows = [*CALIBRATED, *(BY_KEY[k] for k in ALSO_JUDGED)]
    ok = [r for r in rows if not r.key.startswith("fig20") or "indicators" in ctx.rep.sweeps]
    order = {r.key: i for i, r in enumerate(PAPER_CLAIMS)}
    return [c for r in sorted(ok, key=lambda r: order[r.key]) for c in RULES[r.rule](r, ctx)]
