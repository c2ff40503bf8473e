"""Recordings of known faults for the identification tests: the model run at sizes (and an
inner-pit phase and settling time) the fit is not told, resampled to a DAQ's 25.6 kHz with
scipy's polyphase resampler, plus white noise of 5 % of the signal's RMS."""

from __future__ import annotations

import warnings

import numpy as np
import scipy.signal

from millvib.parameters import CompoundFault, Operation, Parameters, SolverSettings
from millvib.simulate import simulate

DAQ_HZ = 25600.0


def recording(outer_mm: float, area_mm2: float, rpm: float, duration_s: float,
              noise: float = 0.05, seed: int = 1, phase_deg: float = 37.0
              ) -> np.ndarray:
    """Work-roll acceleration [m/s^2] at :data:`DAQ_HZ`; a healthy bearing (both sizes 0)
    gives white noise of 1e-3 m/s^2 (its model response is round-off)."""
    fault = CompoundFault.from_area(outer_mm, area_mm2) if area_mm2 > 0 else CompoundFault(
        outer_width_mm=outer_mm, inner_axial_mm=0.0, inner_circumferential_mm=0.0)
    p = Parameters(fault=fault, operation=Operation(speed_rpm=rpm,
                                                    inner_fault_start_deg=phase_deg))
    # a finer step than the fit's and a longer settling: not the fit's own grid
    s = SolverSettings(min_window_s=duration_s, min_window_revolutions=0.0, settle_s=0.47,
                       steps_per_period=30)  # 60 samples a period (the fit: 40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # run warnings (short window) are not the point here
        run = simulate(p, s)
    a2 = run.steady("a2")
    fs_model = 1.0 / run.plan.dt_s
    n = round(duration_s * DAQ_HZ)
    t_model = np.arange(a2.size) / fs_model
    # band-limit, then interpolate onto the DAQ's clock (an anti-aliased DAQ)
    sos = scipy.signal.butter(8, 0.45 * DAQ_HZ, fs=fs_model, output="sos")
    smooth = scipy.signal.sosfiltfilt(sos, a2)
    x = np.interp(np.arange(n) / DAQ_HZ, t_model, smooth)
    rng = np.random.default_rng(seed)
    rms = float(np.sqrt(np.mean(x * x)))
    level = noise * rms if rms > 1e-9 else 1e-3
    return x + level * rng.standard_normal(n)
