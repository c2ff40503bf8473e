"""Figure of an analysis: signal, spectrum, squared envelope spectrum and kurtogram.

Every harmonic searched is marked at its nominal frequency and labelled; labels are stacked
in rows so that none overlaps another (a label that finds no free row is left out and
counted in the panel's note). Detected harmonics are drawn bold, with a dot on the peak found;
in the squared envelope spectrum, one that reaches its threshold but is explained by another
line (a shaft harmonic, a harmonic or sideband of a stronger family: the grade's exclusions)
is drawn as not found, as it does not count for its component.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import PurePath
from typing import TYPE_CHECKING, Protocol

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.transforms import Bbox

from millvib.plotting.labels import ordinal

if TYPE_CHECKING:
    import xarray as xr

#: Colour of each line family.
COLOURS = {"FTF": "C4", "BPFO": "C3", "BPFI": "C2", "BSF": "C1", "2xBSF": "C5"}
#: gid of every line label (tests look them up by it).
LABEL_GID = "line-label"
LABEL_ROWS = 6


class LineResult(Protocol):
    """What the figure reads of a harmonic searched (a
    :class:`millvib.diagnosis.lines.LineResult` is one)."""

    @property
    def name(self) -> str: ...
    @property
    def harmonic(self) -> int: ...
    @property
    def spectrum(self) -> str: ...
    @property
    def expected_hz(self) -> float: ...
    @property
    def frequency_hz(self) -> float: ...
    @property
    def amplitude(self) -> float: ...
    @property
    def detected(self) -> bool: ...


@dataclass(frozen=True)
class Line:
    """A harmonic searched, as an analysis file stores it."""

    name: str
    harmonic: int
    spectrum: str
    expected_hz: float
    frequency_hz: float
    amplitude: float
    detected: bool


@dataclass(frozen=True)
class KurtogramImage:
    """The kurtogram as drawn: the image over (level, frequency), the level labels, the
    frequency edges of its columns [Hz] and the band chosen (level, low end, width [Hz] and
    its kurtosis; level and kurtosis None where the file does not hold them)."""

    image: np.ndarray
    levels: tuple[float, ...]
    edges_hz: np.ndarray
    band_level: float | None
    band_lo_hz: float
    band_width_hz: float
    band_kurtosis: float | None


@dataclass(frozen=True)
class AnalysisFigure:
    """Everything the figure of an analysis draws (from an
    :class:`~millvib.diagnosis.result.AnalysisResult` or from its file, which holds no
    signal)."""

    source: str
    speed_rpm: float
    speed_source: str
    speed_rpm_estimated: float | None
    fs_hz: float
    duration_s: float
    quantity: str
    units: str
    detected: Sequence[str]
    signal: np.ndarray | None
    spectrum: tuple[np.ndarray, np.ndarray]
    envelope: tuple[np.ndarray, np.ndarray]
    band_hz: tuple[float, float]
    lines: Sequence[LineResult]
    #: (line, harmonic) of the envelope's harmonics explained by another line
    excluded: frozenset[tuple[str, int]]
    kurtogram: KurtogramImage | None


def analysis_figure_of_dataset(ds: xr.Dataset) -> AnalysisFigure:
    """The figure's data from an analysis file (``millvib analyze --out``)."""
    a = ds.attrs
    sideband = ds["line_sideband"].values
    lines = [Line(str(n), int(k), str(sp), float(e), float(f), float(amp), bool(d))
             for n, k, sp, e, f, amp, d, o in zip(
                 ds["line_name"].values, ds["line_harmonic"].values,
                 ds["line_spectrum"].values, ds["line_expected_hz"].values,
                 ds["line_frequency_hz"].values, ds["line_amplitude"].values,
                 ds["line_detected"].values, sideband, strict=True) if int(o) == 0]
    summary = json.loads(str(a.get("summary_json", "{}")))
    excluded = frozenset((str(c["line"]), int(k)) for c in summary.get("components", [])
                         for k in c.get("excluded", {}))
    kurtogram = None
    band = tuple(float(v) for v in np.atleast_1d(a["band_hz"]))
    if "kurtosis" in ds:
        kf = ds["kurtogram_frequency"].values
        step = float(kf[1] - kf[0]) if kf.size > 1 else float(2 * kf[0])
        kurtogram = KurtogramImage(
            ds["kurtosis"].values, tuple(float(v) for v in ds["level"].values),
            np.linspace(float(kf[0]) - step / 2, float(kf[-1]) + step / 2, kf.size + 1),
            None, band[0], band[1] - band[0], None)
    estimated = a.get("speed_rpm_estimated")
    detected = [d for d in str(a.get("detected", "")).split(",") if d]
    return AnalysisFigure(
        str(a.get("source", "")), float(a["speed_rpm"]), str(a.get("speed_source", "stated")),
        None if estimated is None else float(estimated), float(a["fs_hz"]),
        float(a["duration_s"]), str(a["quantity"]), str(ds["amplitude"].attrs.get("units", "")),
        detected, None, (ds["frequency"].values, ds["amplitude"].values),
        (ds["envelope_frequency"].values, ds["envelope_amplitude"].values),
        (band[0], band[1]), lines, excluded, kurtogram)


