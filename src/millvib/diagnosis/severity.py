"""Vibration severity: RMS velocity in 10-1000 Hz and the ISO 10816-3 zones as a guide.

The velocity is obtained in the frequency domain: the discrete Fourier transform of the
(mean-removed) signal is divided by (i 2 pi f) once for an acceleration, used as it is for a
velocity and multiplied by (i 2 pi f) for a displacement; bins outside the band are set to
zero and Parseval's theorem gives the RMS. The zone boundaries are those of ISO 10816-3:2009
(Annex A; carried on by ISO 20816-3:2022) for machines above 15 kW measured on bearing
housings. Rolling-mill stands are outside the scope of that standard, so the zones are shown
as a guide to the order of magnitude, not as a criterion for a mill.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.fft
from numpy.typing import ArrayLike

#: Frequency band of the severity measure [Hz].
SEVERITY_BAND_HZ = (10.0, 1000.0)
#: (machine group, support) -> zone boundaries A/B, B/C, C/D of RMS velocity [mm/s].
ISO_10816_3_ZONES: dict[tuple[str, str], tuple[float, float, float]] = {
    ("group 1 (> 300 kW)", "rigid"): (2.3, 4.5, 7.1),
    ("group 1 (> 300 kW)", "flexible"): (3.5, 7.1, 11.0),
    ("group 2 (15-300 kW)", "rigid"): (1.4, 2.8, 4.5),
    ("group 2 (15-300 kW)", "flexible"): (2.3, 4.5, 7.1),
}
ISO_NOTE = ("ISO 10816-3 / 20816-3 zones (A new, B unrestricted, C restricted, D damaging) "
            "are for machines above 15 kW; rolling-mill stands are outside their scope: a "
            "guide only")


def band_rms_velocity(signal: ArrayLike, fs_hz: float, quantity: str,
                      band_hz: tuple[float, float] = SEVERITY_BAND_HZ) -> float:
    """RMS of the velocity [m/s] in ``band_hz`` of a signal of ``quantity``
    ("acceleration" [m/s^2], "velocity" [m/s] or "displacement" [m])."""
    x = np.asarray(signal, dtype=float)
    n = x.size
    spec = scipy.fft.rfft(x - x.mean())
    f = scipy.fft.rfftfreq(n, 1.0 / fs_hz)
    keep = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0)
    w = 2.0 * math.pi * f[keep]
    if quantity == "acceleration":
        v = spec[keep] / (1j * w)
    elif quantity == "velocity":
        v = spec[keep]
    elif quantity == "displacement":
        v = spec[keep] * (1j * w)
    else:
        raise ValueError(f"quantity = {quantity!r}: allowed acceleration, velocity, "
                         "displacement")
    power = np.abs(v) ** 2
    # One-sided sum: every bin but DC and Nyquist stands for two of the full transform.
    weight = np.full(power.size, 2.0)
    if n % 2 == 0 and keep[-1]:
        weight[-1] = 1.0
    return float(math.sqrt(np.sum(weight * power)) / n)


def zone(velocity_mm_s: float, boundaries: tuple[float, float, float]) -> str:
    """Zone letter A-D of an RMS velocity [mm/s] for boundaries A/B, B/C, C/D [mm/s]."""
    for letter, limit in zip("ABC", boundaries, strict=True):
        if velocity_mm_s <= limit:
            return letter
    return "D"


@dataclass(frozen=True)
class Severity:
    """RMS velocity in the severity band and its zone in each ISO 10816-3 row."""

    velocity_rms_mm_s: float
    band_hz: tuple[float, float]  #: band actually used (clipped at fs/2)

    def zones(self) -> list[dict[str, Any]]:
        return [{"group": g, "support": s, "boundaries_mm_s": list(b),
                 "zone": zone(self.velocity_rms_mm_s, b)}
                for (g, s), b in ISO_10816_3_ZONES.items()]

    def as_dict(self) -> dict[str, Any]:
        return {"velocity_rms_mm_s": self.velocity_rms_mm_s, "band_hz": list(self.band_hz),
                "iso_10816_3": self.zones(), "note": ISO_NOTE}


def severity(signal: ArrayLike, fs_hz: float, quantity: str) -> Severity:
    """RMS velocity in 10-1000 Hz (clipped at fs/2) [mm/s] with its ISO zones."""
    band = (SEVERITY_BAND_HZ[0], min(SEVERITY_BAND_HZ[1], fs_hz / 2.0))
    return Severity(1e3 * band_rms_velocity(signal, fs_hz, quantity, band), band)
