"""Preload sensitivity: the Fig. 20 indicators for several initial deformations (y0, z0)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import xarray as xr

_PANELS = (("a2_peak", "peak acceleration [m/s$^2$]"),
           ("a2_rms", "RMS acceleration [m/s$^2$]"), ("a2_crest", "crest factor"),
           ("a2_kurtosis", "kurtosis (Pearson)"))


def plot_preload(rows: Sequence[tuple[float, float, xr.Dataset]]) -> Figure:
    """Four panels against severity, one line per (y0 [mm], z0 [mm], indicator sweep)."""
    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for (name, ylabel), ax in zip(_PANELS, axes, strict=True):
        for y0, z0, ds in rows:
            labels = [str(s) for s in ds["severity"].values]
            x = np.arange(len(labels))
            ax.plot(x, ds[name].values, marker="o", label=f"y0 = {y0:g}, z0 = {z0:g} mm")
            ax.set_xticks(x, labels)
        ax.set_xlabel("compound severity")
        ax.set_ylabel(ylabel)
        ax.set_yscale("log" if name in ("a2_peak", "a2_rms") else "linear")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Work-roll acceleration indicators at 100 r/min for several preloads")
    return fig
