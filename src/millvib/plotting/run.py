"""The Fig. 5 pair: work-roll displacement against time and its labelled spectrum."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from millvib.simulate import SimulationResult


def plot_run(result: SimulationResult, max_frequency_hz: float = 1000.0,
             n_labels: int = 8) -> Figure:
    """Two panels: (a) x2 over the whole run with the settling part shaded, (b) the
    amplitude spectrum of the steady window with its largest peaks labelled."""
    fig = Figure(figsize=(10, 7), layout="constrained")
    ax_t, ax_f = fig.subplots(2, 1)
    p = result.params
    title = (f"{p.fault.label or 'custom fault'}: outer pit {p.fault.outer_width_mm:g} mm, "
             f"inner pit S = {p.fault.inner_area_mm2 / np.pi:.4g}$\\pi$ mm$^2$, "
             f"n = {p.operation.speed_rpm:g} r/min")
    fig.suptitle(title)

    t = result.time
    ax_t.plot(t, result.state("x2"), lw=0.6, color="C0")
    ax_t.axvspan(0, result.plan.settle_s, color="0.9", label="settling (discarded)")
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("work roll displacement $x_2$ [m]")
    ax_t.set_xlim(t[0], t[-1])
    ax_t.legend(loc="upper right")
    ax_t.set_title("(a) displacement", loc="left")

    f, a = result.spectrum("x2", max_frequency_hz=max_frequency_hz)
    ax_f.plot(f, a, lw=0.7, color="C0")
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("amplitude [m]")
    ax_f.set_xlim(0, max_frequency_hz)
    ax_f.set_title("(b) spectrum of the steady window", loc="left")
    for name, fn in zip(("f1", "f2", "f3"), result.natural_frequencies_hz, strict=False):
        if fn <= max_frequency_hz:
            ax_f.axvline(fn, color="0.6", ls="--", lw=0.8)
            ax_f.text(fn, 1.0, f" {name}", transform=ax_f.get_xaxis_transform(),
                      va="top", fontsize=8, color="0.4")
    for peak in result.peaks(count=n_labels):
        if peak.frequency_hz > max_frequency_hz:
            continue
        ax_f.annotate(peak.label or f"{peak.frequency_hz:.1f} Hz",
                      (peak.frequency_hz, peak.amplitude), textcoords="offset points",
                      xytext=(0, 6), ha="center", fontsize=8, rotation=60)
    top = float(a.max()) if a.size else 1.0
    ax_f.set_ylim(0, 1.35 * top if top > 0 else 1.0)
    return fig
