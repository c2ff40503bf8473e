"""The f2 study: which single input or reading would make the model print the paper's ratios
of the f2 to the f1 primary resonance (Figs. 11, 16, 19), and how many claims then agree.

The paper prints both primary resonances of Fig. 11 (in4: 9.2e-8 m at f1, 7.1e-8 m at f2, a
ratio of 0.77), of Fig. 16 (de3, BPFO: 0.73) and of Fig. 19 (de6, BPFO: 0.73). A preload
scales both alike (the calibration's z0 line leaves the ratios where they are), so the study
changes, one at a time, what could move them: each damping, stiffness and mass of Table 1
(x0.5 and x2), the contact coefficient of eq. (9) (x0.5, x2), the row factor of eq. (21)
(2, 4, 16 rows for the printed 8), a fixed time step (the paper names none; the coarsest also
together with the calibration's z0), and the readings
of what the waterfalls plot: x2 relative to x1 or x3, and a line's peak-to-peak, RMS or
two-sided amplitude instead of its peak amplitude. No default changes.

Each variant is simulated as a calibration candidate (:mod:`millvib.reproduce.calib_runs`:
the series in4, in6, de1, de3, de6 at the crossings of the claims' lines with the variant's
own natural frequencies, and the de1 design at Z = 35, 37, 46), and judged by the claims'
own rules on those runs (:func:`~millvib.reproduce.calib_runs.judged_claims`: the 24 printed
amplitudes and the qualitative claims of Figs. 13, 14 and 19 they carry). A variant whose
Fig. 11 ratio agrees with the paper's (within 25 %) is also reproduced in full (the
reproduction's profile, its sweeps without figures, in ``DIR/data/f2_study/``) and every
claim of the report is judged on it; so is each uniform scaling of the spectrum (the
reproduction's own sweeps rescaled).
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from millvib.analysis import amplitude_spectrum, indicators
from millvib.errors import IntegrationError, MillvibError, ResolutionWarning
from millvib.integrate.engines import engine
from millvib.mill import model
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce import calib_runs as cr
from millvib.reproduce.calib_space import QUICK_CALIBRATION, CalibrationProfile, default_values
from millvib.reproduce.claims import evaluate_claims
from millvib.reproduce.paper_values import BY_KEY
from millvib.reproduce.pipeline import Reproducer
from millvib.reproduce.report import Claim
from millvib.reproduce.results import Reproduction
from millvib.reproduce.verdicts import AGREE, Context, PreloadRows
from millvib.simulate import PointResult, natural_frequencies
from millvib.sweep import SweepSpec, assemble, plan_sweep
from millvib.sweep.run import conform

#: The ratios the study measures: (figure, f2 claim, f1 claim) of the printed amplitudes.
RATIOS: tuple[tuple[str, str, str], ...] = (
    ("Fig. 11", "fig11-f2", "fig11-f1"),
    ("Fig. 16", "fig16-BPFO-at-f2", "fig16-BPFO-at-f1"),
    ("Fig. 19", "fig19-f2", "fig19-f1"),
)
#: Factors applied to each damping, stiffness and mass of Table 1 and to the contact
#: coefficient.
FACTORS = (0.5, 2.0)
#: Roller rows tried for the printed factor 8 of eq. (21).
ROWS = (2, 4, 16)
#: Fixed time steps tried [s]; 0.5 ms is the coarsest whose Nyquist frequency (1 kHz) still
#: covers the waterfalls' band.
FIXED_STEPS_S = (1e-4, 2.5e-4, 5e-4)
#: Readings of the plotted amplitude: (name, factor on a line's peak amplitude A).
SCALINGS = (("line peak-to-peak 2A", 2.0), ("line RMS A/sqrt(2)", 1.0 / math.sqrt(2.0)),
            ("two-sided spectrum A/2", 0.5))
#: Readings of the plotted displacement: the work roll relative to the back-up roll or chock.
SIGNALS = ("x2", "x2-x1", "x2-x3")
#: The z0 [mm] at which the calibration's z0 line brings the amplitudes nearest the paper's
#: (docs/theory.md, calibration): the coarsest fixed step is also tried together with it.
COMBINED_Z0_MM = 0.007
#: At most this many variants are reproduced in full (the closest Fig. 11 ratios first).
MAX_FULL = 3

Notify = Callable[[str], None]


def paper_ratio(f2_key: str, f1_key: str) -> float:
    """The paper's ratio of two printed amplitudes."""
    return BY_KEY[f2_key].value[0] / BY_KEY[f1_key].value[0]


