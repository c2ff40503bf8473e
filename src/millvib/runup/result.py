"""The views of a run along a speed profile (a run-up), its order analysis and its Dataset.

A run-up is a :class:`millvib.simulate.SimulationResult` of ``simulate(params, settings,
speed=profile)``; :class:`RunupViews` gives it the views of this module.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.errors import MillvibError
from millvib.integrate.plan import RunPlan
from millvib.parameters import Parameters, SolverSettings
from millvib.runup.profile import SpeedProfile

if TYPE_CHECKING:
    import xarray as xr

    from millvib.runup import analysis

Array = NDArray[np.float64]

#: Value of the ``millvib_kind`` attribute of run-up files.
KIND = "runup"
#: Defaults of the stored analyses: STFT window [s], top of the map [Hz], top order, tracking
#: window [revolutions].
WINDOW_S = 0.5
MAX_FREQUENCY_HZ = 1000.0
MAX_ORDER = 60.0
TRACK_REVOLUTIONS = 6.0
#: Lines tracked over a run-up (stored and summarised).
TRACKED = ("BPFO", "BPFI")
#: How a run-up file stores its smooth series, time and speed (NetCDF; a zarr store ignores
#: these keys and keeps its default compressor): deflate level 1 after byte shuffling. The
#: noisy traces (x2, a2, bearing_force) are left uncompressed: deflate saves a quarter of
#: them at three times the writing time.
SERIES_ENCODING = {"zlib": True, "complevel": 1, "shuffle": True}


class RunupViews:
    """The views of a run along a speed profile, for :class:`millvib.simulate.SimulationResult`
    (whose ``profile`` they need): the speed and roll angle at each sample, the bearing
    lines' orders, the short-time spectrum, the angle-domain signal, the tracked lines, the
    run-up summary and Dataset. Their order analysis is the one of a measured run-up
    (:func:`millvib.analysis.orders.analyse_orders`)."""

    params: Parameters
    settings: SolverSettings
    plan: RunPlan
    elapsed_s: float

    @property
    def speed_profile(self) -> SpeedProfile:
        profile: SpeedProfile | None = getattr(self, "profile", None)
        if profile is None:
            raise MillvibError("a run at constant speed has no speed profile; simulate with "
                               "speed=SpeedProfile(...) for the run-up views")
        return profile

    # Given by the result class:
    @property
    def time(self) -> Array:
        raise NotImplementedError

    def signal(self, name: str) -> Array:
        raise NotImplementedError

    @property
    def natural_frequencies_hz(self) -> Array:
        raise NotImplementedError

    @cached_property
    def speed_rpm(self) -> Array:
        """Roll speed at each sample [r/min]."""
        return self.speed_profile.speed_at(self.time)

    @cached_property
    def roll_angle(self) -> Array:
        """Roll angle at each sample, the integral of omega_s [rad]."""
        return self.speed_profile.schedule(self.params.bearing).angles(self.time)[0]

    @property
    def orders(self) -> dict[str, float]:
        """Orders of the bearing lines (constant over the run-up)."""
        from millvib.runup import analysis  # scipy.signal: on first use

        return analysis.line_orders(self.params.bearing)

    def spectrogram(self, name: str = "x2", window_s: float = WINDOW_S,
                    max_frequency_hz: float = MAX_FREQUENCY_HZ) -> analysis.Spectrogram:
        """Short-time spectrum of a signal as a speed-frequency map."""
        from millvib.runup import analysis  # scipy.signal: on first use

        return analysis.spectrogram(self.signal(name), self.plan.dt_s, self.speed_rpm,
                                    window_s=window_s, max_frequency_hz=max_frequency_hz)

    def angle_signal(self, name: str = "x2", max_order: float = MAX_ORDER
                     ) -> analysis.AngleSignal:
        """A signal resampled at equal steps of roll angle."""
        from millvib.runup import analysis  # scipy.signal: on first use

        return analysis.resample_to_angle(self.signal(name), self.time, self.roll_angle,
                                          max_order)

    @property
    def track_revolutions(self) -> float:
        """Tracking window of the stored tracks: TRACK_REVOLUTIONS, or half the run's
        revolutions if it has fewer than twice that."""
        return min(TRACK_REVOLUTIONS, 0.25 * float(self.roll_angle[-1]) / np.pi)

    def track(self, line: str = "BPFI", name: str = "x2",
              revolutions: float = TRACK_REVOLUTIONS, step_revolutions: float = 0.5
              ) -> analysis.Track:
        """Amplitude of a bearing line (f_axis, FTF, BPFO, BPFI, 2BSF) over the run-up."""
        if line not in self.orders:
            raise MillvibError(f"line = {line!r}: allowed {', '.join(self.orders)}")
        profile = self.speed_profile
        from millvib.runup import analysis  # scipy.signal: on first use

        return analysis.track_order(self.angle_signal(name), self.orders[line],
                                    (profile.time_s, profile.speed_rpm),
                                    revolutions=revolutions,
                                    step_revolutions=step_revolutions)

    def order_analysis(self, name: str = "x2", max_order: float = MAX_ORDER
                       ) -> analysis.OrderAnalysis:
        """The order spectra of a signal (whole run and each half of its revolutions) and
        BPFO and BPFI tracked over the run: the analysis of a measured run-up
        (:func:`millvib.diagnosis.runup.analyze_runup`)."""
        sig = self.angle_signal(name, max_order)
        profile = self.speed_profile
        from millvib.runup import analysis  # scipy.signal: on first use

        return analysis.analyse_orders(
            sig, {line: self.orders[line] for line in TRACKED}, max_order,
            0.5 * float(sig.revolution[-1]), self.track_revolutions,
            (profile.time_s, profile.speed_rpm))

    def runup_summary(self) -> dict[str, Any]:
        """Headline numbers (the JSON of ``millvib runup``)."""
        out: dict[str, Any] = {
            "severity": self.params.fault.label, "profile": self.speed_profile.describe(),
            "dt_s": self.plan.dt_s, "n_steps": self.plan.n_steps,
            "duration_s": self.plan.duration_s, "backend": self.settings.backend,
            "elapsed_s": self.elapsed_s,
        }
        for line in TRACKED:
            tr = self.track(line, revolutions=self.track_revolutions)
            i = int(np.argmax(tr.amplitude))
            out[f"{line.lower()}_peak"] = {"amplitude_m": float(tr.amplitude[i]),
                                           "speed_rpm": float(tr.speed_rpm[i]),
                                           "time_s": float(tr.time_s[i])}
        return out

    def runup_dataset(self, window_s: float = WINDOW_S,
                      max_frequency_hz: float = MAX_FREQUENCY_HZ,
                      max_order: float = MAX_ORDER) -> xr.Dataset:
        """The run-up as a Dataset: x2, a2, bearing_force and speed_rpm over ``time``; the x2
        spectrogram over (stft_time, frequency) with its speed as a coordinate; the x2 order
        spectrum of the whole run and of each half; BPFO and BPFI tracked over speed."""
        return runup_dataset(self, window_s, max_frequency_hz, max_order)


_SERIES = {
    "x2": ("m", "work roll displacement"),
    "a2": ("m/s^2", "work roll acceleration (from the equations of motion)"),
    "bearing_force": ("N", "vertical bearing force F_b"),
}


def runup_dataset(r: RunupViews, window_s: float, max_frequency_hz: float,
                  max_order: float) -> xr.Dataset:
    import xarray as xr

    from millvib.io import provenance_attrs

    # The time series are stored in single precision (7 significant digits: the noise of
    # single-precision rounding lies some 140 dB below each trace, far below the model's
    # faintest lines); the time as sample numbers k with scale_factor dt_s, which reads back
    # as exactly k * dt_s, and the speed compressed (both smooth). The analyses below are
    # made in double precision.
    data: dict[str, Any] = {
        name: ("time", r.signal(name).astype(np.float32), {"units": u, "long_name": ln})
        for name, (u, ln) in _SERIES.items()
    }
    data["speed_rpm"] = ("time", r.speed_rpm.astype(np.float32),
                         {"units": "r/min", "long_name": "roll speed"})
    sg = r.spectrogram(window_s=min(window_s, 0.5 * r.plan.duration_s),
                       max_frequency_hz=max_frequency_hz)
    data["spectrogram"] = (("stft_time", "frequency"), sg.amplitude, {
        "units": "m", "long_name": "work roll displacement short-time amplitude spectrum "
        f"(Hann, {sg.window_s:.4g} s frames, single-sided peak)"})
    od = r.order_analysis("x2", max_order)
    orders, whole, (first, second), tracks = od.order, od.amplitude, od.halves, od.tracks
    for key, spec, what in (("order_amplitude", whole, "whole run"),
                            ("order_amplitude_first_half", first, "first half of the revolutions"),
                            ("order_amplitude_second_half", second,
                             "second half of the revolutions")):
        data[key] = ("order", spec, {"units": "m", "long_name": "work roll displacement order "
                                     f"spectrum, {what} (Hann, single-sided peak)"})
    for line, tr in tracks.items():
        data[f"track_{line.lower()}"] = ("track_time", tr.amplitude, {
            "units": "m", "long_name": f"work roll displacement at the {line} order "
            f"{tr.order:.5g} ({tr.revolutions:.3g}-revolution Hann windows)"})
    any_track = tracks["BPFI"]
    ds = xr.Dataset(data, coords={
        "time": ("time", r.time, {"units": "s", "long_name": "time from rest"}),
        "frequency": ("frequency", sg.frequency_hz, {"units": "Hz", "long_name": "frequency"}),
        "stft_time": ("stft_time", sg.time_s, {"units": "s", "long_name": "frame centre"}),
        "stft_speed_rpm": ("stft_time", sg.speed_rpm, {"units": "r/min",
                                                        "long_name": "roll speed at frame centre"}),
        "order": ("order", orders, {"units": "1", "long_name": "order of the shaft frequency"}),
        "track_time": ("track_time", any_track.time_s, {"units": "s",
                                                        "long_name": "window centre"}),
        "track_speed_rpm": ("track_time", any_track.speed_rpm, {
            "units": "r/min", "long_name": "roll speed at window centre"}),
    })
    ds["speed_rpm"].encoding.update(SERIES_ENCODING)
    ds["time"].encoding.update({"dtype": "int64", "scale_factor": r.plan.dt_s,
                                "_FillValue": None, **SERIES_ENCODING})
    attrs = provenance_attrs(r.params, r.settings)
    profile = r.speed_profile
    attrs.update({
        "millvib_kind": KIND, "profile_time_s": profile.time_s,
        "profile_speed_rpm": profile.speed_rpm, "dt_s": r.plan.dt_s,
        "n_steps": r.plan.n_steps, "duration_s": r.plan.duration_s,
        "dt_rule_s": r.plan.dt_rule_s, "dt_rule": r.plan.rule, "elapsed_s": r.elapsed_s,
        "natural_frequencies_hz": np.asarray(r.natural_frequencies_hz),
    })
    per_rpm = characteristic_frequencies(r.params.bearing, 1.0)
    for key, value in per_rpm.as_dict().items():
        attrs[f"{key}_hz_per_rpm"] = value
    for line, order in r.orders.items():
        attrs[f"order_{line.lower()}"] = order
    ds.attrs.update(attrs)
    return ds
