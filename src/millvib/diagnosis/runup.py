"""Diagnosis of a measured run-up (or coast-down): the roll speed varies over the recording.

The speed comes per sample, either given (a speed channel [r/min], checked by
:func:`~millvib.diagnosis.tacho.check_speed`) or from a once-per-revolution tacho channel
(:func:`~millvib.diagnosis.tacho.speed_from_tacho`). :func:`analyze_runup` then computes, with
the array functions of :mod:`millvib.analysis.orders`:

- the short-time spectrum as a speed-frequency map (with the fault lines, which are straight
  lines through the origin, and the natural frequencies);
- the order spectrum of the signal resampled to the shaft angle (orders of f_axis, eq. 22-27
  divided by f_axis) and of its squared envelope in the demodulation band (kurtogram or
  given), in which an impulse train at a fault's order makes lines at that order;
- for FTF, BPFO, BPFI and 2xBSF, harmonics 1..``harmonics`` searched in both order spectra
  within +/- ``slip`` of the order plus one order cell (1 / revolutions), at most
  :data:`MAX_HALF_WINDOW_ORDERS` on each side (so a window never reaches half an order from
  its line, however high the harmonic), with the SNR against the local median floor and the
  noise-calibrated threshold, shaft and cage sidebands, and the verdict per component by the
  rule of :mod:`millvib.diagnosis.verdict` (fundamental and one more harmonic; roller and
  cage orders on a shaft harmonic or on a detected race line's sidebands do not count);
- shaft orders kept apart (:func:`search_order`): a window leaves out
  :data:`SHAFT_GUARD_CELLS` order cells around every integer order (the main lobe of a
  shaft harmonic k x f_axis); a harmonic expected within them is indistinguishable from
  shaft order k, and so is a peak that the leakage of the shaft line next to it can explain
  (within :data:`SHAFT_LEAKAGE_MARGIN` of the Hann window's sidelobe envelope); neither
  counts, and each is reported with its ``shaft_order``;
- the amplitude of every harmonic and sideband corrected for its position between the
  order spectrum's bins (:func:`millvib.analysis.spectrum.peak_amplitude`; the SNR keeps
  comparing bin values, as the threshold does);
- the BPFO and BPFI amplitudes tracked over speed, in the signal and in its envelope.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike, NDArray

from millvib.analysis import envelope as env
from millvib.analysis import orders as od
from millvib.analysis.kurtogram import kurtogram
from millvib.analysis.spectrum import PEAK_AMPLITUDE_METHOD, peak_amplitude
from millvib.bearing.kinematics import characteristic_frequencies
from millvib.diagnosis.lines import LineResult, search_sidebands, search_window
from millvib.diagnosis.settings import AnalysisSettings, settings_from
from millvib.diagnosis.signals import QUANTITIES, check_fs, check_samples
from millvib.diagnosis.tacho import GLITCH_FRACTION as GLITCH_FRACTION
from millvib.diagnosis.tacho import GLITCH_WINDOW as GLITCH_WINDOW
from millvib.diagnosis.tacho import MIN_PULSES as MIN_PULSES
from millvib.diagnosis.tacho import TACHO_SUBORDER_FLOOR_RATIO as TACHO_SUBORDER_FLOOR_RATIO
from millvib.diagnosis.tacho import check_speed as check_speed
from millvib.diagnosis.tacho import speed_from_tacho as speed_from_tacho
from millvib.diagnosis.tacho import tacho_speed_warning as tacho_speed_warning
from millvib.diagnosis.verdict import COMPONENTS, RULE, ComponentVerdict, judge
from millvib.errors import MillvibError, Names, ParameterError
from millvib.parameters import BearingGeometry

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

#: The run-up analysis's defaults: 3 harmonics of each line (a run-up's order spectrum is
#: read line by line; the steady analysis searches 5).
RUNUP_SETTINGS = AnalysisSettings(harmonics=3)
#: Fewest shaft revolutions in a run-up analysed.
MIN_REVOLUTIONS = 12.0
#: Line names searched, with the key of :func:`millvib.analysis.orders.line_orders`.
ORDER_LINES = {"FTF": "FTF", "BPFO": "BPFO", "BPFI": "BPFI", "2xBSF": "2BSF"}
#: Lines tracked over speed.
TRACKED = ("BPFO", "BPFI")
#: Revolutions per window of a track.
TRACK_REVOLUTIONS = 6.0
#: Widest half-width of a harmonic's search window [orders]: below half an order, so that
#: a window holds at most the one shaft order nearest to its line.
MAX_HALF_WINDOW_ORDERS = 0.4
#: Order cells (1 / revolutions) on each side of an integer order that a search window
#: leaves out: the main lobe of a shaft harmonic in the Hann-windowed order spectrum.
SHAFT_GUARD_CELLS = 2.0
#: A peak beside a shaft line counts only above this many times the line's leakage there
#: (the Hann sidelobe envelope 1 / (pi d (d^2 - 1)) at d cells, times the line's peak).
SHAFT_LEAKAGE_MARGIN = 4.0


def _leakage(d_cells: float) -> float:
    """Upper envelope of the Hann window's spectrum at ``d_cells`` natural bins (> 1) from
    a line, relative to the line's peak: |sin(pi d)| / (pi d |1 - d^2|) <= 1/(pi d (d^2-1))."""
    d = max(abs(d_cells), SHAFT_GUARD_CELLS)
    return 1.0 / (math.pi * d * (d * d - 1.0))


