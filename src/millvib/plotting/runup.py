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

from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from millvib.plotting.waterfall import COLOUR_DECADES, cell_edges

if TYPE_CHECKING:
    import xarray as xr

_ORDER_LINES = (("f_axis", "f_axis", "grey"), ("ftf", "FTF", "tab:orange"),
                ("bpfo", "BPFO", "tab:blue"), ("bpfi", "BPFI", "tab:green"),
                ("2bsf", "2BSF", "tab:purple"))


#: A trace of more points than this is drawn as an image in vector formats (PDF, SVG), and
#: the speed trace is thinned to about this many points: a figure of a 30 s run-up stays a
#: few MB and draws in seconds.
DENSE_POINTS = 4000


def _speed_trace(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """The speed profile to draw: the profile's own points where the file has them (the
    speed is linear between them), else the speed trace thinned to about
    :data:`DENSE_POINTS` points (its last sample kept)."""
    a = ds.attrs
    if "profile_time_s" in a and "profile_speed_rpm" in a:
        t = np.atleast_1d(np.asarray(a["profile_time_s"], dtype=float))
        n = np.atleast_1d(np.asarray(a["profile_speed_rpm"], dtype=float))
        if t.size == n.size >= 2:
            return t, n
    t = ds["time"].values
    n = ds["speed_rpm"].values
    step = max(1, t.size // DENSE_POINTS)
    keep = np.unique(np.r_[np.arange(0, t.size, step), t.size - 1])
    return t[keep], n[keep]


def plot_runup(ds: xr.Dataset) -> Figure:
    """The four run-up panels of a run-up Dataset."""
    a = ds.attrs
    fig = Figure(figsize=(13, 9.5), layout="constrained")
    ax_speed, ax_map, ax_order, ax_track = fig.subplots(2, 2).ravel()
    label = a.get("fault.label", "custom fault")
    unit_label = str(a.get("amplitude_label", "x2 amplitude [m]"))

    time_s, speed_rpm = _speed_trace(ds)
    ax_speed.plot(time_s, speed_rpm, color="k", lw=1.2)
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

    _order_panel(ax_order, ds, unit_label)

    ts = ds["track_speed_rpm"].values
    for key, name, colour in (("track_bpfo", "BPFO", "tab:blue"),
                              ("track_bpfi", "BPFI", "tab:green")):
        ax_track.plot(ts, ds[key].values, color=colour, lw=1.1, label=name)
    ax_track.set(xlabel="roll speed [r/min]", ylabel=unit_label,
                 title="(d) Tracked line amplitudes")
    ax_track.legend(fontsize=8)
    return fig


#: The order panel shows the characteristic orders up to this many times the highest one,
#: and at most this many decades below the largest peak in that range (less where the
#: spectrum's floor lies higher), with room above it for the legend.
ORDER_SPAN = 3.5
ORDER_DECADES = 5.0


#: The order spectrum is drawn with at most this many points: the largest bin of each group
#: of neighbours (a peak hold), so that its lines stand out instead of its bin-to-bin scatter.
ORDER_POINTS = 1200


def _peak_hold(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    group = max(1, int(np.ceil(x.size / ORDER_POINTS)))
    n = (x.size // group) * group
    if group == 1 or n == 0:
        return x, y
    rows = y[:n].reshape(-1, group)
    pick = np.argmax(rows, axis=1) + np.arange(rows.shape[0]) * group
    return x[:n][pick], y[:n][pick]


def _order_panel(ax: Any, ds: xr.Dataset, unit_label: str) -> None:
    """(c): the order spectrum (peak hold over groups of bins) over the first harmonics of
    the characteristic orders, each order a dashed line named in the legend (its 2nd and 3rd
    harmonics dotted), and the harmonics a run-up analysis detected marked where it found
    them."""
    import json

    a = ds.attrs
    orders = ds["order"].values
    order_label = unit_label
    curves: tuple[tuple[str, str], ...] = (("order_amplitude_first_half", "first half"),
                                           ("order_amplitude_second_half", "second half"))
    if "envelope_order_amplitude" in ds:  # a measured run-up: the fault orders show here
        curves = (("envelope_order_amplitude", "squared envelope, whole run"),)
        order_label = f"squared envelope [{ds['envelope_order_amplitude'].attrs['units']}]"
    marks = {name: float(a[f"order_{key}"]) for key, name, _ in _ORDER_LINES
             if a.get(f"order_{key}") is not None}
    top = min(float(orders[-1]), ORDER_SPAN * max(marks.values(), default=float(orders[-1])))
    shown = orders <= top
    peak, low = 0.0, np.inf
    for key, name in curves:
        x, values = _peak_hold(orders[shown], np.maximum(ds[key].values[shown], 1e-30))
        peak = max(peak, float(values.max(initial=0.0)))
        low = min(low, float(np.percentile(values, 1.0)) if values.size else np.inf)
        ax.semilogy(x, values, lw=0.8, label=name, alpha=0.85,
                    rasterized=x.size > DENSE_POINTS)
    for key, name, colour in _ORDER_LINES:
        value = marks.get(name)
        if value is None or value > top:
            continue
        ax.axvline(value, color=colour, ls="--", lw=0.9, label=f"{name} {value:.3g}")
        for k in (2, 3):
            if k * value <= top and key not in ("f_axis", "ftf"):
                ax.axvline(k * value, color=colour, ls=":", lw=0.8)
    found = [o for o in json.loads(str(a.get("orders_json", "[]")))
             if o.get("detected") and o.get("spectrum") == "envelope" and o["order"] <= top]
    if found and "envelope_order_amplitude" in ds:
        ax.plot([o["order"] for o in found], [o["amplitude"] for o in found], "v",
                color="black", ms=5, label="detected harmonics")
    if peak > 0:
        ax.set_ylim(max(peak * 10.0**-ORDER_DECADES, 0.5 * low), peak * 30.0)
    ax.set(xlabel="order (multiples of f_axis)", ylabel=order_label,
           title="(c) Order spectrum", xlim=(0, top))
    ax.legend(loc="upper right", fontsize=7, ncol=2)
