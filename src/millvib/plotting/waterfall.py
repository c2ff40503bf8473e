"""Waterfall of work-roll displacement spectra against roll speed (Figs. 8-19).

Two panels: (a) the spectra stacked along speed in 3-D, one line per speed, as in the paper;
(b) the same data as a speed-frequency colour map (log colour scale) with the bearing lines
k*f_axis, BPFO, BPFI and the natural frequencies f1, f2 drawn over it. The lines' slopes and
the natural frequencies come in as data; nothing here computes physics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from millvib.plotting.labels import MARKER_GID, mathtext, place_labels, renderer_of

if TYPE_CHECKING:
    import xarray as xr

#: At most this many spectra are drawn in the 3-D panel (every k-th speed beyond that).
MAX_3D_LINES = 120
#: Decades of amplitude shown by the log colour scale below the largest value.
COLOUR_DECADES = 4.0

_LINE_STYLES: dict[str, dict[str, Any]] = {
    "f_axis": {"color": "white", "ls": ":", "lw": 0.9},
    "BPFO": {"color": "deepskyblue", "ls": "--", "lw": 1.1},
    "BPFI": {"color": "lime", "ls": "-.", "lw": 1.1},
    "natural": {"color": "white", "ls": "--", "lw": 0.9},
}


def cell_edges(centres: Any) -> np.ndarray:
    """Edges of the cells around sampled coordinates (midpoints, extended at both ends by
    half a spacing; a single value gets a cell of width 1), for ``pcolormesh``."""
    x = np.asarray(centres, dtype=float)
    if x.size == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


def _title(ds: xr.Dataset) -> str:
    if "severity" in ds.coords and ds["severity"].ndim == 0:
        label = str(ds["severity"].values)
    else:
        label = str(ds.attrs.get("fault.label", "custom fault"))
    outer = ds.attrs.get("fault.outer_width_mm")
    a = ds.attrs.get("fault.inner_axial_mm")
    b = ds.attrs.get("fault.inner_circumferential_mm")
    if outer is None or a is None or b is None:
        return f"Work roll displacement spectra against roll speed ({label})"
    return (f"Work roll displacement spectra against roll speed: {label} (outer pit b = "
            f"{float(outer):g} mm, inner pit S = {float(a) * float(b):.4g}$\\pi$ mm$^2$)")


def plot_waterfall(
    ds: xr.Dataset,
    slopes_hz_per_rpm: Mapping[str, float],
    natural_frequencies_hz: Sequence[float],
    harmonics: int = 6,
    title: str | None = None,
) -> Figure:
    """Both waterfall panels of a sweep over ``speed_rpm`` (``amplitude`` over
    (speed_rpm, frequency) [m]).

    ``slopes_hz_per_rpm`` maps "f_axis", "BPFO" and "BPFI" to their frequency per unit speed
    [Hz per r/min]; k*f_axis is drawn for k = 1..``harmonics``. The first two
    ``natural_frequencies_hz`` [Hz] are drawn as f1 and f2.
    """
    amp = ds["amplitude"]
    if set(amp.dims) != {"speed_rpm", "frequency"}:
        raise ValueError(f"a waterfall needs amplitude over (speed_rpm, frequency), not "
                         f"{amp.dims}")
    amp = amp.transpose("speed_rpm", "frequency").sortby("speed_rpm")
    speeds = np.asarray(amp["speed_rpm"].values, dtype=float)
    freq = np.asarray(ds["frequency"].values, dtype=float)
    values = np.asarray(amp.values, dtype=float)

    fig = Figure(figsize=(16, 6.8), layout="constrained")
    fig.suptitle(title or _title(ds))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)

    # (a) stacked spectra, coloured by speed.
    cmap = matplotlib.colormaps["viridis"]
    step = max(1, math.ceil(speeds.size / MAX_3D_LINES))
    span = float(speeds[-1] - speeds[0]) or 1.0
    shown_rows = np.arange(0, speeds.size, step)
    segments = [np.column_stack((freq, np.full_like(freq, speeds[i]), values[i]))
                for i in shown_rows]  # one artist for all spectra: drawn in one pass
    ax3.add_collection3d(Line3DCollection(
        segments, linewidths=0.6, colors=[cmap((speeds[i] - speeds[0]) / span)
                                          for i in shown_rows]))
    ax3.set_xlabel("frequency [Hz]", labelpad=8)
    ax3.set_ylabel("roll speed n [r/min]", labelpad=10)
    ax3.set_zlabel("amplitude [m]", labelpad=12)
    ax3.set_xlim(freq[0], freq[-1])
    ax3.set_ylim(speeds[0], speeds[-1] if speeds.size > 1 else speeds[0] + 1.0)
    ax3.set_zlim(0, float(np.nanmax(values)) * 1.05 or 1.0)
    ax3.ticklabel_format(axis="z", style="sci", scilimits=(0, 0))
    ax3.view_init(elev=28, azim=-62)
    ax3.set_title("(a) spectra stacked along speed" +
                  (f" (one in {step} speeds shown)" if step > 1 else ""), loc="left")

    # (b) colour map with the bearing lines.
    vmax = float(np.nanmax(values))
    positive = values[values > 0]
    if vmax > 0 and positive.size:
        vmin = max(float(positive.min()), vmax * 10.0 ** (-COLOUR_DECADES))
        norm: Normalize = LogNorm(vmin=vmin, vmax=vmax)
        shown = np.clip(values, vmin, None)
    else:
        norm, shown = Normalize(vmin=0.0, vmax=1.0), values
    mesh = ax2.pcolormesh(cell_edges(freq), cell_edges(speeds), shown, norm=norm,
                          cmap="magma", rasterized=True)
    fig.colorbar(mesh, ax=ax2, label="amplitude [m] (log scale)", pad=0.02)
    f_lo, f_hi = float(freq[0]), float(freq[-1])
    n_lo, n_hi = float(speeds[0]), float(speeds[-1])
    if n_hi <= n_lo:
        n_lo, n_hi = n_lo - 0.5, n_hi + 0.5
    handles: list[Line2D] = []
    sources: list[tuple[str, float, str]] = []
    if "f_axis" in slopes_hz_per_rpm:
        sources += [(mathtext(f"{k}*f_axis" if k > 1 else "f_axis"),
                     k * slopes_hz_per_rpm["f_axis"], "f_axis")
                    for k in range(1, harmonics + 1)]
    sources += [(name, slopes_hz_per_rpm[name], name) for name in ("BPFO", "BPFI")
                if name in slopes_hz_per_rpm]
    modes = [(i, fn) for i, fn in enumerate(list(natural_frequencies_hz)[:2], start=1)
             if f_lo <= fn <= f_hi]
    if "f_axis" in slopes_hz_per_rpm:
        handles.append(Line2D([], [], **_LINE_STYLES["f_axis"],
                              label=f"$kf_{{\\mathrm{{axis}}}}$, k = 1..{harmonics}"))
    for name in ("BPFO", "BPFI"):
        if name in slopes_hz_per_rpm:
            handles.append(Line2D([], [], **_LINE_STYLES[name], label=name))
    if modes:
        handles.append(Line2D([], [], **_LINE_STYLES["natural"],
                              label="natural frequencies $f_1$, $f_2$"))
    ax2.set_xlim(f_lo, f_hi)
    ax2.set_ylim(n_lo, n_hi)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel("roll speed n [r/min]")
    ax2.set_title("(b) speed-frequency map with bearing lines", loc="left")
    avoid: list[Any] = []
    if handles:
        legend = ax2.legend(handles=handles, loc="lower right", fontsize=8, framealpha=0.6,
                            facecolor="0.2", labelcolor="white", edgecolor="0.5")
        legend.get_frame().set_linewidth(0.5)
        avoid.append(legend)
    # The layout is complete: measure the labels' boxes and place them without overlaps.
    renderer = renderer_of(fig)
    for i, fn in modes:
        ax2.axvline(fn, **_LINE_STYLES["natural"])
        avoid.append(ax2.text(fn, 0.015, f"$f_{{{i}}}$", transform=ax2.get_xaxis_transform(),
                              ha="center", va="bottom", fontsize=9, color="white",
                              gid=MARKER_GID, bbox={"boxstyle": "round,pad=0.15", "fc": "0.15",
                                                    "ec": "none", "alpha": 0.7}))
    for label, slope, style_name in sources:
        style = _LINE_STYLES[style_name]
        ax2.plot([slope * n_lo, slope * n_hi], [n_lo, n_hi], **style)
        avoid += _label_line(ax2, label, slope, n_lo, n_hi, f_lo, f_hi, style["color"],
                             avoid, renderer)
    return fig


#: Placements of a line label at the top edge (shifted down along the edge when taken) and
#: at the right edge (shifted up or down): (dx, dy) [points], ha, va.
_TOP_CANDIDATES = tuple((dx, dy, "center", "top") for dy in (-2, -13, -24, -35, -46)
                        for dx in (0, 12, -12))
_RIGHT_CANDIDATES = tuple((-2, dy, "right", va) for dy, va in (
    (2, "bottom"), (-2, "top"), (12, "bottom"), (-12, "top"), (22, "bottom"), (-22, "top")))


def _label_line(ax: Any, label: str, slope: float, n_lo: float, n_hi: float, f_lo: float,
                f_hi: float, color: str, avoid: list[Any], renderer: Any) -> list[Any]:
    """Write ``label`` where the line f = slope*n leaves the plot (top or right edge), clear
    of the labels in ``avoid``; returns the placed text (none if it fits nowhere)."""
    if slope <= 0:
        return []
    f_top = slope * n_hi
    if f_lo <= f_top <= f_hi:
        x, y, candidates = f_top, n_hi, _TOP_CANDIDATES
    else:
        n_edge = f_hi / slope
        if not n_lo <= n_edge <= n_hi:
            return []
        x, y, candidates = f_hi, n_edge, _RIGHT_CANDIDATES
    return place_labels(ax, [(x, y, label)], avoid=avoid, candidates=candidates,
                        renderer=renderer, color=color, fontsize=7, leaders=False,
                        bbox={"boxstyle": "round,pad=0.1", "fc": "0.15", "ec": "none",
                              "alpha": 0.6})
