"""Acceleration indicators of the work roll against fault severity (Fig. 20)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import xarray as xr

_PANELS = (
    ("a2_peak", "(a) peak", "peak acceleration [m/s$^2$]"),
    ("a2_rms", "(b) RMS", "RMS acceleration [m/s$^2$]"),
    ("a2_crest", "(c) crest factor", "crest factor (peak/RMS) [-]"),
    ("a2_kurtosis", "(d) kurtosis", "kurtosis (Pearson, normal = 3) [-]"),
)


def plot_indicators(ds: xr.Dataset, title: str | None = None) -> Figure:
    """Four panels, peak, RMS, crest factor and kurtosis of the steady work-roll acceleration,
    against the one swept parameter of ``ds`` (normally ``severity``)."""
    dims = ds["a2_peak"].dims
    if len(dims) != 1:
        raise ValueError(f"indicator plots need one swept parameter, not {dims}")
    dim = str(dims[0])
    coord = ds[dim]
    categorical = coord.dtype.kind in "OUST"
    x = np.arange(coord.size) if categorical else np.asarray(coord.values, dtype=float)
    fig = Figure(figsize=(10, 7.5), layout="constrained")
    if title is None:
        title = "Work roll acceleration indicators"
        if "speed_rpm" in ds.coords and ds["speed_rpm"].ndim == 0:
            title += f", n = {float(ds['speed_rpm']):g} r/min"
    fig.suptitle(title)
    axes = fig.subplots(2, 2)
    units = coord.attrs.get("units", "")
    xlabel = "compound fault severity" if dim == "severity" else str(
        coord.attrs.get("long_name", dim)) + (f" [{units}]" if units not in ("", "1") else "")
    for ax, (name, panel, ylabel) in zip(axes.flat, _PANELS, strict=True):
        y = np.asarray(ds[name].values, dtype=float)
        ax.plot(x, y, marker="o", color="C0", lw=1.2)
        ax.set_title(panel, loc="left")
        ax.set_ylabel(ylabel)
        ax.set_xlabel(xlabel)
        ax.grid(True, color="0.9")
        if categorical:
            ax.set_xticks(x, [str(v) for v in coord.values])
        if name in ("a2_peak", "a2_rms"):
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
        if name == "a2_kurtosis":
            ax.axhline(3.0, color="0.6", ls="--", lw=0.8)
            ax.text(1.0, 3.0, " normal ", transform=ax.get_yaxis_transform(), ha="right",
                    va="bottom", fontsize=8, color="0.4")
    return fig
