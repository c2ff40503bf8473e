""":func:`identify`: a recording in, the fault sizes (or other free parameters) out.

1. The whole recording is analysed (:func:`millvib.analyze`, outer and inner race); its
   demodulation band is kept for everything after, and a warning says so when no race line
   is found where the kinematics put it.
2. The fit window is the shortest the analysis accepts (5 shaft revolutions, 10 BPFO
   periods) with a margin, or ``window_s``; the recording is cut into up to
   :data:`MAX_WINDOWS` overlapping windows of that length, whose features give the target
   (their mean) and the noise level (their scatter, :mod:`millvib.identify.uncertainty`).
3. Candidates are simulated from rest with the fast engine, their steady window exactly one
   fit window long, resampled to the recording's rate, given the recording's noise level,
   analysed like the recording (:mod:`millvib.identify.features`).
4. Coarse Sobol design, finer Sobol designs in boxes around its best points, least-squares
   polish, ranges (:mod:`millvib.identify.search`, :mod:`millvib.identify.uncertainty`); a
   best misfit above what the recording's noise alone reaches with probability
   :data:`~millvib.identify.uncertainty.POOR_FIT_PFA` is reported as a poor fit.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from millvib.diagnosis import analyze_recording
from millvib.diagnosis.settings import AnalysisSettings, settings_from
from millvib.diagnosis.signals import Recording, array_recording, read_recording
from millvib.errors import MillvibError, Names, ParameterError, as_real, is_real
from millvib.identify import features as ft
from millvib.identify.refine import (
    NUISANCE_ASPECT_FACTOR,
    PHASES,
    analyse_best,
    nuisance_ranges,
    phase_features,
)
from millvib.identify.result import FitWarning, IdentifyResult
from millvib.identify.search import Evaluator, Problem, evaluate_points, global_search, polish
from millvib.identify.settings import DEFAULT_BUDGET as DEFAULT_BUDGET
from millvib.identify.settings import DEFAULT_MAX_BUDGET as DEFAULT_MAX_BUDGET
from millvib.identify.settings import MAX_BUDGET as MAX_BUDGET
from millvib.identify.settings import MIN_BUDGET as MIN_BUDGET
from millvib.identify.settings import FitSettings
from millvib.identify.space import apply, base_aspect, make_space
from millvib.identify.uncertainty import POOR_FIT_PFA, assess, feature_noise, poor_fit_limit
from millvib.parameters import Parameters, SolverSettings

#: The analysis of a fit: 5 harmonics, a 1 % slip window (the defaults of
#: :class:`~millvib.diagnosis.settings.AnalysisSettings`).
IDENTIFY_SETTINGS = AnalysisSettings()
#: RK4 steps of the compiled engine per second on one core, for the estimate of a fit's work
#: (a fit's batches run some 1e6 steps a second on one core of a 2-core machine).
STEPS_PER_CORE_S = 1.0e6
#: Fit window: this many times the shortest window the analysis accepts.
WINDOW_MARGIN = 1.2
MAX_WINDOWS = 8
#: Highest frequency of the fit's demodulation band, as a fraction of the sampling rate.
BAND_TOP = 0.4
#: Relative range of the speed check, and how much clearer [dB] the lines must be there.
SPEED_SCAN = 0.3
SPEED_SCAN_MARGIN_DB = 3.0
#: Smallest pits the fit's time step resolves (:func:`_fit_step`) [mm], [mm^2].
RESOLVED_OUTER_MM = 0.5
RESOLVED_AREA_MM2 = 8.75 * math.pi * 0.2 ** 2
#: Share of the budget of the global design.
GLOBAL_SHARE = 0.6

def identify(
    signal: ArrayLike | str | os.PathLike[str] | Recording,
    fs: float | None = None,
    speed_rpm: float | None = None,
    *,
    fit: FitSettings | None = None,
    settings: AnalysisSettings | None = None,
    free: Sequence[str] | str | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    budget: int | None = None,
    params: Parameters | None = None,
    quantity: str | None = None,
    column: str | None = None,
    scale: float | None = None,
    units: str | None = None,
    band: tuple[float, float] | None = None,
    harmonics: int | None = None,
    slip: float | None = None,
    window_s: float | None = None,
    seed: int | None = None,
    threads: int | None = None,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
    names: Mapping[str, str] | None = None,
    max_budget: int | None = None,
    notify: Callable[[str], None] | None = None,
) -> IdentifyResult:
    """Fit the mill model to a recording and estimate the free parameters.

    ``signal`` is an array sampled at ``fs`` [Hz], a recording's path (the formats of
    :func:`millvib.analyze`, with its ``column``, ``scale`` and ``units``) or a
    :class:`~millvib.diagnosis.signals.Recording`;
    ``speed_rpm`` the roll speed [r/min]. ``fit`` (a
    :class:`~millvib.identify.settings.FitSettings`) holds the search's options and
    ``settings`` (an :class:`~millvib.diagnosis.settings.AnalysisSettings`) the analysis's
    ``band``, ``harmonics`` and ``slip``; the keywords of the same names replace their
    fields. ``free`` names the parameters fitted (default
    ``outer_width_mm``, ``inner_area_mm2``; also ``preload_z0_mm``, ``preload_y0_mm``,
    ``inner_aspect``, ``contact_angle_deg``), ``bounds`` maps a free key to (lo, hi) in its
    units; ``budget`` caps the number of simulations. ``params`` gives the mill, bearing,
    preload and the pit aspect a/b kept fixed (default: the paper's). ``client`` is a
    dask.distributed Client to evaluate on (default: the local cores, ``threads``);
    ``progress(done, budget)`` is called after each batch. Bad input raises MillvibError
    naming the argument (a :class:`~millvib.errors.ParameterError` with its ``key``;
    ``names`` renames the keys, e.g. to CLI flags).

    Work is bounded: before the first simulation the fit's work is estimated (``budget``
    simulations of the fit window's RK4 steps) and handed to ``notify`` (one line), and a
    ``budget`` above ``max_budget`` (default :data:`DEFAULT_MAX_BUDGET`) is refused with
    that estimate.
    """
    nm = Names(names)
    if fit is not None and not isinstance(fit, FitSettings):
        raise TypeError(f"fit: expected a millvib.FitSettings (or None), got "
                        f"{type(fit).__name__}")
    try:
        fit = (FitSettings() if fit is None else fit).replace(
            free=free, bounds=bounds, budget=budget, max_budget=max_budget, window_s=window_s,
            seed=seed)
        settings = settings_from(IDENTIFY_SETTINGS if settings is None else settings,
                                 band=band, harmonics=harmonics, slip=slip)
    except ParameterError as exc:
        raise ParameterError(exc.named(nm), exc.key) from None
    free, bounds, budget, max_budget = fit.free, fit.bounds, fit.budget, fit.max_budget
    window_s, seed = fit.window_s, fit.seed
    band, harmonics, slip = settings.band, settings.harmonics, settings.slip
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable progress(done, total), got "
                        f"{type(progress).__name__}")
    if notify is not None and not callable(notify):
        raise TypeError(f"notify: expected a callable notify(line), got "
                        f"{type(notify).__name__}")
    if client is not None and not (callable(getattr(client, "submit", None))
                                   and callable(getattr(client, "gather", None))):
        raise TypeError(f"client: expected a dask.distributed Client (or None), got "
                        f"{type(client).__name__}; connect one with "
                        "millvib.sweep.connect_dask(address)")
    if speed_rpm is not None:
        speed_rpm = as_real(speed_rpm, nm["speed_rpm"], "a roll speed [r/min] (a number)")
    # numpy scalars are numbers: passed on as Python ones (the readers check the values)
    if fs is not None and is_real(fs):
        fs = float(fs)
    if scale is not None and is_real(scale):
        scale = float(scale)
    if isinstance(signal, Recording):
        rec = signal
    elif isinstance(signal, str | os.PathLike):
        rec = read_recording(signal, column=column, fs_hz=fs, scale=scale, units=units,
                             quantity=quantity)
    else:
        rec = array_recording(signal, fs, scale=scale, units=units, quantity=quantity,
                              names={"fs": nm["fs"]})
    if params is None:
        params = Parameters()
    elif not isinstance(params, Parameters):
        raise TypeError(f"params: expected a millvib.Parameters, got {type(params).__name__}")
    race = ["outer race", "inner race"]
    full = analyze_recording(rec, speed_rpm, settings.replace(
                                 components=race, separation="none", speed_tolerance=0.0),
                             bearing=params.bearing, mill=params.mill, quantity=quantity,
                             names=nm)
    speed = full.speed_rpm
    params = params.with_speed(speed)
    space = make_space(params, free, bounds, nm)
    notes: list[str] = []
    if not full.detected:
        notes.append(
            f"the fault lines were not found where expected: no BPFO or BPFI harmonics above "
            f"the detection threshold at {speed:g} r/min (BPFO {full.frequencies.bpfo:.2f} Hz,"
            f" BPFI {full.frequencies.bpfi:.2f} Hz); a healthy bearing looks like this, "
            f"otherwise check {nm['speed_rpm']} and the bearing")

    n, starts = _windows(rec, full, window_s, nm)
    x = rec.values
    window = ft.WindowAnalysis(
        speed_rpm=speed, fs_hz=rec.fs_hz, quantity=full.quantity,
        band_hz=_fit_band(full.band_hz, rec.fs_hz, band is not None),
        harmonics=harmonics, slip=slip, bearing=params.bearing, mill=params.mill,
        natural_frequencies_hz=full.natural_frequencies_hz)
    window_results = [window.analyse(x[s:s + n]) for s in starts]
    other = _speed_check(window, x[starts[0]:starts[0] + n], window_results[0])
    if other is not None:
        notes.append(
            f"the fault lines were not found where expected at {speed:g} r/min: the BPFO and "
            f"BPFI harmonics of this recording line up best at {other:.4g} r/min; check "
            f"{nm['speed_rpm']}")
    names_f = ft.feature_names(window_results[0])
    levels = np.median([ft.detection_levels(r) for r in window_results], axis=0)
    wf = np.array([ft.feature_vector(r, levels, names_f) for r in window_results])
    target, sigma, measured, expected = feature_noise(wf)
    if not measured:
        notes.append(f"the recording holds only one fit window ({n / rec.fs_hz:.3g} s): the "
                     f"noise of its features could not be measured, a level of "
                     f"{sigma[0]:.2g} (log amplitude) is assumed; a longer recording gives an "
                     f"honest range")
    noise = float(np.median([ft.noise_std(x[s:s + n]) for s in starts]))
    sim = simulation_settings(rec, _fit_step(params, space), n)
    problem = Problem(base=params, keys=space.keys, settings=sim, analysis=window,
                      n_samples=n, levels=levels, names=names_f, noise_std=noise, seed=seed)
    work = _work_estimate(params, sim, budget)
    if budget > max_budget:
        raise ParameterError(f"{nm['budget']} = {budget}: more simulations than "
                             f"{nm['max_budget']} = {max_budget} allows ({work}); give a "
                             f"smaller {nm['budget']} or raise {nm['max_budget']}", "budget")
    if notify is not None:
        notify(f"fit: {work}")
    ev = Evaluator(problem, space, target, sigma, budget, client=client, threads=threads,
                   progress=progress)
    global_search(ev, int(budget * GLOBAL_SHARE), seed)
    reserve = min(PHASES + 1, max(0, budget - ev.count - 2 * (space.dim + 2)))
    ev.budget -= reserve
    jac = polish(ev)
    ev.budget += reserve
    costs = ev.costs()
    phases = phase_features(ev, int(np.argmin(costs)),
                             min(reserve + ev.left, PHASES + 1) - 1)
    if phases is not None and len(phases) >= 2 and np.all(np.isfinite(phases)):
        # the candidate is one realisation (window phase, noise): its own scatter adds in
        own = phases.var(axis=0, ddof=1)
        new = np.sqrt(ev.sigma ** 2 + own)
        expected = expected + own
        if jac is not None:
            jac = jac * (ev.sigma / new)[:, None]
        ev.sigma = new
        sigma = new
    unc = assess(ev, jac, phases, wf)
    best_theta = ev.thetas[unc.best]
    low, high = np.array(unc.low), np.array(unc.high)
    nuisance = nuisance_ranges(ev, problem, jac, unc.best)
    for shifted in nuisance:
        low, high = np.minimum(low, shifted), np.maximum(high, shifted)
    if nuisance:
        a0 = base_aspect(params)
        notes_nuisance = (f"the ranges include what the pit aspect a/b, held at "
                          f"{a0:.3g}, allows over {a0 / NUISANCE_ASPECT_FACTOR:.3g}.."
                          f"{a0 * NUISANCE_ASPECT_FACTOR:.3g} (free inner_aspect to fit it)")
        statements = (*unc.statements, notes_nuisance)
    else:
        statements = unc.statements
    if progress is not None:
        progress(ev.count, ev.count)
    estimate = {k: {"value": float(best_theta[i]), "low": float(low[i]),
                    "high": float(high[i])} for i, k in enumerate(space.keys)}
    limit = poor_fit_limit(expected, ev.sigma, unc.dof)
    if unc.misfit > limit:
        notes.append(f"the best fit misses the recording: misfit {unc.misfit:.3g}, above the "
                     f"{limit:.3g} that the recording's noise reaches with probability "
                     f"{POOR_FIT_PFA:g} ({unc.dof} degrees of freedom); the model with these "
                     f"free parameters and bounds does not explain it (a narrow basin of the "
                     f"misfit missed: raise {nm['budget']}; or a wrong {nm['speed_rpm']}, another "
                     f"bearing or mill, or a fault outside {nm['bounds']}), and the ranges "
                     f"do not hold")
    for i, k in enumerate(space.keys):
        if best_theta[i] >= space.hi[i] - 1e-3 * (space.hi[i] - space.lo[i]):
            notes.append(f"{k} = {best_theta[i]:.4g} is at the upper bound: widen "
                         f"{nm['bounds']} {k}=LO:HI")
    for text in notes:
        warnings.warn(text, FitWarning, stacklevel=2)
    best_fit = analyse_best(problem, best_theta)
    return IdentifyResult(
        keys=space.keys, bounds=tuple(zip(space.lo, space.hi, strict=True)),
        estimate=estimate, identifiable=dict(zip(space.keys, unc.identifiable, strict=True)),
        statements=statements, misfit=unc.misfit, threshold=unc.threshold,
        misfit_limit=limit,
        evaluations=ev.count, budget=budget, feature_names=names_f, target=target,
        sigma=sigma, best_features=ev.feats[unc.best], candidates=np.array(ev.thetas),
        misfits=ev.costs(), stages=tuple(ev.stages), accepted=unc.accepted,
        correlation=unc.correlation, windows=len(starts), window_s=n / rec.fs_hz,
        noise_std=noise, recording=full, recording_window=window_results[0],
        best_fit=best_fit, base_parameters=dataclasses.asdict(params),
        warnings=tuple(notes))


def _work_estimate(params: Parameters, sim: SolverSettings, budget: int) -> str:
    """The fit's work in words: ``budget`` simulations of the fit window, their RK4 steps
    and the time one core takes for them at :data:`STEPS_PER_CORE_S`."""
    from millvib.simulate import plan_run

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the plan only counts steps (see _fit_step)
        steps = plan_run(params, sim).integration_steps
    core_s = budget * steps / STEPS_PER_CORE_S
    t = (f"{core_s:.0f} s" if core_s < 120 else f"{core_s / 60:.0f} min" if core_s < 7200
         else f"{core_s / 3600:.1f} h")
    return (f"up to {budget} simulations of {steps:,} RK4 steps each, about {t} of one core "
            "(estimated)")


def _fit_band(band_hz: tuple[float, float], fs_hz: float, given: bool
              ) -> tuple[float, float]:
    """The demodulation band of the fit: the given one, else the kurtogram's with its top
    kept below :data:`BAND_TOP` * fs, where a DAQ's anti-alias filter shapes the spectrum
    and the model has no such filter (for a band entirely above it, the octave below)."""
    lo, hi = band_hz
    top = BAND_TOP * fs_hz
    if given or hi <= top:
        return band_hz
    if lo < 0.5 * top:
        return (lo, top)
    return (0.5 * top, top)


def _line_score(result: Any) -> float:
    """Mean SNR [dB, negative clipped to 0] of the BPFO and BPFI harmonics searched."""
    snr = [max(ln.snr_db, 0.0) for ln in result.lines if ln.name in ft.LINES
           and math.isfinite(ln.snr_db)]
    return float(np.mean(snr)) if snr else 0.0


def _speed_check(settings: ft.WindowAnalysis, x: np.ndarray, at_speed: Any
                 ) -> float | None:
    """The speed [r/min] within +/- :data:`SPEED_SCAN` at which the race lines of ``x``
    stand out most (mean SNR of their harmonics), when that is not the given speed (more
    than 2 % away) and the lines stand out there by :data:`SPEED_SCAN_MARGIN_DB` more; else
    None."""
    given = _line_score(at_speed)
    best, best_speed = given, settings.speed_rpm
    for factor in np.arange(1.0 - SPEED_SCAN, 1.0 + SPEED_SCAN + 1e-9, 0.01):
        if abs(factor - 1.0) < 0.02:
            continue
        trial = dataclasses.replace(settings, speed_rpm=settings.speed_rpm * float(factor))
        try:
            score = _line_score(trial.analyse(x))
        except MillvibError:  # too short or too slowly sampled at that speed
            continue
        if score > best:
            best, best_speed = score, trial.speed_rpm
    if best_speed != settings.speed_rpm and best >= given + SPEED_SCAN_MARGIN_DB:
        return best_speed
    return None


def simulation_settings(rec: Recording, dt_s: float, n: int) -> SolverSettings:
    """How the candidates are simulated: a fixed step ``dt_s`` [s], a steady window of the
    ``n`` samples of a fit window, recorded by the same accelerometer as the recording: its
    sampling rate and its faithful band (the file's ``bandwidth_hz`` where it states one,
    else fs/2.56, :func:`millvib.integrate.accelerometer.band_of`)."""
    from millvib.integrate.accelerometer import band_of

    return SolverSettings(dt_s=dt_s, min_window_s=n / rec.fs_hz, min_window_revolutions=0.0,
                          backend="fast", sample_rate_hz=rec.fs_hz,
                          bandwidth_hz=band_of(rec.fs_hz, rec.bandwidth_hz))


def _fit_step(params: Parameters, space: Any) -> float:
    """One time step for every candidate [s]: the resolution rule's step for pits of at
    least :data:`RESOLVED_OUTER_MM` / :data:`RESOLVED_AREA_MM2` at the lower corner of the
    bounds, times 0.9. A common step keeps the misfit a smooth function of the sizes, and a
    pit smaller than that (whose response is small) does not make its run arbitrarily long."""
    from millvib.simulate import plan_run

    lo = [max(v, RESOLVED_OUTER_MM) if k == "outer_width_mm" else
          max(v, RESOLVED_AREA_MM2) if k == "inner_area_mm2" else v
          for k, v in zip(space.keys, space.lo, strict=True)]
    ref = apply(params, space.keys, lo)
    f = ref.fault
    if not f.has_outer or not f.has_inner:
        ref = apply(ref, ("outer_width_mm", "inner_area_mm2"),
                    (max(f.outer_width_mm, RESOLVED_OUTER_MM),
                     max(f.inner_area_mm2, RESOLVED_AREA_MM2)))
    return 0.9 * plan_run(ref, SolverSettings()).dt_rule_s


def _windows(rec: Recording, full: Any, window_s: float | None, nm: Mapping[str, str]
             ) -> tuple[int, list[int]]:
    """Samples per fit window and the start of each window."""
    fr = full.frequencies
    need = max(5.0 / fr.f_axis, 10.0 / min(fr.bpfo, fr.bpfi))
    duration = rec.values.size / rec.fs_hz
    if window_s is not None:
        if not isinstance(window_s, int | float) or not math.isfinite(window_s) or not (
                need <= window_s <= duration):
            raise ParameterError(f"{nm['window_s']} = {window_s!r}: allowed {need:.4g} s (5 shaft "
                                 f"revolutions) to the recording's {duration:.4g} s", "window_s")
        w = float(window_s)
    else:
        w = min(duration, WINDOW_MARGIN * need)
    n = min(rec.values.size, round(w * rec.fs_hz))
    total = rec.values.size
    if total < 1.5 * n:
        return n, [0]
    count = min(MAX_WINDOWS, max(2, int(2 * total / n) - 1))
    return n, [round(float(s)) for s in np.linspace(0, total - n, count)]


__all__ = ["DEFAULT_BUDGET", "evaluate_points", "identify"]
