"""Figure of an identification: the recording's and the best fit's spectra overlaid (direct
and squared envelope, one fit window each) and the misfit landscape over the two main free
parameters (every candidate, coloured by misfit, the accepted ones ringed, the best
starred). Takes the data of :class:`millvib.identify.IdentifyResult`; computes no physics."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

COLOURS = {"BPFO": "C3", "BPFI": "C2"}
#: Axis labels of the fit's parameters (the keys stay in --json and the files).
KEY_LABELS = {"outer_width_mm": "outer pit width b [mm]",
              "inner_area_mm2": "inner pit area S [mm$^2$]",
              "preload_z0_mm": "axial preload deformation $z_0$ [mm]",
              "preload_y0_mm": "horizontal preload deformation $y_0$ [mm]",
              "inner_aspect": "inner pit aspect a/b",
              "contact_angle_deg": r"contact angle $\alpha$ [deg]"}


def plot_identify(res: Any) -> Figure:
    """The figure of ``res``, an :class:`millvib.identify.IdentifyResult` (typed loosely:
    plotting sits below the identification in the import layers)."""
    fig = Figure(figsize=(10, 10), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, height_ratios=[1, 1, 1.3])
    rec = res.recording_window or res.recording
    fr = rec.frequencies
    top = rec.harmonics + 0.5
    for ax, which, title in ((axes[0], "spectrum", "amplitude spectrum"),
                             (axes[1], "envelope", "squared envelope spectrum")):
        fmax = top * max(fr.bpfo, fr.bpfi) * 1.1
        f, a = getattr(rec, which)
        keep = (f > 0) & (f <= fmax)
        ax.semilogy(f[keep], a[keep], color="0.2", lw=0.8, label="recording")
        if res.best_fit is not None:
            fb, ab = getattr(res.best_fit, which)
            kb = (fb > 0) & (fb <= fmax)
            ax.semilogy(fb[kb], ab[kb], color="C0", lw=0.8, alpha=0.8, label="best fit")
        for name, base in (("BPFO", fr.bpfo), ("BPFI", fr.bpfi)):
            for k in range(1, rec.harmonics + 1):
                ax.axvline(k * base, color=COLOURS[name], lw=0.6, ls=":", zorder=0)
            ax.text(base, 0.97 if name == "BPFO" else 0.88, name, ha="center",
                    transform=ax.get_xaxis_transform(),
                    va="top", fontsize=8, color=COLOURS[name])
        ax.set_xlim(0, fmax)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"[{rec.units}]" if which == "spectrum" else f"[({rec.units})^2]")
        ax.set_title(f"{title}, one {res.window_s:.3g} s window" + (
            f" (fit band {rec.band_hz[0]:.0f}-{rec.band_hz[1]:.0f} Hz)" if which == "envelope"
            else ""))
        ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    c = res.candidates
    m = np.log10(np.maximum(res.misfits, 1e-12))
    ok = np.isfinite(m)
    if c.shape[1] >= 2:
        x, y = c[ok, 0], c[ok, 1]
        xl, yl = res.keys[0], res.keys[1]
    else:
        x, y = c[ok, 0], m[ok]
        xl, yl = res.keys[0], "log10 misfit"
    sc = ax.scatter(x, y, c=m[ok], s=14, cmap="viridis_r")
    fig.colorbar(sc, ax=ax, label="log10 misfit")
    acc = res.accepted & ok
    ax.scatter(c[acc, 0], c[acc, 1] if c.shape[1] >= 2 else m[acc], s=40, facecolors="none",
               edgecolors="C3", lw=0.8, label="within the noise")
    e = res.estimate
    bx = e[res.keys[0]]["value"]
    by = e[res.keys[1]]["value"] if c.shape[1] >= 2 else float(np.nanmin(m))
    ax.plot(bx, by, "*", ms=14, color="C3", mec="k", label="best")
    ax.set_xlabel(KEY_LABELS.get(xl, xl))
    ax.set_ylabel(KEY_LABELS.get(yl, yl))
    ax.set_title(f"misfit landscape ({res.evaluations} simulations)")
    ax.legend(loc="best", fontsize=8)
    return fig