def figure_of_analysis_dataset(ds: xr.Dataset, max_frequency_hz: float | None = None
                               ) -> Figure:
    """The figure of an analysis file (no signal panel: the file holds no signal)."""
    return plot_analysis(analysis_figure_of_dataset(ds), max_frequency_hz)


def _label(name: str, k: int) -> str:
    if k == 1:
        return name
    return f"{k}x{name}" if not name[0].isdigit() else f"{k}x({name})"


def _mark_lines(ax: Axes, lines: Sequence[LineResult], fmax: float, renderer: object,
                excluded: frozenset[tuple[str, int]] = frozenset()) -> int:
    """Mark and label the harmonics of ``lines`` below ``fmax`` (those of ``excluded``, as
    (line, harmonic), as not found); returns how many labels found no free row."""
    placed: list[Bbox] = []
    hidden = 0

    def found(ln: LineResult) -> bool:
        return ln.detected and (ln.name, ln.harmonic) not in excluded

    for ln in sorted(lines, key=lambda r: (not found(r), r.expected_hz)):
        if ln.expected_hz > fmax:
            continue
        colour = COLOURS.get(ln.name, "0.3")
        ax.axvline(ln.expected_hz, color=colour, lw=0.9 if found(ln) else 0.5,
                   ls="-" if found(ln) else ":", alpha=0.8, zorder=1)
        if found(ln):
            ax.plot(ln.frequency_hz, ln.amplitude, "o", ms=4, color=colour, zorder=3)
        text = ax.text(ln.expected_hz, 0.98, _label(ln.name, ln.harmonic),
                       transform=ax.get_xaxis_transform(), ha="center", va="top", fontsize=7,
                       color=colour, fontweight="bold" if found(ln) else "normal",
                       bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                             "alpha": 0.8}, gid=LABEL_GID, zorder=4)
        for row in range(LABEL_ROWS):
            text.set_y(0.98 - 0.075 * row)
            box = text.get_window_extent(renderer)  # type: ignore[arg-type]
            if not any(box.overlaps(other) for other in placed):
                placed.append(box)
                break
        else:
            text.remove()
            hidden += 1
    return hidden


def _spectrum_panel(ax: Axes, f: np.ndarray, a: np.ndarray, lines: Sequence[LineResult],
                    fmax: float, renderer: object, title: str, ylabel: str,
                    excluded: frozenset[tuple[str, int]] = frozenset()) -> None:
    keep = (f > 0) & (f <= fmax)
    ax.plot(f[keep], a[keep], lw=0.6, color="C0", zorder=2)
    ax.set_yscale("log")
    positive = a[keep][a[keep] > 0]
    if positive.size:
        ax.set_ylim(float(np.percentile(positive, 1)) / 2, float(positive.max()) * 30)
    ax.set_xlim(0, fmax)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, loc="left")
    hidden = _mark_lines(ax, lines, fmax, renderer, excluded)
    if hidden:
        ax.text(1.0, -0.18, f"{hidden} labels left out (no room)", transform=ax.transAxes,
                ha="right", fontsize=7, color="0.4")


