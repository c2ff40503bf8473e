"""The result of a run-up, its analyses and its Dataset."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.errors import MillvibError
from millvib.mill import model
from millvib.parameters import Parameters, SolverSettings
from millvib.runup import analysis
from millvib.runup.profile import SpeedProfile
from millvib.simulate import RunPlan, natural_frequencies

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

#: Value of the ``millvib_kind`` attribute of run-up files.
KIND = "runup"
#: Defaults of the stored analyses: STFT window [s], top of the map [Hz], top order, tracking
#: window [revolutions].
WINDOW_S = 0.5
MAX_FREQUENCY_HZ = 1000.0
MAX_ORDER = 60.0
TRACK_REVOLUTIONS = 6.0
#: How a run-up file stores its smooth series, time and speed (NetCDF; a zarr store ignores
#: these keys and keeps its default compressor): deflate level 1 after byte shuffling. The
#: noisy traces (x2, a2, bearing_force) are left uncompressed: deflate saves a quarter of
#: them at three times the writing time.
SERIES_ENCODING = {"zlib": True, "complevel": 1, "shuffle": True}


@dataclass(frozen=True, eq=False)
class RunupResult:
    """A whole run-up from rest: states at t_k = k*dt, the bearing force, and analyses of
    the work-roll displacement x2."""

    params: Parameters
    settings: SolverSettings
    profile: SpeedProfile
    plan: RunPlan
    states: Array  #: (n_steps + 1, 6), columns ``STATE_LABELS`` [m, m/s]
    bearing_force: Array  #: F_b at each sample [N]
    elapsed_s: float = float("nan")  #: wall time of the integration [s]
    #: The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`).
    kind: ClassVar[str] = KIND

    def __repr__(self) -> str:
        return (f"RunupResult({self.params.fault.label}, {self.profile.describe()}, "
                f"{self.plan.n_steps} steps of {self.plan.dt_s:.3g} s, "
                f"{self.settings.backend} backend)")

    @property
    def time(self) -> Array:
        """Sample times [s]."""
        return np.arange(self.states.shape[0], dtype=np.float64) * self.plan.dt_s

    @cached_property
    def speed_rpm(self) -> Array:
        """Roll speed at each sample [r/min]."""
        return self.profile.speed_at(self.time)

    @cached_property
    def roll_angle(self) -> Array:
        """Roll angle at each sample, the integral of omega_s [rad]."""
        return self.profile.schedule(self.params.bearing).angles(self.time)[0]

    def signal(self, name: str) -> Array:
        """x1..x3, v1..v3, a2 (eq. 25) or bearing_force at every sample."""
        if name in model.STATE_LABELS:
            return self.states[:, model.STATE_LABELS.index(name)]
        if name == "a2":
            c = model.prepare(self.params)
            return model.accelerations(self.states[:, :3].T, self.states[:, 3:].T,
                                       self.bearing_force, c)[1]
        if name == "bearing_force":
            return self.bearing_force
        raise MillvibError(f"signal = {name!r}: allowed x1..x3, v1..v3, a2, bearing_force")

    @cached_property
    def natural_frequencies_hz(self) -> Array:
        return natural_frequencies(self.params)

    @property
    def orders(self) -> dict[str, float]:
        """Orders of the bearing lines (constant over the run-up)."""
        return analysis.line_orders(self.params.bearing)

    def spectrogram(self, name: str = "x2", window_s: float = WINDOW_S,
                    max_frequency_hz: float = MAX_FREQUENCY_HZ) -> analysis.Spectrogram:
        """Short-time spectrum of a signal as a speed-frequency map."""
        return analysis.spectrogram(self.signal(name), self.plan.dt_s, self.speed_rpm,
                                    window_s=window_s, max_frequency_hz=max_frequency_hz)

    def angle_signal(self, name: str = "x2", max_order: float = MAX_ORDER
                     ) -> analysis.AngleSignal:
        """A signal resampled at equal steps of roll angle."""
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
        return analysis.track_order(self.angle_signal(name), self.orders[line],
                                    (self.profile.time_s, self.profile.speed_rpm),
                                    revolutions=revolutions,
                                    step_revolutions=step_revolutions)

    def to_xarray(self, window_s: float = WINDOW_S, max_frequency_hz: float = MAX_FREQUENCY_HZ,
                  max_order: float = MAX_ORDER) -> xr.Dataset:
        """The run-up as a Dataset: x2, a2, bearing_force and speed_rpm over ``time``; the x2
        spectrogram over (stft_time, frequency) with its speed as a coordinate; the x2 order
        spectrum of the whole run and of each half; BPFO and BPFI tracked over speed."""
        return runup_dataset(self, window_s, max_frequency_hz, max_order)

    def plot(self, path: str | None = None) -> Figure:
        """The run-up figures: speed-frequency map, order spectra, tracked lines."""
        from millvib.plotting.runup import plot_runup

        fig = plot_runup(self.to_xarray())
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``millvib runup --json`` (:meth:`summary`)."""
        return self.summary()

    def summary(self) -> dict[str, Any]:
        """Headline numbers (the JSON of ``millvib runup``)."""
        out: dict[str, Any] = {
            "severity": self.params.fault.label, "profile": self.profile.describe(),
            "dt_s": self.plan.dt_s, "n_steps": self.plan.n_steps,
            "duration_s": self.plan.duration_s, "backend": self.settings.backend,
            "elapsed_s": self.elapsed_s,
        }
        for line in ("BPFO", "BPFI"):
            tr = self.track(line, revolutions=self.track_revolutions)
            i = int(np.argmax(tr.amplitude))
            out[f"{line.lower()}_peak"] = {"amplitude_m": float(tr.amplitude[i]),
                                           "speed_rpm": float(tr.speed_rpm[i]),
                                           "time_s": float(tr.time_s[i])}
        return out


_SERIES = {
    "x2": ("m", "work roll displacement"),
    "a2": ("m/s^2", "work roll acceleration (from the equations of motion)"),
    "bearing_force": ("N", "vertical bearing force F_b"),
}


def runup_dataset(r: RunupResult, window_s: float, max_frequency_hz: float,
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
    sig = r.angle_signal("x2", max_order)
    n_rev = float(sig.revolution[-1])
    n_fft = int(2 ** np.ceil(np.log2(sig.x.size)))
    orders, whole = analysis.order_spectrum(sig, max_order=max_order, n_fft=n_fft)
    _, first = analysis.order_spectrum(sig, 0.0, 0.5 * n_rev, max_order, n_fft)
    _, second = analysis.order_spectrum(sig, 0.5 * n_rev, None, max_order, n_fft)
    for key, spec, what in (("order_amplitude", whole, "whole run"),
                            ("order_amplitude_first_half", first, "first half of the revolutions"),
                            ("order_amplitude_second_half", second,
                             "second half of the revolutions")):
        data[key] = ("order", spec, {"units": "m", "long_name": "work roll displacement order "
                                     f"spectrum, {what} (Hann, single-sided peak)"})
    revs = r.track_revolutions
    tracks = {line: analysis.track_order(sig, r.orders[line],
                                         (r.profile.time_s, r.profile.speed_rpm), revs)
              for line in ("BPFO", "BPFI")}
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
    attrs.update({
        "millvib_kind": KIND, "profile_time_s": r.profile.time_s,
        "profile_speed_rpm": r.profile.speed_rpm, "dt_s": r.plan.dt_s,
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