def search_order(order: Array, amp: Array, expected: float, half: float, cell: float,
                 name: str, harmonic: int, spectrum: str
                 ) -> tuple[LineResult | None, int | None]:
    """Harmonic ``harmonic`` of line ``name`` expected at order ``expected``, searched in
    ``expected`` +/- ``half`` [orders] of an order spectrum with order cell ``cell``
    (1 / revolutions) kept apart from the shaft orders. Returns the peak found (None where
    the window leaves the spectrum) and the shaft order it cannot be told from (None when it
    can): the expected order lies within :data:`SHAFT_GUARD_CELLS` cells of an integer order
    k, or the peak found is no more than :data:`SHAFT_LEAKAGE_MARGIN` times the leakage of
    the shaft line k next to it. A window holding an integer order is cut short of its
    guard cells on that side. Such a peak is returned with ``detected`` False."""
    lo, hi = expected - half, expected + half
    guard = SHAFT_GUARD_CELLS * cell
    near = [k for k in (math.floor(expected), math.ceil(expected)) if k >= 1]
    for k in near:
        if abs(expected - k) <= guard:
            hit = search_window(order, amp, lo, hi, name, harmonic, spectrum, expected)
            return (None if hit is None else dataclasses.replace(hit, detected=False)), k
    for k in near:
        if lo < k + guard and k - guard < hi:  # the window reaches k's main lobe: cut it
            if k > expected:
                hi = min(hi, k - guard)
            else:
                lo = max(lo, k + guard)
    hit = search_window(order, amp, lo, hi, name, harmonic, spectrum, expected)
    if hit is None or not hit.detected:
        return hit, None
    df = float(order[1] - order[0])
    for k in near:
        i0, i1 = max(0, math.floor((k - cell) / df)), math.ceil((k + cell) / df) + 1
        shaft = float(np.max(amp[i0:i1])) if i0 < amp.size else 0.0
        leak = shaft * _leakage((hit.frequency_hz - k) / cell)
        if hit.amplitude <= SHAFT_LEAKAGE_MARGIN * leak:
            return dataclasses.replace(hit, detected=False), k
    return hit, None