def plot_analysis(result: AnalysisFigure, max_frequency_hz: float | None = None) -> Figure:
    """Four panels of an analysis (:meth:`millvib.AnalysisResult.plot` hands its data):
    (a) the signal, (b) its amplitude spectrum, (c) the squared envelope spectrum, both with
    the fault lines marked and labelled, (d) the kurtogram with the demodulation band."""
    # A fixed layout: the label rows are placed against the final axes positions.
    fig = Figure(figsize=(11, 12))
    FigureCanvasAgg(fig)
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    ax_t, ax_f, ax_e, ax_k = fig.subplots(4, 1, height_ratios=[1, 1.3, 1.3, 1])
    fig.subplots_adjust(left=0.08, right=0.9, top=0.93, bottom=0.05, hspace=0.45)
    found = ", ".join(result.detected) or "no fault line"
    speed = f"{result.speed_rpm:g} r/min"
    if result.speed_source != "stated":
        speed += f" stated, lines at {result.speed_rpm_estimated:.5g} r/min"
    # The file's name only: a long folder would push the verdict off the figure.
    fig.suptitle(f"{PurePath(result.source).name}: {speed}, {result.fs_hz:g} Hz, "
                 f"{result.duration_s:.3g} s; detected: {found}")
    _signal_panel(ax_t, result)

    top_line = max(ln.expected_hz for ln in result.lines) if result.lines else result.fs_hz / 2
    fmax = max_frequency_hz or min(result.fs_hz / 2, 1.15 * top_line)
    direct = [ln for ln in result.lines if ln.spectrum == "direct"]
    enveloped = [ln for ln in result.lines if ln.spectrum == "envelope"]
    f, a = result.spectrum
    _spectrum_panel(ax_f, f, a, direct, fmax, renderer, "(b) amplitude spectrum",
                    f"amplitude [{result.units}]")
    fe, ae = result.envelope
    lo, hi = result.band_hz
    _spectrum_panel(ax_e, fe, ae, enveloped, min(fmax, float(fe[-1])), renderer,
                    f"(c) squared envelope spectrum, band {lo:.0f}-{hi:.0f} Hz",
                    f"amplitude [({result.units})$^2$]",
                    result.excluded)

    kg = result.kurtogram
    if kg is None:
        ax_k.text(0.5, 0.5, f"band given: {lo:g}-{hi:g} Hz (no kurtogram)",
                  transform=ax_k.transAxes, ha="center", va="center")
        ax_k.set_axis_off()
    else:
        rows = np.arange(len(kg.levels) + 1)
        mesh = ax_k.pcolormesh(kg.edges_hz, rows, kg.image, cmap="viridis", shading="flat")
        ax_k.set_yticks(rows[:-1] + 0.5, [f"{lev:g}" for lev in kg.levels])
        ax_k.invert_yaxis()
        if kg.band_level is None:  # a file: the band, over every level
            ax_k.add_patch(Rectangle((kg.band_lo_hz, 0), kg.band_width_hz, len(kg.levels),
                                     fill=False, ec="red", lw=1.5))
        else:
            i = kg.levels.index(kg.band_level)
            ax_k.add_patch(Rectangle((kg.band_lo_hz, i), kg.band_width_hz, 1, fill=False,
                                     ec="red", lw=1.5))
        ax_k.set_xlabel("frequency [Hz]")
        ax_k.set_ylabel("level")
        kurtosis = ("" if kg.band_kurtosis is None
                    else f", kurtosis {kg.band_kurtosis:.3g}")
        ax_k.set_title(f"(d) kurtogram: band {lo:.0f}-{hi:.0f} Hz{kurtosis}", loc="left")
        cax = fig.add_axes((0.91, ax_k.get_position().y0, 0.015, ax_k.get_position().height))
        fig.colorbar(mesh, cax=cax, label="spectral kurtosis")
    return fig


def _signal_panel(ax: Axes, result: AnalysisFigure) -> None:
    x = result.signal
    if x is None:
        ax.text(0.5, 0.5, f"(a) signal: not held by the result file ({result.duration_s:.3g} "
                f"s of {result.quantity} at {result.fs_hz:g} Hz)", transform=ax.transAxes,
                ha="center", va="center")
        ax.set_axis_off()
        return
    t = np.arange(x.size) / result.fs_hz
    step = max(1, x.size // 20000)
    ax.plot(t[::step], x[::step], lw=0.4, color="C0")
    ax.set_xlim(0, t[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{result.quantity} [{result.units}]")
    ax.set_title("(a) signal" + (f" (every {ordinal(step)} sample)" if step > 1 else ""),
                 loc="left")