@dataclass(frozen=True)
class Variant:
    """One change: the base parameters and settings it runs with, and the reading of the
    plotted spectrum (the displacement ``signal`` and a ``scale`` on every line amplitude)."""

    name: str  #: as the report shows it
    group: str  #: damping, stiffness, mass, contact, rows, time step, reading
    base: Parameters
    settings: SolverSettings
    signal: str = "x2"
    scale: float = 1.0

    @property
    def relative(self) -> bool:
        """Whether the variant reads another displacement than x2 (a full reproduction of it
        would need every sweep's full state; the study does not run one)."""
        return self.signal != "x2"


def default_variants(base: Parameters, settings: SolverSettings) -> list[Variant]:
    """The defaults, then every single change and reading of the study, in report order."""

    def mill(key: str, factor: float) -> Variant:
        group = {"c": "damping", "k": "stiffness", "m": "mass"}[key[0]]
        value = getattr(base.mill, key) * factor
        return Variant(f"{key} x{factor:g}", group, dataclasses.replace(
            base, mill=dataclasses.replace(base.mill, **{key: value})), settings)

    def bearing(name: str, group: str, **change: Any) -> Variant:
        return Variant(name, group, dataclasses.replace(
            base, bearing=dataclasses.replace(base.bearing, **change)), settings)

    out = [Variant("defaults", "-", base, settings)]
    out += [mill(f"{kind}{i}", f) for kind in "ckm" for i in (1, 2, 3) for f in FACTORS]
    out += [bearing(f"contact coefficient x{f:g}", "contact",
                    stiffness_coefficient=base.bearing.stiffness_coefficient * f)
            for f in FACTORS]
    out += [bearing(f"{r} rows", "rows", rows=r) for r in ROWS if r != base.bearing.rows]
    out += [Variant(f"fixed step {dt * 1e3:g} ms", "time step", base,
                    dataclasses.replace(settings, dt_s=dt)) for dt in FIXED_STEPS_S]
    dt = max(FIXED_STEPS_S)
    op = dataclasses.replace(base.operation, preload_z0_mm=COMBINED_Z0_MM)
    out.append(Variant(f"fixed step {dt * 1e3:g} ms and z0 {COMBINED_Z0_MM:g} mm", "combined",
                       dataclasses.replace(base, operation=op),
                       dataclasses.replace(settings, dt_s=dt)))
    out += [Variant(f"x2 relative to {s[-2:]}", "reading", base, settings, signal=s)
            for s in SIGNALS[1:]]
    out += [Variant(name, "reading", base, settings, scale=f) for name, f in SCALINGS]
    return out


@dataclass(frozen=True)
class StudyRow:
    """What one variant gives: its natural frequencies, the f2/f1 ratios of :data:`RATIOS`
    (NaN where a resonance is missing), the claims judged on its calibration runs and the
    misfit of its 24 printed amplitudes; where it was reproduced in full, the claims of the
    report that agree there."""

    name: str
    group: str
    f1_hz: float
    f2_hz: float
    ratios: tuple[float, ...]
    agree: int  #: of the claims judged on the calibration runs
    judged: int
    misfit: float  #: rms ln(model / paper) over the printed amplitudes
    full_agree: int | None = None  #: of the report's claims, where reproduced in full
    full_claims: int | None = None
    gained: tuple[str, ...] = ()  #: claims that agree there but not at the defaults
    lost: tuple[str, ...] = ()  #: claims that agree at the defaults but not there
    note: str = ""  #: why a measurement is missing

    def within(self, k: int = 0) -> bool:
        """Whether ratio ``k`` agrees with the paper's (within 25 %)."""
        _, num, den = RATIOS[k]
        return bool(abs(self.ratios[k] / paper_ratio(num, den) - 1) <= AGREE)


