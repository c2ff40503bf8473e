"""The Fig. 5 pair: work-roll displacement against time and its labelled spectrum."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from millvib.plotting.labels import marker_label, mathtext, place_labels, renderer_of

if TYPE_CHECKING:
    import xarray as xr

    from millvib.analysis import Peak


def plot_run(ds: xr.Dataset, peaks: Sequence[Peak] = (), max_frequency_hz: float = 1000.0
             ) -> Figure:
    """Two panels from a run Dataset (:func:`millvib.io.result_to_dataset`): (a) x2 over the
    whole run with the settling part shaded, (b) the amplitude spectrum of the steady window
    with ``peaks`` labelled (largest first, in the paper's notation; a label that cannot be
    placed inside the axes clear of the others is left out) and the natural frequencies
    marked."""
    fig = Figure(figsize=(10, 7), layout="constrained")
    ax_t, ax_f = fig.subplots(2, 1)
    a = ds.attrs
    area = np.pi * float(a["fault.inner_axial_mm"]) * float(a["fault.inner_circumferential_mm"])
    label = a.get("fault.label", "none")
    fig.suptitle(f"{label if label != 'none' else 'custom fault'}: outer pit "
                 f"{float(a['fault.outer_width_mm']):g} mm, inner pit S = "
                 f"{area / np.pi:.4g}$\\pi$ mm$^2$, n = {float(a['operation.speed_rpm']):g} r/min")

    t = ds["time"].values
    ax_t.plot(t, ds["x2"].values, lw=0.6, color="C0")
    ax_t.axvspan(0, float(a["settle_s"]), color="0.9", label="settling (discarded)")
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("work roll displacement $x_2$ [m]")
    ax_t.set_xlim(t[0], t[-1])
    ax_t.legend(loc="upper right")
    ax_t.set_title("(a) displacement", loc="left")

    f = ds["frequency"].values
    keep = f <= max_frequency_hz
    f, amp = f[keep], ds["amplitude"].values[keep]
    ax_f.plot(f, amp, lw=0.7, color="C0")
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("amplitude [m]")
    ax_f.set_xlim(0, max_frequency_hz)
    ax_f.set_title("(b) spectrum of the steady window", loc="left")
    top = float(amp.max()) if amp.size else 1.0
    ax_f.set_ylim(0, 1.35 * top if top > 0 else 1.0)
    renderer = renderer_of(fig)
    markers = []
    natural = np.atleast_1d(a.get("natural_frequencies_hz", []))
    for i, fn in enumerate(natural, start=1):
        if 0 < fn <= max_frequency_hz:
            ax_f.axvline(fn, color="0.6", ls="--", lw=0.8)
            markers.append(marker_label(ax_f, float(fn), f"$f_{{{i}}}$", renderer))
    items = [(p.frequency_hz, p.amplitude, mathtext(p.label) if p.label
              else f"{p.frequency_hz:.1f} Hz")
             for p in peaks if 0 < p.frequency_hz <= max_frequency_hz]
    place_labels(ax_f, items, avoid=markers, renderer=renderer)
    return fig