@dataclass(frozen=True)
class RunupAnalysis:
    """The analysis of one run-up; amplitudes in the recording's units (squared for the
    envelope). ``orders`` are the lines' orders of f_axis; ``found`` the harmonics searched."""

    fs_hz: float
    quantity: str
    source: str
    signal: Array
    speed_rpm: Array
    orders: dict[str, float]
    spectrogram: od.Spectrogram
    order_axis: Array
    order_amplitude: Array
    order_halves: tuple[Array, Array]
    envelope_order_amplitude: Array
    band_hz: tuple[float, float]
    band_source: str
    found: list[LineResult]
    sidebands: list[LineResult]
    verdicts: list[ComponentVerdict]
    tracks: dict[str, od.Track]
    envelope_tracks: dict[str, od.Track]
    natural_frequencies_hz: tuple[float, ...]
    parameters: dict[str, Any]
    revolutions: float
    #: (spectrum, line name, harmonic) -> the shaft order it cannot be told from.
    shaft_orders: dict[tuple[str, str, int], int] = dataclasses.field(default_factory=dict)
    #: The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`).
    kind: ClassVar[str] = "runup_analysis"

    @property
    def units(self) -> str:
        return QUANTITIES[self.quantity]

    @property
    def detected(self) -> list[str]:
        """Lines of the components detected by the rule of :mod:`millvib.diagnosis.verdict`
        applied to the order spectra (orders in place of frequencies, f_axis = order 1)."""
        return [v.line for v in self.verdicts if v.detected]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: speed range, orders found, track maxima."""
        def peak(tr: od.Track) -> dict[str, float]:
            k = int(np.argmax(tr.amplitude))
            return {"speed_rpm": float(tr.speed_rpm[k]), "time_s": float(tr.time_s[k]),
                    "amplitude": float(tr.amplitude[k])}

        return {
            "source": self.source, "fs_hz": self.fs_hz, "quantity": self.quantity,
            "units": self.units, "duration_s": self.signal.size / self.fs_hz,
            "speed_range_rpm": [float(self.speed_rpm.min()), float(self.speed_rpm.max())],
            "revolutions": self.revolutions, "band_hz": list(self.band_hz),
            "band_source": self.band_source,
            "line_orders": dict(self.orders),
            "amplitude_method": PEAK_AMPLITUDE_METHOD,
            "orders": [self._order_entry(f) for f in self.found],
            "sidebands": [self._order_entry(f) for f in self.sidebands],
            "components": [v.as_dict() for v in self.verdicts],
            "detected": self.detected, "rule": RULE,
            "tracks": {n: {"direct": peak(self.tracks[n]),
                           "envelope": peak(self.envelope_tracks[n])} for n in TRACKED},
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
        }

    def _order_entry(self, f: LineResult) -> dict[str, Any]:
        """One harmonic or sideband of an order spectrum, with orders named as orders:
        ``expected_order`` and the ``order`` found (multiples of f_axis); a sideband's
        ``sideband`` (+/- j) and ``modulator``; ``shaft_order`` the integer order it cannot
        be told from, or None."""
        d: dict[str, Any] = {"name": f.name, "harmonic": f.harmonic, "spectrum": f.spectrum}
        if f.modulator:
            d.update(sideband=f.order, modulator=f.modulator)
        d.update(expected_order=f.expected_hz, order=f.frequency_hz, amplitude=f.amplitude,
                 floor=f.floor, snr_db=f.snr_db, threshold_db=f.threshold_db,
                 detected=f.detected)
        if not f.modulator:
            d["shaft_order"] = self.shaft_orders.get((f.spectrum, f.name, f.harmonic))
        return d

    def plot(self, path: str | None = None) -> Figure:
        """The run-up figures of the file (:func:`millvib.plotting.runup.plot_runup`)."""
        from millvib.plotting.runup import plot_runup

        fig = plot_runup(self.to_xarray())
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig

    def to_xarray(self) -> xr.Dataset:
        """Time series, speed, spectrogram over (time, frequency) with the speed as a
        coordinate, order spectra and tracks; variable names as in a simulated run-up file,
        so :func:`millvib.plotting.runup.plot_runup` draws it."""
        import json

        import xarray as xr

        from millvib.io import SCHEMA_VERSION
        from millvib.version import __version__

        u, sg = self.units, self.spectrogram
        t = np.arange(self.signal.size) / self.fs_hz
        first, second = self.order_halves
        data: dict[str, Any] = {
            "signal": ("time", self.signal, {"units": u, "long_name": self.quantity}),
            "speed_rpm": ("time", self.speed_rpm, {"units": "r/min", "long_name": "roll speed"}),
            "spectrogram": (("stft_time", "frequency"), sg.amplitude, {
                "units": u, "long_name": f"short-time amplitude spectrum (Hann, "
                f"{sg.window_s:.4g} s frames, single-sided peak)"}),
            "order_amplitude": ("order", self.order_amplitude, {"units": u}),
            "order_amplitude_first_half": ("order", first, {"units": u}),
            "order_amplitude_second_half": ("order", second, {"units": u}),
            "envelope_order_amplitude": ("order", self.envelope_order_amplitude, {
                "units": f"({u})^2", "long_name": "order spectrum of the squared envelope"}),
        }
        for n in TRACKED:
            data[f"track_{n.lower()}"] = ("track_time", self.tracks[n].amplitude, {"units": u})
            data[f"envelope_track_{n.lower()}"] = (
                "track_time", self.envelope_tracks[n].amplitude, {"units": f"({u})^2"})
        tr = self.tracks[TRACKED[0]]
        coords = {
            "time": ("time", t, {"units": "s"}),
            "frequency": ("frequency", sg.frequency_hz, {"units": "Hz"}),
            "stft_time": ("stft_time", sg.time_s, {"units": "s"}),
            "stft_speed_rpm": ("stft_time", sg.speed_rpm, {"units": "r/min"}),
            "order": ("order", self.order_axis, {"units": "1"}),
            "track_time": ("track_time", tr.time_s, {"units": "s"}),
            "track_speed_rpm": ("track_time", tr.speed_rpm, {"units": "r/min"}),
        }
        attrs: dict[str, Any] = {
            "millvib_kind": self.kind, "millvib_version": __version__,
            "schema_version": SCHEMA_VERSION, "millvib_schema_version": SCHEMA_VERSION,
            "source": self.source, "fs_hz": self.fs_hz,
            "quantity": self.quantity, "band_hz": np.asarray(self.band_hz),
            "band_source": self.band_source, "fault.label": "measured run-up",
            "amplitude_label": f"{self.quantity} amplitude [{u}]",
            "natural_frequencies_hz": np.asarray(self.natural_frequencies_hz),
            "detected": ",".join(self.detected), "parameters_json": json.dumps(self.parameters),
            "orders_json": json.dumps(self.to_dict()["orders"]),
        }
        bearing = BearingGeometry(**self.parameters["bearing"])
        for key, value in characteristic_frequencies(bearing, 1.0).as_dict().items():
            attrs[f"{key}_hz_per_rpm"] = value
        attrs["order_f_axis"] = 1.0
        for name, value in self.orders.items():
            attrs[f"order_{ORDER_LINES[name].lower()}"] = value
        return xr.Dataset(data, coords=coords, attrs=attrs)


def analyze_runup(
    signal: ArrayLike,
    fs_hz: float,
    speed_rpm: ArrayLike,
    settings: AnalysisSettings | None = None,
    *,
    bearing: BearingGeometry | None = None,
    quantity: str = "acceleration",
    natural_frequencies_hz: tuple[float, ...] | None = None,
    band: tuple[float, float] | None = None,
    harmonics: int | None = None,
    slip: float | None = None,
    window_s: float | None = None,
    source: str = "signal",
    names: Mapping[str, str] | None = None,
) -> RunupAnalysis:
    """Analyse a run-up: ``signal`` sampled at ``fs_hz`` [Hz] with the roll speed
    ``speed_rpm`` [r/min] at every sample, for ``bearing`` (default: the paper's), with the
    ``band``, ``harmonics`` and ``slip`` of ``settings`` (an
    :class:`~millvib.diagnosis.settings.AnalysisSettings`; default :data:`RUNUP_SETTINGS`),
    which the keywords of the same names replace. The order spectra reach 1.2 x the highest
    harmonic searched; the speed-frequency map reaches the larger of 1 kHz and 1.2 x the
    highest natural frequency (at most 0.45 fs); frames of ``window_s`` [s] (default: the
    recording / 40, between 0.05 and 0.5 s). ``names`` maps an argument's key
    (``speed_rpm``, ``band``, ``quantity``, ``harmonics``) to the name its errors give it."""
    nm = Names(names)
    settings = settings_from(RUNUP_SETTINGS if settings is None else settings, band=band,
                             harmonics=harmonics, slip=slip)
    fs = check_fs(fs_hz, "fs")
    x = check_samples(signal, source)
    speed = check_speed(speed_rpm, x.size, nm["speed_rpm"])
    if quantity not in QUANTITIES:
        raise ParameterError(f"{nm['quantity']} = {quantity!r}: allowed "
                             f"{', '.join(QUANTITIES)}", "quantity")
    harmonics, slip, band = settings.harmonics, settings.slip, settings.band
    bearing = bearing or BearingGeometry()
    if natural_frequencies_hz is None:
        from millvib.diagnosis.pipeline import natural_frequencies
        from millvib.parameters import MillStructure

        natural_frequencies_hz = natural_frequencies(MillStructure(), bearing)
    natural = tuple(float(v) for v in natural_frequencies_hz)
    t = np.arange(x.size) / fs
    angle = scipy.integrate.cumulative_trapezoid(2 * np.pi * speed / 60.0, t, initial=0.0)
    n_rev = float(angle[-1] / (2 * np.pi))
    if n_rev < MIN_REVOLUTIONS:
        raise ParameterError(f"{nm['speed_rpm']}: the recording spans {n_rev:.3g} shaft "
                             f"revolutions at these speeds ({float(speed.min()):.4g}-"
                             f"{float(speed.max()):.4g}); at least {MIN_REVOLUTIONS:g} needed "
                             "for order analysis (a speed in Hz or rev/s? give r/min: x 60)",
                             "speed_rpm")
    all_orders = od.line_orders(bearing)
    orders = {n: all_orders[k] for n, k in ORDER_LINES.items()}
    max_order = 1.2 * harmonics * max(orders.values()) * (1 + slip) + 2.0
    f_hi = float(speed.max()) / 60.0
    if max_order * f_hi > 0.45 * fs:
        raise MillvibError(f"fs = {fs:g} Hz: too low for order {max_order:.3g} at "
                           f"{speed.max():.0f} r/min ({max_order * f_hi:.4g} Hz); allowed: "
                           f"fs above {max_order * f_hi / 0.45:.4g} Hz, or fewer {nm['harmonics']}")

    top = min(0.45 * fs, max(1000.0, 1.2 * max(natural, default=0.0)))
    win = window_s if window_s is not None else min(0.5, max(0.05, x.size / fs / 40))
    sg = od.spectrogram(x, 1.0 / fs, speed, window_s=win, max_frequency_hz=top)

    width = min(3.0 * max(orders.values()) * f_hi, fs / 2.0)
    if band is None:
        kg = kurtogram(x, fs, min_width_hz=width)
        band_hz, band_source = (kg.best.lo_hz, kg.best.hi_hz), "kurtogram"
    else:
        band_hz = band
        env.check_band(band_hz, fs, nm["band"])
        band_source = "given"
    se = env.squared_envelope(env.bandpass(x, fs, band_hz))

    direct = od.resample_to_angle(x, t, angle, max_order)
    envelope = od.resample_to_angle(se, t, angle, max_order, direct.samples_per_rev)
    timeline = (t, speed)
    revs = min(TRACK_REVOLUTIONS, n_rev / 2)
    shared = od.analyse_orders(direct, {n: orders[n] for n in TRACKED}, max_order, 0.5 * n_rev,
                               revs, timeline)
    ax, amp, (first, second), tracks = shared.order, shared.amplitude, shared.halves, shared.tracks
    _, env_amp = od.order_spectrum(envelope, max_order=max_order, n_fft=shared.n_fft)

    cell = 1.0 / n_rev  # order resolution of the whole run
    resolution = direct.samples_per_rev / max(direct.x.size - 1, 1)  # natural bin [orders]
    found: list[LineResult] = []
    shaft_orders: dict[tuple[str, str, int], int] = {}
    for spectrum, a in (("direct", amp), ("envelope", env_amp)):
        for name, o in orders.items():
            for k in range(1, harmonics + 1):
                c = k * o
                half = min(c * slip + cell, MAX_HALF_WINDOW_ORDERS)
                hit, shaft = search_order(ax, a, c, half, cell, name, k, spectrum)
                if hit is not None:
                    found.append(hit)
                    if shaft is not None:
                        shaft_orders[(spectrum, name, k)] = shaft
    mods = {"f_axis": 1.0, "FTF": orders["FTF"]}
    side = [sb for spectrum, a in (("direct", amp), ("envelope", env_amp))
            for sb in search_sidebands(ax, a, [f for f in found if f.spectrum == spectrum],
                                       mods, slip)]
    spectra = {"direct": amp, "envelope": env_amp}
    found = [_corrected(f, ax, spectra[f.spectrum], resolution) for f in found]
    side = [_corrected(f, ax, spectra[f.spectrum], resolution) for f in side]
    # The rule of the steady analysis, with orders for frequencies (f_axis is order 1) and
    # the order resolution of the whole run as the bin that decides coincidences.
    verdicts = judge(found, side, list(COMPONENTS), 1.0, {"direct": cell, "envelope": cell})

    env_tracks = {n: od.track_order(envelope, orders[n], timeline, revs) for n in TRACKED}
    params = {"bearing": dataclasses.asdict(bearing)}
    return RunupAnalysis(
        fs_hz=fs, quantity=quantity, source=source, signal=x, speed_rpm=speed, orders=orders,
        spectrogram=sg, order_axis=ax, order_amplitude=amp, order_halves=(first, second),
        envelope_order_amplitude=env_amp, band_hz=band_hz, band_source=band_source,
        found=found, sidebands=side, verdicts=verdicts, tracks=tracks, envelope_tracks=env_tracks,
        natural_frequencies_hz=natural, parameters=params, revolutions=n_rev,
        shaft_orders=shaft_orders)


def _corrected(line: LineResult, order: Array, amp: Array, resolution: float) -> LineResult:
    """``line`` with its amplitude corrected for its position between bins
    (:func:`millvib.analysis.spectrum.peak_amplitude`); a window without a peak keeps 0."""
    if not line.amplitude > 0:
        return line
    df = float(order[1] - order[0])
    i = round(line.frequency_hz / df)
    return dataclasses.replace(line, amplitude=peak_amplitude(order, amp, i, resolution))