@dataclass(frozen=True)
class F2Study:
    """The study's rows (the first: the defaults), its wall time, and the Fig. 11 ratio of
    the report's claims table (its waterfall grid; NaN if not measured)."""

    rows: tuple[StudyRow, ...]
    wall_s: float
    table_ratio: float = float("nan")
    profile: str = QUICK_CALIBRATION.name


# --------------------------------------------------------------------------- measuring


def _targets() -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in r.value) for r in cr.CALIBRATED)


def ratios_of(values: np.ndarray) -> tuple[float, ...]:
    """The f2/f1 ratios of :data:`RATIOS` from the calibrated amplitudes (NaN: none)."""
    index = {r.key: i for i, r in enumerate(cr.CALIBRATED)}
    out = []
    for _, num, den in RATIOS:
        a, b = values[index[num]], values[index[den]]
        out.append(float(a / b) if np.isfinite(a) and np.isfinite(b) and b > 0 else math.nan)
    return tuple(out)


def row_of(v: Variant, ctx: Context | None) -> StudyRow:
    """The row of a variant measured on its context (None: its runs diverged)."""
    f1, f2, _ = natural_frequencies(v.base)
    if ctx is None:
        nan = math.nan
        return StudyRow(v.name, v.group, float(f1), float(f2), (nan,) * len(RATIOS), 0, 0,
                        nan, note="runs diverged")
    values = cr.model_values(ctx)
    claims = cr.judged_claims(ctx)
    misfit = float(np.sqrt(np.mean(cr.log_ratios(values, _targets()) ** 2)))
    return StudyRow(v.name, v.group, float(f1), float(f2), ratios_of(values),
                    sum(c.verdict == "agree" for c in claims), len(claims), misfit)


def scaled(sweeps: Mapping[str, xr.Dataset], scale: float) -> dict[str, xr.Dataset]:
    """The sweeps with every spectrum amplitude times ``scale`` (the time-domain values,
    such as the design's x2 peak-to-peak, unchanged)."""
    if scale == 1.0:
        return dict(sweeps)
    return {k: ds.assign(amplitude=ds["amplitude"] * scale) if "amplitude" in ds else ds
            for k, ds in sweeps.items()}


def signal_sweeps(specs: Mapping[str, SweepSpec], signals: Sequence[str] = SIGNALS
                  ) -> dict[str, dict[str, xr.Dataset]]:
    """Run every point of ``specs`` one by one keeping its whole state, and assemble each
    spec once per displacement of ``signals`` (x2, x2-x1, x2-x3): the spectrum and the
    peak-to-peak of that displacement, the a2 indicators as a sweep keeps them. Returns
    {signal: {spec name: Dataset}}."""
    unknown = [s for s in signals if s not in SIGNALS]
    if unknown:
        raise MillvibError(f"signals = {unknown}: allowed {', '.join(SIGNALS)}")
    out: dict[str, dict[str, xr.Dataset]] = {s: {} for s in signals}
    for name, spec in specs.items():
        with warnings.catch_warnings():
            # as the calibration's runs: a pit below the resolved size at a high speed
            warnings.simplefilter("ignore", ResolutionWarning)
            plan = plan_sweep(spec)
        integrator = engine(spec.settings.backend, "settings.backend")
        done: dict[str, list[PointResult]] = {s: [] for s in signals}
        for i, (p, rp) in enumerate(zip(plan.points, plan.plans, strict=True)):
            c = model.prepare(p)
            states, force = integrator.integrate_one(c, rp)
            w = slice(rp.n_settle, rp.n_settle + rp.n_window)
            x = states[w, :3]
            _, a2, _ = model.accelerations(x.T, states[w, 3:].T, force[w], c)
            ind = indicators(a2)
            for s in signals:
                sig = x[:, 1] - (x[:, 0] if s == "x2-x1" else x[:, 2] if s == "x2-x3" else 0.0)
                f, amp = amplitude_spectrum(sig, rp.dt_s, plan.request_max_hz)
                r = PointResult(frequency_hz=f, amplitude=amp, x2_mean_m=float(np.mean(sig)),
                                x2_p2p_m=float(np.max(sig) - np.min(sig)),
                                indicators=ind, dt_s=rp.dt_s, n_steps=rp.n_steps)
                done[s].append(conform(r, plan, i))
        for s in signals:
            out[s][name] = assemble(plan, done[s])
    return out


