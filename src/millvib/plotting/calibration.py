"""Figure of a calibration's candidates (the store ``millvib reproduce --calibrate`` keeps):
the misfit of every candidate in the order they were evaluated, and each unknown's value
against the misfit, the best starred."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import xarray as xr


def plot_calibration(ds: xr.Dataset) -> Figure:
    """Misfit per candidate, and each unknown against the misfit (one panel each)."""
    misfit = np.asarray(ds["misfit"].values, dtype=float)
    values = np.asarray(ds["value"].values, dtype=float)
    unknowns = [str(u) for u in ds["unknown"].values]
    fig = Figure(figsize=(10, 3.2 * (1 + len(unknowns))), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(1 + len(unknowns), 1))
    ok = np.isfinite(misfit)
    best = int(np.nanargmin(misfit)) if ok.any() else None
    stages = str(ds.attrs.get("stages", "")).split(",")
    ax = axes[0]
    ax.plot(np.flatnonzero(ok), misfit[ok], "o", ms=3, color="C0")
    if best is not None:
        ax.plot(best, misfit[best], "*", ms=12, color="C3", mec="k", label="best")
        ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("candidate (order evaluated)")
    ax.set_ylabel("misfit (rms log-ratio)")
    ax.set_title(f"calibration: {misfit.size} candidates"
                 + (f", profile {ds.attrs['profile']}" if "profile" in ds.attrs else "")
                 + (f", stages {', '.join(dict.fromkeys(s for s in stages if s))}"
                    if any(stages) else ""), loc="left")
    for j, (ax, name) in enumerate(zip(axes[1:], unknowns, strict=True)):
        ax.plot(values[ok, j], misfit[ok], "o", ms=3, color="C0")
        if best is not None:
            ax.plot(values[best, j], misfit[best], "*", ms=12, color="C3", mec="k")
        ax.set_xlabel(name)
        ax.set_ylabel("misfit")
    return fig
