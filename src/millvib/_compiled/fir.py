"""The accelerometer's FIR filter and decimation, compiled: the convolution of internal-grid
channels with the anti-alias taps evaluated at the output samples only (the polyphase form,
:meth:`millvib.integrate.accelerometer.Accelerometer.filter`).

Every output sample is the sum over the taps in one fixed order, t = 0, 1, ..., each term
rounded as ``x * tap`` and added to the running sum (what numpy's ``out += x * tap`` over the
taps does), so the value of a sample depends only on the rows it is made of. The loop runs
over blocks of output samples that stay in the first-level cache, and inside a block over
consecutive samples of one phase (contiguous memory, independent sums: the compiler
vectorises it without reordering any sum).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from millvib._compiled.scalars import jit

Array = NDArray[np.float64]

#: Output samples per block: 256 partial sums (2 KiB) and the 256 + taps/oversample samples
#: of a phase they read stay in the first-level cache.
BLOCK = 256


@jit()
def polyphase_decimate(phases: Array, taps: Array, n_out: int, out: Array) -> None:
    """``out[j, c] = sum_t taps[t] * x_c[j*m + t]`` for j < n_out, the sum in the order
    t = 0 .. len(taps) - 1, from ``phases`` (m, channels, L): phases[r, c, i] = x_c[i*m + r]
    (m = the oversampling); ``out`` is (>= n_out, channels)."""
    m, n_ch = phases.shape[0], phases.shape[1]
    size = taps.size
    acc = np.empty(BLOCK)
    for ch in range(n_ch):
        for j0 in range(0, n_out, BLOCK):
            nb = min(BLOCK, n_out - j0)
            for jj in range(nb):
                acc[jj] = 0.0
            for t in range(size):
                q = t // m
                r = t - q * m
                w = taps[t]
                # (a slice indexed from 0: no negative-index check, so the loop vectorises)
                seg = phases[r, ch, q + j0 : q + j0 + nb]
                for jj in range(nb):
                    acc[jj] += seg[jj] * w
            for jj in range(nb):
                out[j0 + jj, ch] = acc[jj]


__all__ = ["BLOCK", "polyphase_decimate"]