def measure_variants(variants: Sequence[Variant],
                     profile: CalibrationProfile = QUICK_CALIBRATION,
                     notify: Notify | None = None) -> list[tuple[StudyRow, Context | None]]:
    """Every variant measured as a calibration candidate; the rows, with the context each
    was measured on. Variants with the same parameters and settings share one set of runs
    (a reading only re-reads them); the runs of variants with the same settings go to the
    fast engine as one batch."""
    say = notify or (lambda message: None)
    aspect = default_values(Parameters(), ["inner_aspect"])[0]
    out: dict[int, tuple[StudyRow, Context | None]] = {}
    # plain variants (x2, scale 1), grouped by settings
    plain = [i for i, v in enumerate(variants) if not v.relative and v.scale == 1.0]
    groups: dict[str, list[int]] = {}
    for i in plain:
        groups.setdefault(repr(variants[i].settings), []).append(i)
    for idx in groups.values():
        cands = [cr.Candidate(variants[i].base, aspect) for i in idx]
        ctxs = cr.evaluate(cands, variants[idx[0]].settings, profile)
        for i, ctx in zip(idx, ctxs, strict=True):
            out[i] = (row_of(variants[i], ctx), ctx)
        say(f"f2 study: {len(out)}/{len(variants)} variants measured")
    # readings: one set of whole-state runs per parameters and settings serves every
    # displacement; a scaling of x2 re-reads the plain variant's sweeps where there is one
    by_run: dict[str, list[int]] = {}
    for i, v in enumerate(variants):
        if i not in out:
            by_run.setdefault(repr((v.base, v.settings)), []).append(i)
    for idx in by_run.values():
        v0 = variants[idx[0]]
        cand = cr.Candidate(v0.base, aspect)
        plain_ctx = next((out[j][1] for j in plain if repr((variants[j].base,
                          variants[j].settings)) == repr((v0.base, v0.settings))), None)
        need = sorted({variants[i].signal for i in idx}
                      - ({"x2"} if plain_ctx is not None else set()), key=SIGNALS.index)
        try:
            read = (signal_sweeps(cr.candidate_specs(cand, v0.settings, profile), need)
                    if need else {})
        except IntegrationError:
            for i in idx:
                out[i] = (row_of(variants[i], None), None)
            continue
        if plain_ctx is not None:
            read["x2"] = dict(plain_ctx.rep.sweeps)
        for i in idx:
            v = variants[i]
            ctx = cr.context(cand, v.settings, scaled(read[v.signal], v.scale))
            out[i] = (row_of(v, ctx), ctx)
    say(f"f2 study: {len(out)}/{len(variants)} variants measured")
    return [out[i] for i in range(len(variants))]


# --------------------------------------------------------------------------- in full


def slug(name: str) -> str:
    """A folder name for a variant."""
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def full_claims(v: Variant, rep: Reproduction, out_dir: Path,
                notify: Notify | None = None) -> list[Claim]:
    """Every claim of the report judged on a reproduction of ``v`` (``rep``'s profile; its
    sweeps, without figures, in ``out_dir``, so a rerun reuses them)."""
    if v.relative:
        raise MillvibError(f"f2 study variant {v.name!r}: a reading of another displacement "
                           "than x2 is not reproduced in full")
    if v.scale != 1.0:
        return evaluate_claims(dataclasses.replace(rep, sweeps=scaled(rep.sweeps, v.scale)),
                               _indicator_rows(rep))
    r = Reproducer(out_dir, rep.profile, notify=notify, base=v.base, settings=v.settings,
                   draw=False)
    with warnings.catch_warnings():
        # a fixed step coarser than the resolution rule is the change being studied
        warnings.simplefilter("ignore", ResolutionWarning)
        r.single_runs()
        r.waterfalls()
        r.indicators()
        r.design()
        r.preloads()
    return evaluate_claims(r.r, r.preload_table())


