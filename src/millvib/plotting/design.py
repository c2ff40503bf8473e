"""Bearing design map: work-roll displacement fluctuation over roller count and contact
angle (Fig. 21)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from millvib.plotting.waterfall import cell_edges

if TYPE_CHECKING:
    import xarray as xr


def plot_design(ds: xr.Dataset, title: str | None = None) -> Figure:
    """Two panels from a sweep over ``rollers`` and ``contact_angle_deg``: (a) the map of the
    steady x2 peak-to-peak [m] (``x2_p2p``), (b) ``x2_p2p`` against the roller count Z at the
    largest contact angle."""
    p2p = ds["x2_p2p"]
    if set(p2p.dims) != {"rollers", "contact_angle_deg"}:
        raise ValueError(f"a design map needs x2_p2p over (rollers, contact_angle_deg), not "
                         f"{p2p.dims}")
    p2p = p2p.transpose("rollers", "contact_angle_deg").sortby(["rollers", "contact_angle_deg"])
    z = np.asarray(p2p["rollers"].values, dtype=float)
    alpha = np.asarray(p2p["contact_angle_deg"].values, dtype=float)
    values = np.asarray(p2p.values, dtype=float)

    fig = Figure(figsize=(13, 5.2), layout="constrained")
    if title is None:
        title = "Work roll displacement fluctuation against bearing design"
        parts = []
        if "speed_rpm" in ds.coords and ds["speed_rpm"].ndim == 0:
            parts.append(f"n = {float(ds['speed_rpm']):g} r/min")
        label = ds.attrs.get("fault.label")
        if label and label != "none":
            parts.append(f"fault {label}")
        if parts:
            title += " (" + ", ".join(parts) + ")"
    fig.suptitle(title)
    ax_map, ax_line = fig.subplots(1, 2, width_ratios=(1.25, 1))

    mesh = ax_map.pcolormesh(cell_edges(z), cell_edges(alpha), values.T, cmap="viridis",
                             shading="flat")
    bar = fig.colorbar(mesh, ax=ax_map, label="x$_2$ peak-to-peak [m]", pad=0.02)
    bar.ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    i_max, j_max = np.unravel_index(int(np.nanargmax(values)), values.shape)
    i_min, j_min = np.unravel_index(int(np.nanargmin(values)), values.shape)
    ax_map.plot(z[i_max], alpha[j_max], marker="^", color="white", mec="black", ms=9,
                ls="none", label=f"max {values[i_max, j_max]:.3g} m")
    ax_map.plot(z[i_min], alpha[j_min], marker="v", color="white", mec="black", ms=9,
                ls="none", label=f"min {values[i_min, j_min]:.3g} m")
    ax_map.legend(loc="upper left", fontsize=8, framealpha=0.8)
    ax_map.set_xlabel("number of rollers Z [-]")
    ax_map.set_ylabel("contact angle $\\alpha$ [deg]")
    if z.size <= 20:
        ax_map.set_xticks(z, [f"{v:g}" for v in z])
    ax_map.set_title("(a) peak-to-peak of the steady work roll displacement", loc="left",
                     pad=14)

    line = values[:, -1]
    ax_line.plot(z, line, marker="o", color="C0", lw=1.2)
    k = int(np.nanargmax(line))
    side = k / max(z.size - 1, 1)  # keep the note inside the axes at either end
    ha = "right" if side > 0.7 else "left" if side < 0.3 else "center"
    ax_line.annotate(f"max {line[k]:.3g} m at Z = {z[k]:g}", (z[k], line[k]),
                     textcoords="offset points", xytext=(0, 8), ha=ha, fontsize=8)
    ax_line.set_xlabel("number of rollers Z [-]")
    ax_line.set_ylabel("x$_2$ peak-to-peak [m]")
    ax_line.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    if z.size <= 20:
        ax_line.set_xticks(z, [f"{v:g}" for v in z])
    ax_line.grid(True, color="0.9")
    ax_line.set_ylim(bottom=min(0.0, float(np.nanmin(line))),
                     top=float(np.nanmax(line)) * 1.12 or 1.0)
    ax_line.set_title(f"(b) against Z at $\\alpha$ = {alpha[-1]:g} deg", loc="left", pad=14)
    return fig
