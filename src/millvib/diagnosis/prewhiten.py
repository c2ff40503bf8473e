"""Cepstral prewhitening: what is periodic (and the transfer path's colouring) out, what the
bearing adds (repeated transients) in.

The amplitude spectrum of the signal is set to one at every frequency and its phase is kept:
x_cpw = IFFT(X / |X|). This equals zeroing the real cepstrum everywhere but at quefrency 0
(Sawalhi and Randall, 2011; Borghesani, Pennacchi, Randall, Sawalhi and Ricci, Mech. Syst.
Signal Process. 36, 2013, 370-384). A discrete line (a shaft harmonic, an electrical line, a
gear or fan tone) is reduced to the level of every other bin, so its energy no longer
dominates the band chosen for demodulation or the squared envelope; a train of impulses keeps
its shape, since the impulses are made by the alignment of the phases, not by the magnitudes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Bins whose magnitude is below this fraction of the largest are set to zero (a signal with
#: exact zeros in its spectrum, e.g. a noise-free simulation, has no phase there to keep).
ZERO_FRACTION = 1e-13


def cepstral_prewhiten(signal: ArrayLike) -> Array:
    """The signal with a flat amplitude spectrum and its own phases (module docstring).

    The mean (bin 0) is removed. The result has the length of ``signal``; its unit is
    arbitrary (each remaining bin of the one-sided spectrum has magnitude 1).
    """
    x = np.asarray(signal, dtype=float)
    spec = np.fft.rfft(x - x.mean())
    mag = np.abs(spec)
    keep = mag > ZERO_FRACTION * (mag.max() if mag.size else 0.0)
    white = np.zeros_like(spec)
    white[keep] = spec[keep] / mag[keep]
    white[0] = 0.0
    return np.asarray(np.fft.irfft(white, x.size), dtype=float)
