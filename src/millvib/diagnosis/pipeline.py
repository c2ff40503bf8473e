"""``analyze``: one recording in, an :class:`AnalysisResult` out.

Steps (Randall and Antoni 2011, section 5): check the recording against the lines asked;
amplitude spectrum; cepstral prewhitening (:mod:`millvib.diagnosis.prewhiten`) to take out
what is periodic; demodulation band by the fast kurtogram of the prewhitened signal (or the
band given); its squared envelope spectrum; the shaft speed the recording shows, within a
tolerance of the stated one (:mod:`millvib.diagnosis.speed`); harmonics and sidebands of FTF,
BPFO, BPFI, BSF and 2xBSF in both spectra; a grade per component, decided in the squared
envelope spectrum with one explanation per line (:func:`~millvib.diagnosis.verdict.
grade_components`); indicators, severity and resonance risk.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from millvib.analysis import envelope as env
from millvib.analysis.indicators import indicators
from millvib.analysis.kurtogram import kurtogram
from millvib.analysis.peaks import NEAR_NATURAL_RELATIVE
from millvib.analysis.resonance import resonance_speeds
from millvib.analysis.spectrum import amplitude_spectrum
from millvib.bearing.kinematics import characteristic_frequencies
from millvib.diagnosis.lines import (
    corrected,
    line_frequencies,
    search_lines,
    search_sidebands,
)
from millvib.diagnosis.prewhiten import cepstral_prewhiten
from millvib.diagnosis.result import AnalysisResult
from millvib.diagnosis.settings import SEPARATIONS as SEPARATIONS
from millvib.diagnosis.settings import AnalysisSettings, settings_from
from millvib.diagnosis.severity import severity
from millvib.diagnosis.signals import QUANTITIES, Recording, array_recording, read_recording
from millvib.diagnosis.speed import estimate_speed
from millvib.diagnosis.verdict import SHAFT_BINS, grade_components
from millvib.errors import MillvibError, Names, ParameterError, is_real
from millvib.parameters import BearingGeometry, CompoundFault, MillStructure, Parameters

#: Shortest recording: this many shaft revolutions and this many periods of each line.
MIN_REVOLUTIONS = 5.0
MIN_LINE_PERIODS = 10.0
#: Families searched for each component (the verdict uses the first).
FAMILIES = {"outer race": ("BPFO",), "inner race": ("BPFI",), "roller": ("2xBSF", "BSF"),
            "cage": ("FTF",)}
#: Demodulation band at least as wide as the harmonics searched of the highest line plus
#: one (so that the squared envelope spectrum holds them), and, for a prewhitened signal, at
#: least this fraction of the sampling rate (the kurtogram's levels 0 to 2: prewhitened
#: transients are broadband, and a narrow band of a flat spectrum holds little of them).
MIN_BAND_FRACTION = 1.0 / 8.0


def natural_frequencies(mill: MillStructure, bearing: BearingGeometry) -> tuple[float, ...]:
    """Natural frequencies of the mill with the linearised healthy bearing [Hz]."""
    from millvib.mill.model import linear_bearing_stiffness, prepare
    from millvib.mill.structure import modal_analysis

    params = Parameters(mill=mill, bearing=bearing, fault=CompoundFault.preset("healthy"))
    kb = linear_bearing_stiffness(prepare(params))
    return tuple(float(f) for f in modal_analysis(mill, max(kb, 0.0)).natural_frequencies_hz)


def analyze(
    signal: ArrayLike | str | os.PathLike[str],
    fs: float | None = None,
    speed_rpm: float | None = None,
    *,
    settings: AnalysisSettings | None = None,
    bearing: BearingGeometry | None = None,
    mill: MillStructure | None = None,
    natural_frequencies_hz: Sequence[float] | None = None,
    quantity: str | None = None,
    band: tuple[float, float] | None = None,
    harmonics: int | None = None,
    slip: float | None = None,
    components: Sequence[str] | None = None,
    column: str | None = None,
    scale: float | None = None,
    units: str | None = None,
    speed_tolerance: float | None = None,
    separation: str | None = None,
) -> AnalysisResult:
    """Diagnose one recording of the work-roll bearing.

    ``settings`` (an :class:`~millvib.diagnosis.settings.AnalysisSettings`, default its
    defaults) holds the options of the analysis; ``band``, ``harmonics``, ``slip``,
    ``components``, ``speed_tolerance`` and ``separation`` given as keywords replace its
    fields (the same checks).

    ``signal`` is an array sampled at ``fs`` [Hz] or the path of a recording (CSV/TSV, WAV,
    a ``millvib simulate`` NetCDF/zarr file, ``.npy``; see :mod:`millvib.diagnosis.signals`).
    ``speed_rpm`` is the roll speed [r/min] (taken from a result file when not given);
    ``bearing`` and ``mill`` default to the paper's (or those of a result file);
    ``quantity`` is "acceleration" [m/s^2] (default), "velocity" [m/s] or "displacement" [m].
    ``band`` = (lo, hi) [Hz] replaces the kurtogram's demodulation band; ``harmonics`` is
    the number K of harmonics searched, ``slip`` the half-width of the search window as a
    fraction of the line frequency (plus one bin); ``components`` a subset of "outer race",
    "inner race", "roller", "cage"; ``scale`` multiplies the values (counts -> units);
    ``units`` ("g", "m/s2", "mm/s", "in/s", "um", "mil", ...) says what they are, converted
    to SI, and so the quantity; ``speed_tolerance`` the fraction around ``speed_rpm``
    within which the shaft speed is estimated from the recording (0: take it as stated);
    ``separation`` "cepstral" (prewhitening before the envelope), "none" (the raw signal, as
    for sizing, whose features are line amplitudes) or "auto" (the default: "none" for a
    millvib simulation file, whose fault has no roller slip and so is strictly periodic, which
    prewhitening would remove with the shaft's lines; "cepstral" for every other recording).
    Bad input raises MillvibError (a ValueError) naming the argument; a bad value of one
    argument, a :class:`~millvib.errors.ParameterError` whose ``key`` is its name.
    """
    settings = settings_from(settings, band=band, harmonics=harmonics, slip=slip,
                             components=components, speed_tolerance=speed_tolerance,
                             separation=separation)
    if isinstance(signal, str | os.PathLike):
        rec = read_recording(signal, column=column, fs_hz=fs, scale=scale, units=units,
                             quantity=quantity)
    else:
        rec = array_recording(signal, fs, scale=scale, units=units, quantity=quantity)
    return analyze_recording(rec, speed_rpm, settings, bearing=bearing, mill=mill,
                             natural_frequencies_hz=natural_frequencies_hz, quantity=quantity)


def _file_parts(rec: Recording) -> tuple[BearingGeometry | None, MillStructure | None]:
    p = rec.parameters
    if not p:
        return None, None
    return BearingGeometry(**p["bearing"]), MillStructure(**p["mill"])


def analyze_recording(
    rec: Recording,
    speed_rpm: float | None,
    settings: AnalysisSettings | None = None,
    *,
    bearing: BearingGeometry | None = None,
    mill: MillStructure | None = None,
    natural_frequencies_hz: Sequence[float] | None = None,
    quantity: str | None = None,
    names: Mapping[str, str] | None = None,
    **options: Any,
) -> AnalysisResult:
    """:func:`analyze` on a :class:`Recording` with ``settings`` (keywords ``options``
    replace its fields, as for :func:`analyze`); ``names`` maps an argument's key to the
    name its errors give it (default: the key)."""
    nm = Names(names)
    settings = settings_from(settings, **options)
    speed = rec.speed_rpm if speed_rpm is None else speed_rpm
    if speed is None:
        raise ParameterError(f"{nm['speed_rpm']}: required (the roll speed [r/min]) for "
                             f"{rec.source}", "speed_rpm")
    if not is_real(speed) or not math.isfinite(speed) or speed <= 0:
        raise ParameterError(f"{nm['speed_rpm']} = {speed!r}: must be a positive finite roll "
                             "speed [r/min]", "speed_rpm")
    speed = float(speed)
    for arg, value, cls in (("bearing", bearing, BearingGeometry),
                            ("mill", mill, MillStructure)):
        if value is not None and not isinstance(value, cls):
            raise TypeError(f"{arg}: expected a millvib.{cls.__name__} (or None), got "
                            f"{type(value).__name__}")
    file_bearing, file_mill = _file_parts(rec)
    bearing = bearing or file_bearing or BearingGeometry()
    mill = mill or file_mill or MillStructure()
    if quantity is None:
        quantity = rec.quantity or "acceleration"
    elif quantity not in QUANTITIES:
        raise ParameterError(f"{nm['quantity']} = {quantity!r}: allowed "
                             f"{', '.join(QUANTITIES)}", "quantity")
    elif rec.quantity is not None and quantity != rec.quantity:
        raise ParameterError(f"{nm['quantity']} = {quantity!r}: {rec.source} holds "
                             f"{rec.quantity}; leave it out or pick another column", "quantity")
    harmonics, slip, band = settings.harmonics, settings.slip, settings.band
    separation = settings.separation
    if separation == "auto":
        separation = "none" if rec.parameters else "cepstral"
    comps = settings.component_list

    x, fs = rec.values, rec.fs_hz
    fr = characteristic_frequencies(bearing, speed)
    all_lines = line_frequencies(fr)
    lines_hz = {name: all_lines[name] for c in comps for name in FAMILIES[c]}
    _check_length(rec, speed, fr.f_axis, lines_hz, nm["components"])
    _check_rate(rec, lines_hz, slip)

    f, a = amplitude_spectrum(x, 1.0 / fs)
    y = cepstral_prewhiten(x) if separation == "cepstral" else x
    kg = None
    width = (harmonics + 1) * max(lines_hz.values())
    if separation == "cepstral":
        width = max(width, MIN_BAND_FRACTION * fs)
    width = min(width, fs / 2.0)
    if band is None:
        kg = kurtogram(y, fs, min_width_hz=width)
        band_hz = (kg.best.lo_hz, kg.best.hi_hz)
        band_source = "kurtogram"
    else:
        env.check_band(band, fs, nm["band"])
        band_hz = band
        band_source = "given"
    fe, ae = env.envelope_spectrum(y, fs, band_hz)

    est = estimate_speed((f, a), speed, settings.speed_tolerance)
    if est.estimated_rpm != speed:
        fr = characteristic_frequencies(bearing, est.estimated_rpm)
        all_lines = line_frequencies(fr)
        lines_hz = {name: all_lines[name] for name in lines_hz}

    shaft = {"shaft_hz": fr.f_axis, "shaft_bins": SHAFT_BINS}
    found = (search_lines(f, a, "direct", lines_hz, harmonics, slip, **shaft)
             + search_lines(fe, ae, "envelope", lines_hz, harmonics, slip, **shaft))
    mods = {"f_axis": fr.f_axis, "FTF": fr.ftf}
    side = (search_sidebands(f, a, [ln for ln in found if ln.spectrum == "direct"], mods, slip,
                             **shaft)
            + search_sidebands(fe, ae, [ln for ln in found if ln.spectrum == "envelope"], mods,
                               slip, **shaft))
    bins = {"direct": float(f[1] - f[0]), "envelope": float(fe[1] - fe[0])}
    verdicts, grades = grade_components(found, side, comps, fr.f_axis, bins,
                                        {"direct": float(f[-1]), "envelope": float(fe[-1])})
    spectra = {"direct": (f, a), "envelope": (fe, ae)}
    found, side = corrected(found, spectra), corrected(side, spectra)

    natural = (tuple(float(v) for v in natural_frequencies_hz)
               if natural_frequencies_hz is not None else natural_frequencies(mill, bearing))
    detected_lines = {v.line for v in verdicts if v.detected}
    resonance = _resonance(found, detected_lines, natural, bearing)
    notes = list(rec.notes)
    speed_note = est.note()
    if speed_note:
        notes.append(speed_note)
    if band_source == "kurtogram" and kg is not None and kg.best.width_hz < fs / 2 - 1e-9:
        notes.append(f"demodulation band of largest spectral kurtosis ({kg.best.kurtosis:.3g}) "
                     f"among bands at least {width:.4g} Hz wide"
                     + (" (after cepstral prewhitening)" if separation == "cepstral" else ""))
    params = {"bearing": dataclasses.asdict(bearing), "mill": dataclasses.asdict(mill)}
    return AnalysisResult(
        speed_rpm=speed, fs_hz=fs, quantity=quantity, source=rec.source, signal=x,
        frequencies=fr, spectrum=(f, a), envelope=(fe, ae), band_hz=band_hz,
        band_source=band_source, kurtogram=kg, lines=found, sidebands=side,
        verdicts=verdicts, indicators=indicators(x), severity=severity(x, fs, quantity),
        natural_frequencies_hz=natural, resonance=resonance, harmonics=harmonics,
        slip=slip, parameters=params, notes=tuple(notes), grades=grades,
        speed_rpm_estimated=est.estimated_rpm, speed_source=est.source,
        separation=separation)


def _check_length(rec: Recording, speed: float, f_axis: float, lines_hz: dict[str, float],
                  flag: str) -> None:
    duration = rec.values.size / rec.fs_hz
    slowest = min(lines_hz, key=lambda k: lines_hz[k])
    need = max(MIN_REVOLUTIONS / f_axis, MIN_LINE_PERIODS / lines_hz[slowest])
    if duration < need * (1 - 1e-9):
        raise MillvibError(
            f"{rec.source}: {duration:.4g} s is too short at {speed:g} r/min "
            f"({duration * f_axis:.3g} shaft revolutions, {duration * lines_hz[slowest]:.3g} "
            f"periods of {slowest}); allowed: at least {MIN_REVOLUTIONS:g} revolutions and "
            f"{MIN_LINE_PERIODS:g} periods of every line searched, here {need:.4g} s (fewer "
            f"components with {flag} need less)")


def _check_rate(rec: Recording, lines_hz: dict[str, float], slip: float) -> None:
    nyquist = rec.fs_hz / 2.0
    name = max(lines_hz, key=lambda k: lines_hz[k])
    top = 2.0 * lines_hz[name] * (1 + slip) + 2.0 * rec.fs_hz / rec.values.size
    if top >= nyquist:
        raise MillvibError(
            f"{rec.fs_source} = {rec.fs_hz:g} Hz: too low for the lines searched (harmonic 2 "
            f"of {name} lies at {2 * lines_hz[name]:.4g} Hz); allowed: a sampling rate above "
            f"{2 * top:.4g} Hz, or fewer components")


def _resonance(found: list[Any], detected_lines: set[str], natural: tuple[float, ...],
               bearing: BearingGeometry) -> dict[str, Any]:
    """Detected harmonics near a natural frequency, and the speeds at which the detected
    race lines would meet f1 or f2 (:func:`millvib.analysis.resonance.resonance_speeds`)."""
    near = []
    for ln in found:
        if ln.name not in detected_lines or not ln.detected or not natural:
            continue
        dist = np.abs(np.asarray(natural) - ln.frequency_hz) / np.asarray(natural)
        m = int(np.argmin(dist))
        near.append({"name": ln.name, "harmonic": ln.harmonic, "spectrum": ln.spectrum,
                     "frequency_hz": ln.frequency_hz, "mode": f"f{m + 1}",
                     "mode_hz": natural[m], "distance": float(dist[m]),
                     "near": bool(dist[m] <= NEAR_NATURAL_RELATIVE)})
    sources = {"BPFO", "BPFI"} & detected_lines
    speeds = [r.as_dict() for r in resonance_speeds(bearing, natural) if r.source in sources]
    return {"natural_frequencies_hz": list(natural), "near_relative": NEAR_NATURAL_RELATIVE,
            "lines": near, "speeds": speeds}
