"""Run-up figures from a run-up Dataset (:mod:`millvib.runup.result`).

Four panels: (a) roll speed against time; (b) the x2 short-time spectrum as a speed-frequency
map (log colour) with the BPFO and BPFI lines and the natural frequencies drawn over it;
(c) the x2 order spectrum of each half of the run with the characteristic orders marked;
(d) the tracked BPFO and BPFI amplitudes against speed. Line slopes, orders and natural
frequencies come from the Dataset's attributes; nothing here computes physics. A measured
run-up (:mod:`millvib.diagnosis.runup`) names its amplitude unit in ``amplitude_label`` and
shows the order spectrum of its squared envelope in (c).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from millvib.plotting.waterfall import COLOUR_DECADES, cell_edges

if TYPE_CHECKING:
    import xarray as xr

_ORDER_LINES = (("f_axis", "f_axis", "grey"), ("ftf", "FTF", "tab:orange"),
                ("bpfo", "BPFO", "tab:blue"), ("bpfi", "BPFI", "tab:green"),
                ("2bsf", "2BSF", "tab:purple"))


def plot_runup(ds: xr.Dataset) -> Figure:
    """The four run-up panels of a run-up Dataset."""
    a = ds.attrs
    fig = Figure(figsize=(13, 9.5), layout="constrained")
    ax_speed, ax_map, ax_order, ax_track = fig.subplots(2, 2).ravel()
    label = a.get("fault.label", "custom fault")
    unit_label = str(a.get("amplitude_label", "x2 amplitude [m]"))

    ax_speed.plot(ds["time"].values, ds["speed_rpm"].values, color="k", lw=1.2)
    ax_speed.set(xlabel="time [s]", ylabel="roll speed [r/min]",
                 title=f"(a) Speed profile ({label})")

    f = ds["frequency"].values
    speed = ds["stft_speed_rpm"].values
    amp = ds["spectrogram"].values
    top = float(np.nanmax(amp)) if amp.size else 1.0
    top = top if top > 0 else 1.0
    # One frame per distinct speed (a hold at one speed shows once), in increasing speed.
    _, order = np.unique(speed, return_index=True)
    order = order[np.argsort(speed[order], kind="stable")]
    by_speed = order.size >= 2
    if by_speed:
        mesh = ax_map.pcolormesh(cell_edges(f), cell_edges(speed[order]),
                                 np.clip(amp[order], top * 10**-COLOUR_DECADES, None),
                                 norm=LogNorm(top * 10**-COLOUR_DECADES, top), shading="flat",
                                 cmap="viridis", rasterized=True)
    else:  # a constant speed: frames against time
        mesh = ax_map.pcolormesh(cell_edges(f), cell_edges(ds["stft_time"].values),
                                 np.clip(amp, top * 10**-COLOUR_DECADES, None),
                                 norm=LogNorm(top * 10**-COLOUR_DECADES, top), shading="flat",
                                 cmap="viridis", rasterized=True)
    fig.colorbar(mesh, ax=ax_map, label=unit_label)
    n_lo, n_hi = ax_map.get_ylim()
    n_line = np.linspace(n_lo, n_hi, 50)
    for key, name, style in (("bpfo", "BPFO", "--"), ("bpfi", "BPFI", "-.")):
        slope = a.get(f"{key}_hz_per_rpm")
        if slope is not None and by_speed:
            ax_map.plot(float(slope) * n_line, n_line, color="white", ls=style, lw=1.0,
                        label=name)
    for i, fn in enumerate(np.atleast_1d(a.get("natural_frequencies_hz", [])), start=1):
        if float(fn) <= f[-1]:
            ax_map.axvline(float(fn), color="white", ls=":", lw=0.9)
            ax_map.text(float(fn), n_hi, f" f{i}", color="white", va="top", fontsize=8)
    ax_map.set(xlim=(f[0], f[-1]), ylim=(n_lo, n_hi), xlabel="frequency [Hz]",
               ylabel="roll speed [r/min]" if by_speed else "time [s]",
               title="(b) Short-time spectrum over speed")
    if by_speed:
        ax_map.legend(loc="lower right", fontsize=8)

    orders = ds["order"].values
    order_label = unit_label
    curves: tuple[tuple[str, str, str], ...] = (("order_amplitude_first_half", "first half", "-"),
              ("order_amplitude_second_half", "second half", "-"))
    if "envelope_order_amplitude" in ds:  # a measured run-up: the fault orders show here
        curves = (("envelope_order_amplitude", "squared envelope, whole run", "-"),)
        order_label = f"squared envelope [{ds['envelope_order_amplitude'].attrs['units']}]"
    for key, name, style in curves:
        ax_order.semilogy(orders, np.maximum(ds[key].values, 1e-30), ls=style, lw=0.8,
                          label=name, alpha=0.85)
    for key, name, colour in _ORDER_LINES:
        value = a.get(f"order_{key}")
        if value is not None and float(value) <= orders[-1]:
            ax_order.axvline(float(value), color=colour, ls="--", lw=0.9)
            ax_order.text(float(value), 1.0, f" {name}", color=colour, fontsize=8,
                          transform=ax_order.get_xaxis_transform(), va="top", rotation=90)
    ax_order.set(xlabel="order (multiples of f_axis)", ylabel=order_label,
                 title="(c) Order spectrum", xlim=(0, orders[-1]))
    ax_order.legend(loc="upper right", fontsize=8)

    ts = ds["track_speed_rpm"].values
    for key, name, colour in (("track_bpfo", "BPFO", "tab:blue"),
                              ("track_bpfi", "BPFI", "tab:green")):
        ax_track.plot(ts, ds[key].values, color=colour, lw=1.1, label=name)
    ax_track.set(xlabel="roll speed [r/min]", ylabel=unit_label,
                 title="(d) Tracked line amplitudes")
    ax_track.legend(fontsize=8)
    return fig