def _indicator_rows(rep: Reproduction) -> PreloadRows:
    base = rep.base.operation
    rows = [(base.preload_y0_mm, base.preload_z0_mm, rep.sweeps["indicators"])]
    for y0, z0 in rep.profile.preloads:
        key = f"preload_y{y0:g}_z{z0:g}_indicators"
        if key in rep.sweeps and (y0, z0) != (base.preload_y0_mm, base.preload_z0_mm):
            rows.append((y0, z0, rep.sweeps[key]))
    return sorted(rows, key=lambda r: (r[0], r[1]))


def f2_study(rep: Reproduction, variants: Sequence[Variant] | None = None,
             profile: CalibrationProfile = QUICK_CALIBRATION, max_full: int = MAX_FULL,
             notify: Notify | None = None) -> F2Study:
    """The study on a finished reproduction ``rep`` (its claims give the defaults' count and
    the Fig. 11 ratio of the claims table): every variant measured, then the uniform scalings
    and up to ``max_full`` variants whose Fig. 11 ratio agrees with the paper's judged on a
    full reproduction."""
    if max_full < 0:
        raise MillvibError(f"max_full = {max_full}: allowed >= 0 variants")
    start = time.perf_counter()
    vs = list(default_variants(rep.base, rep.settings) if variants is None else variants)
    measured = [row for row, _ in measure_variants(vs, profile, notify)]
    p11 = paper_ratio(*RATIOS[0][1:])
    near = sorted((i for i, (v, r) in enumerate(zip(vs, measured, strict=True))
                   if not v.relative and v.scale == 1.0 and v.group != "-" and r.within(0)),
                  key=lambda i: abs(math.log(measured[i].ratios[0] / p11)))[:max_full]
    full = set(near) | {i for i, v in enumerate(vs) if v.scale != 1.0 and not v.relative}
    keys = [c.key for c in rep.claims]
    agree0 = {c.key for c in rep.claims if c.verdict == "agree"}
    rows = []
    for i, (v, row) in enumerate(zip(vs, measured, strict=True)):
        claims: list[Claim] | None = None
        if v.group == "-" and rep.claims:
            claims = list(rep.claims)
        elif i in full:
            if notify is not None:
                notify(f"f2 study: reproducing {v.name!r} in full")
            claims = full_claims(v, rep, rep.out_dir / "data" / "f2_study" / slug(v.name),
                                 notify)
        if claims is not None:
            now = {c.key for c in claims if c.verdict == "agree"}
            row = dataclasses.replace(row, full_agree=sum(c.verdict == "agree" for c in claims),
                                      full_claims=len(claims),
                                      gained=tuple(k for k in keys if k in now - agree0),
                                      lost=tuple(k for k in keys if k in agree0 - now))
        rows.append(row)
    return F2Study(tuple(rows), time.perf_counter() - start, table_ratio(rep.claims),
                   profile.name)


def table_ratio(claims: Sequence[Claim]) -> float:
    """The Fig. 11 f2/f1 ratio of the claims table (the amplitudes it prints, three digits);
    NaN without both rows."""
    found = {}
    for c in claims:
        if c.key in RATIOS[0][1:]:
            m = re.match(r"^\s*([0-9.eE+-]+) m", c.ours)
            if m:
                found[c.key] = float(m.group(1))
    num, den = RATIOS[0][1:]
    return found[num] / found[den] if num in found and den in found else math.nan


# --------------------------------------------------------------------------- RK4 damping


def rk4_damping_ratio(theta: float) -> float:
    """The damping ratio classical RK4 adds to an undamped mode with ``theta`` = omega*dt:
    one step multiplies its amplitude by |R(i theta)|, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24,
    so it decays as exp(ln|R| / dt), a damping ratio -ln|R(i theta)| / theta [-]."""
    z = 1j * theta
    r = abs(1 + z + z * z / 2 + z**3 / 6 + z**4 / 24)
    return -math.log(r) / theta
