"""A phenomenological rolling-bearing vibration signal, independent of millvib's model.

After McFadden and Smith (J. Sound Vib. 96(1), 1984) and Randall and Antoni (Mech. Syst.
Signal Process. 25(2), 2011, section 2): a fault makes an impulse each time a roller meets
it; the intervals scatter randomly by ``slip`` (1-2 %); each impulse rings a structural
resonance of a few kHz; an inner-race defect turns with the shaft, so its impulses are
weighted by the load-zone distribution at its angle (sidebands at the shaft frequency); an
outer-race defect sits still in the load zone. Shaft harmonics stand for imbalance and
misalignment, white Gaussian noise for everything else. The SNR is the ratio of the fault
part's power to the noise's (shaft harmonics, being discrete, are not counted).

The characteristic frequencies are computed here from the textbook formulas, not by millvib.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

#: The paper's bearing (Table 2): rollers, roller diameter, pitch diameter [mm], angle [deg].
Z = 42
ROLLER_MM = 49.8
PITCH_MM = (900.0 + 710.0) / 2.0
ALPHA_DEG = 13.0 + 8.0 / 60.0 + 21.0 / 3600.0


def fault_frequencies(speed_rpm: float) -> dict[str, float]:
    """f_r, FTF, BPFO, BPFI, BSF [Hz] of the paper's bearing (fixed outer ring)."""
    fr = speed_rpm / 60.0
    r = ROLLER_MM * math.cos(math.radians(ALPHA_DEG)) / PITCH_MM
    ftf = fr / 2.0 * (1.0 - r)
    return {"fr": fr, "FTF": ftf, "BPFO": Z * ftf, "BPFI": Z * (fr - ftf),
            "BSF": PITCH_MM / (2.0 * ROLLER_MM) * fr * (1.0 - r * r)}


def bearing_signal(
    fault: str,
    *,
    fs: float = 25600.0,
    duration: float = 1.2,
    speed_rpm: float = 1200.0,
    snr_db: float = 0.0,
    slip: float = 0.015,
    frequency_error: float = 0.004,
    resonance_hz: float = 4000.0,
    damping: float = 0.05,
    shaft_amplitude: float = 0.5,
    seed: int = 0,
) -> np.ndarray:
    """``fault`` "outer", "inner" or "healthy"; returns the samples (arbitrary units, fault
    part of unit RMS). ``frequency_error`` shifts the true fault frequency from the nominal
    one (slip of the roller set, an inexact speed reading)."""
    rng = np.random.default_rng(seed)
    n = round(fs * duration)
    t = np.arange(n) / fs
    ff = fault_frequencies(speed_rpm)
    fr = ff["fr"]
    x = np.zeros(n)
    if fault in ("outer", "inner"):
        period = 1.0 / (ff["BPFO" if fault == "outer" else "BPFI"] * (1.0 + frequency_error))
        count = int(duration / period) + 2
        times = rng.uniform(0, period) + np.cumsum(
            period * (1.0 + slip * rng.standard_normal(count)))
        times = times[times < duration]
        amp = np.ones(times.size)
        if fault == "inner":
            theta = 2 * math.pi * fr * times + rng.uniform(0, 2 * math.pi)
            amp = np.clip(np.cos(theta), 0.0, None) ** 1.5  # load zone of +/- 90 deg
        train = np.zeros(n)
        np.add.at(train, np.round(times * fs).astype(int).clip(0, n - 1), amp)
        wn = 2 * math.pi * resonance_hz
        th = np.arange(int(8.0 / (damping * wn) * fs)) / fs
        ring = np.exp(-damping * wn * th) * np.sin(wn * math.sqrt(1 - damping**2) * th)
        x = scipy.signal.fftconvolve(train, ring)[:n]
        x /= np.sqrt(np.mean(x * x))
    noise = rng.standard_normal(n) * 10.0 ** (-snr_db / 20.0)
    shaft = sum(shaft_amplitude / k * np.cos(2 * math.pi * k * fr * t + rng.uniform(0, 6.3))
                for k in (1, 2, 3))
    return np.asarray(x + noise + shaft, dtype=float)
