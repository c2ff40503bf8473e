"""Figure labels: the paper's notation, inside the axes, never on top of each other or of the
natural-frequency markers (checked on the rendered figure from the text boxes)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import xarray as xr

from millvib.analysis import Peak
from millvib.plotting.labels import MARKER_GID, PEAK_GID, mathtext
from millvib.plotting.run import plot_run
from millvib.plotting.waterfall import plot_waterfall

NATURAL_HZ = [122.7, 388.2, 687.8]


def _boxes(fig, ax, gid):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in ax.texts if t.get_gid() == gid]


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _check_layout(fig, ax, min_labels):
    labels = _boxes(fig, ax, PEAK_GID)
    markers = _boxes(fig, ax, MARKER_GID)
    frame = ax.get_window_extent(fig.canvas.get_renderer())
    assert len(labels) >= min_labels
    for box in labels + markers:
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, (box, frame)
        assert frame.y0 <= box.y0 and box.y1 <= frame.y1, (box, frame)
    for a, b in itertools.combinations(labels, 2):
        assert not _overlap(a, b), (a, b)
    for a in labels:
        for m in markers:
            assert not _overlap(a, m), (a, m)


def _run_dataset(peaks_hz, heights, f_max=1000.0):
    """A run Dataset as millvib writes one, with a spectrum of narrow peaks."""
    f = np.arange(0.0, f_max + 1.0, 1.0)
    amp = np.full(f.shape, 1e-10)
    for fp, h in zip(peaks_hz, heights, strict=True):
        amp[round(fp)] = h
    t = np.linspace(0.0, 1.3, 500)
    attrs = {"fault.inner_axial_mm": 2.5, "fault.inner_circumferential_mm": 3.5,
             "fault.label": "de1", "fault.outer_width_mm": 1.0, "operation.speed_rpm": 1225.0,
             "settle_s": 0.3, "natural_frequencies_hz": np.array(NATURAL_HZ)}
    return xr.Dataset({"x2": ("time", np.sin(40 * t) * 1e-7), "amplitude": ("frequency", amp)},
                      coords={"time": t, "frequency": f}, attrs=attrs)


# Crowded on purpose: peaks on the natural frequencies, side by side, at both ends of the
# axis and as tall as the tallest.
CROWDED = [(122.0, 2.1e-7, "6*f_axis (near f1)"), (123.0, 2.0e-7, "f1"),
           (393.0, 1.7e-7, "BPFI-3*f_axis (near f2)"), (388.0, 1.2e-7, "19*f_axis (near f2)"),
           (2.0, 2.1e-7, "f_axis"), (998.0, 2.1e-7, "2*BPFI+3*f_axis"),
           (414.0, 0.75e-7, "BPFI-2*f_axis"), (434.0, 0.6e-7, "BPFI-f_axis"),
           (403.0, 0.4e-7, "BPFO"), (455.0, 0.4e-7, "BPFI"), (688.0, 1.0e-7, "")]


def test_run_figure_labels_inside_and_apart():
    ds = _run_dataset([p[0] for p in CROWDED], [p[1] for p in CROWDED])
    peaks = [Peak(f, a, label) for f, a, label in CROWDED]
    fig = plot_run(ds, peaks)
    ax = fig.axes[1]
    _check_layout(fig, ax, min_labels=6)
    # One marker per natural frequency on the axis, in the paper's notation.
    assert sorted(t.get_text() for t in ax.texts if t.get_gid() == MARKER_GID) == [
        "$f_{1}$", "$f_{2}$", "$f_{3}$"]


def test_run_figure_labels_inside_a_short_axis():
    """With --max-frequency 150 the peaks beyond it are not labelled and the rest stay in."""
    ds = _run_dataset([p[0] for p in CROWDED], [p[1] for p in CROWDED])
    fig = plot_run(ds, [Peak(f, a, label) for f, a, label in CROWDED], max_frequency_hz=150.0)
    ax = fig.axes[1]
    _check_layout(fig, ax, min_labels=2)
    texts = [t.get_text() for t in ax.texts if t.get_gid() == PEAK_GID]
    assert not any("BPFI" in t for t in texts)


def test_waterfall_line_labels_inside_and_apart():
    speeds = np.arange(100.0, 2301.0, 100.0)
    f = np.arange(0.0, 1001.0, 1.0)
    amp = np.full((speeds.size, f.size), 1e-9)
    ds = xr.Dataset({"amplitude": (("speed_rpm", "frequency"), amp)},
                    coords={"speed_rpm": speeds, "frequency": f})
    # f_axis = n/60; BPFO and BPFI slopes of the paper's bearing at 1225 r/min.
    slopes = {"f_axis": 1 / 60, "BPFO": 402.9 / 1225, "BPFI": 454.6 / 1225}
    fig = plot_waterfall(ds, slopes, NATURAL_HZ)
    ax = fig.axes[1]
    _check_layout(fig, ax, min_labels=6)


@pytest.mark.parametrize(("label", "expected"), [
    ("f_axis", r"$f_{\mathrm{axis}}$"),
    ("6*f_axis (near f1)", r"$6f_{\mathrm{axis}}$ (near $f_{1}$)"),
    ("BPFI-3*f_axis", r"$\mathrm{BPFI} - 3f_{\mathrm{axis}}$"),
    ("2*BPFO+f_axis (near f2)", r"$2\mathrm{BPFO} + f_{\mathrm{axis}}$ (near $f_{2}$)"),
    ("f3", "$f_{3}$"),
    ("12*BPFO", r"$12\mathrm{BPFO}$"),
    ("something else $", r"something else \$"),
])
def test_labels_in_the_papers_notation(label, expected):
    assert mathtext(label) == expected
