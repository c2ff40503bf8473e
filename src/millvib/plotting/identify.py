"""Figure of an identification: the recording's and the best fit's spectra overlaid (direct
and squared envelope, one fit window each) and the misfit landscape over the two main free
parameters (every candidate, coloured by misfit, the accepted ones ringed, the best
starred). Takes the data of :class:`millvib.identify.IdentifyResult`; computes no physics."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import xarray as xr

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
    _landscape(fig, axes[2], res.keys, res.candidates, res.misfits, res.accepted,
               res.estimate, res.evaluations)
    return fig


def _landscape(fig: Figure, ax: Any, keys: Sequence[str], c: np.ndarray, misfits: np.ndarray,
               accepted: np.ndarray, e: dict[str, Any], evaluations: int) -> None:
    """Every candidate over the two main free parameters, coloured by misfit."""
    m = np.log10(np.maximum(misfits, 1e-12))
    ok = np.isfinite(m)
    if c.shape[1] >= 2:
        x, y = c[ok, 0], c[ok, 1]
        xl, yl = keys[0], keys[1]
    else:
        x, y = c[ok, 0], m[ok]
        xl, yl = keys[0], "log10 misfit"
    sc = ax.scatter(x, y, c=m[ok], s=14, cmap="viridis_r")
    fig.colorbar(sc, ax=ax, label="log10 misfit")
    acc = accepted & ok
    ax.scatter(c[acc, 0], c[acc, 1] if c.shape[1] >= 2 else m[acc], s=40, facecolors="none",
               edgecolors="C3", lw=0.8, label="within the noise")
    bx = e[keys[0]]["value"]
    by = e[keys[1]]["value"] if c.shape[1] >= 2 else float(np.nanmin(m))
    ax.plot(bx, by, "*", ms=14, color="C3", mec="k", label="best")
    ax.set_xlabel(KEY_LABELS.get(xl, xl))
    ax.set_ylabel(KEY_LABELS.get(yl, yl))
    ax.set_title(f"misfit landscape ({evaluations} simulations)")
    ax.legend(loc="best", fontsize=8)


#: Variables over ``candidate`` in an identification file that are not free parameters.
_NOT_KEYS = ("misfit", "stage", "accepted")


def figure_of_identify_dataset(ds: xr.Dataset) -> Figure:
    """The figure of an identification file (``millvib identify --out``): the features of
    the recording and of the best fit (with the noise of each), and the misfit landscape.
    The file holds the features, not the spectra they were taken from."""
    summary = json.loads(str(ds.attrs["summary_json"]))
    keys = [str(k) for k, v in ds.data_vars.items()
            if v.dims == ("candidate",) and k not in _NOT_KEYS]
    fig = Figure(figsize=(10, 8), layout="constrained")
    FigureCanvasAgg(fig)
    ax_f, ax_m = fig.subplots(2, 1, height_ratios=[1, 1.3])
    names = [str(n) for n in ds["feature"].values]
    i = np.arange(len(names))
    ax_f.errorbar(i, ds["recording_feature"].values, yerr=ds["feature_sigma"].values,
                  fmt="o", color="0.2", ms=4, lw=0.8, label="recording (noise 1 sigma)")
    ax_f.plot(i, ds["best_feature"].values, "x", color="C0", ms=6, label="best fit")
    ax_f.set_xticks(i, names, rotation=90, fontsize=6)
    ax_f.set_ylabel("feature")
    ax_f.set_title("features compared by the fit")
    ax_f.legend(loc="best", fontsize=8)
    c = np.stack([ds[k].values for k in keys], axis=1)
    _landscape(fig, ax_m, keys, c, ds["misfit"].values, ds["accepted"].values.astype(bool),
               summary["estimate"], int(summary["evaluations"]))
    return fig
