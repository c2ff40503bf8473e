"""Spectral peak picking and labelling with fault lines.

A peak is labelled with the simplest line that lies within tolerance of it: k*f_axis
(k <= 20), k*BPFO and k*BPFI (k <= 30), combinations m*BPFI +/- k*f_axis and m*BPFO +/-
k*f_axis (m <= 5, k <= 3), or a natural frequency f1, f2, f3. Simplicity is the sum of the
multipliers; natural frequencies come last (a resonance shows as an amplified excitation
line). The tolerance is max(0.75 bin, 0.2 % of the frequency). A labelled excitation line
within 3 % of a natural frequency is marked "(near fN)".
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

#: Tolerances of the labelling (see module docstring).
TOLERANCE_BINS = 0.75
TOLERANCE_RELATIVE = 0.002
NEAR_NATURAL_RELATIVE = 0.03
MAX_SHAFT_HARMONIC = 20
MAX_FAULT_HARMONIC = 30
MAX_COMBINATION = (5, 3)
_NATURAL_ORDER = 1000


@dataclass(frozen=True)
class Peak:
    """A spectral peak: frequency [Hz], amplitude [unit of the spectrum] and its label."""

    frequency_hz: float
    amplitude: float
    label: str

    def as_dict(self, amplitude_key: str = "amplitude") -> dict[str, float | str]:
        d = asdict(self)
        d[amplitude_key] = d.pop("amplitude")
        return d


def fault_lines(
    f_axis: float, bpfo: float, bpfi: float, natural_hz: Iterable[float] = ()
) -> dict[str, float]:
    """The base lines the labeller combines: f_axis, BPFO, BPFI and natural frequencies."""
    lines = {"f_axis": f_axis, "BPFO": bpfo, "BPFI": bpfi}
    for i, f in enumerate(natural_hz, start=1):
        lines[f"f{i}"] = float(f)
    return lines


def _mult(k: int, name: str) -> str:
    return name if k == 1 else f"{k}*{name}"


def _candidates(lines: Mapping[str, float]) -> list[tuple[float, int, str]]:
    """(frequency, order, label) of every line the labeller knows."""
    fa, fo, fi = lines["f_axis"], lines["BPFO"], lines["BPFI"]
    out: list[tuple[float, int, str]] = []
    for k in range(1, MAX_SHAFT_HARMONIC + 1):
        out.append((k * fa, k, _mult(k, "f_axis")))
    for name, f in (("BPFO", fo), ("BPFI", fi)):
        for k in range(1, MAX_FAULT_HARMONIC + 1):
            out.append((k * f, k, _mult(k, name)))
        for m in range(1, MAX_COMBINATION[0] + 1):
            for k in range(1, MAX_COMBINATION[1] + 1):
                for sign, s in ((1, "+"), (-1, "-")):
                    freq = m * f + sign * k * fa
                    if freq > 0:
                        out.append((freq, m + k, f"{_mult(m, name)}{s}{_mult(k, 'f_axis')}"))
    for name, f in lines.items():
        if name.startswith("f") and name[1:].isdigit():
            out.append((f, _NATURAL_ORDER, name))
    return out


def label_frequency(
    frequency_hz: float, lines: Mapping[str, float], resolution_hz: float
) -> str:
    """Label of the simplest known line within tolerance of ``frequency_hz``, or "" if none."""
    tol = max(TOLERANCE_BINS * resolution_hz, TOLERANCE_RELATIVE * frequency_hz)
    best: tuple[int, float, str] | None = None
    for f, order, label in _candidates(lines):
        err = abs(f - frequency_hz)
        if err <= tol and (best is None or (order, err) < (best[0], best[1])):
            best = (order, err, label)
    if best is None:
        return ""
    label = best[2]
    if best[0] < _NATURAL_ORDER:
        for name, f in lines.items():
            if name.startswith("f") and name[1:].isdigit():
                if abs(frequency_hz - f) <= NEAR_NATURAL_RELATIVE * f:
                    label += f" (near {name})"
    return label


def labelled_peaks(
    frequency_hz: ArrayLike,
    amplitude: ArrayLike,
    lines: Mapping[str, float],
    count: int = 10,
    min_frequency_hz: float | None = None,
) -> list[Peak]:
    """The ``count`` largest local maxima of a spectrum, largest first, each labelled.

    Bins below ``min_frequency_hz`` (default: two bins) are ignored, which keeps the
    remnant of the removed mean out of the list.
    """
    if isinstance(count, bool) or not isinstance(count, int | np.integer):
        raise TypeError(f"count: expected an integer >= 0, got {count!r}")
    if count < 0:
        raise ValueError(f"count = {count}: must be an integer >= 0")
    f = np.asarray(frequency_hz, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    if f.shape != a.shape or f.ndim != 1:
        raise ValueError(f"frequency_hz and amplitude: expected two 1-d arrays of one length, "
                         f"got shapes {f.shape} and {a.shape}")
    if f.size < 3 or count == 0:
        return []
    df = float(f[1] - f[0])
    fmin = 2.0 * df if min_frequency_hz is None else min_frequency_hz
    idx, _ = scipy.signal.find_peaks(a)
    idx = idx[f[idx] >= fmin]
    idx = idx[np.argsort(a[idx])[::-1]][:count]
    return [Peak(float(f[i]), float(a[i]), label_frequency(float(f[i]), lines, df)) for i in idx]
