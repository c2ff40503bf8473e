"""Fig. 2: deformation release of a roller crossing the outer pit, against the sine
idealisation."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike


def plot_release(time_s: ArrayLike, release_mm: ArrayLike, sine_mm: ArrayLike,
                 width_mm: float, speed_rpm: float) -> Figure:
    """The release gamma(t) of eqs. (15)-(17) and the half-sine of the same peak and span."""
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    t_ms = 1e3 * np.asarray(time_s)
    ax.plot(t_ms, 1e3 * np.asarray(release_mm), color="C0", label="eqs. (15)-(17)")
    ax.plot(t_ms, 1e3 * np.asarray(sine_mm), color="C1", ls="--", label="sine idealisation")
    ax.set_xlabel("time since the roller reaches the pit [ms]")
    ax.set_ylabel(r"deformation release $\gamma$ [$\mu$m]")
    ax.set_title(f"Roller over the outer pit (b = {width_mm:g} mm, n = {speed_rpm:g} r/min)")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig
