"""The figure of a result Dataset, by its kind (:data:`FIGURES`): a run (Fig. 5 pair), a
waterfall (Figs. 8-19), an indicator sweep (Fig. 20), a design map (Fig. 21), a run-up, an
analysis, a run-up analysis, an identification or a calibration.

One table serves every figure of a result: ``--plot`` of the commands and each result's
``plot()`` hand their Dataset to :func:`figure_of_dataset` where they draw from it, and
``millvib plot FILE`` draws the Dataset :func:`millvib.io.read_dataset` gives. Its keys are
the kinds of :data:`millvib.io.KINDS`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from millvib.errors import MillvibError
from millvib.io.kinds import KIND_ATTR, KINDS, file_kind

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

#: A kind's figure: (Dataset, upper end of spectra [Hz] or None for the kind's own) -> Figure.
FigureOf = Callable[["xr.Dataset", "float | None"], "Figure"]
#: Kinds as :func:`dataset_kind` names them (the keys of :data:`millvib.io.KINDS`).
DatasetKind = str

#: Peaks labelled in the spectrum of a run figure.
RUN_FIGURE_PEAKS = 8
#: Upper end of a run's spectrum panel when none is given [Hz].
RUN_MAX_FREQUENCY_HZ = 1000.0


def _run(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.analysis import fault_lines, labelled_peaks
    from millvib.plotting.run import plot_run

    a = ds.attrs
    lines = fault_lines(float(a["f_axis_hz"]), float(a["bpfo_hz"]), float(a["bpfi_hz"]),
                        [float(f) for f in a["natural_frequencies_hz"]])
    peaks = labelled_peaks(ds["frequency"].values, ds["amplitude"].values, lines,
                           count=RUN_FIGURE_PEAKS)
    return plot_run(ds, peaks, max_frequency_hz=max_frequency_hz or RUN_MAX_FREQUENCY_HZ)


def _waterfall(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.waterfall import plot_waterfall

    a = ds.attrs
    slopes = {"f_axis": a["f_axis_hz_per_rpm"], "BPFO": a["bpfo_hz_per_rpm"],
              "BPFI": a["bpfi_hz_per_rpm"]}
    return plot_waterfall(ds, slopes, list(a["natural_frequencies_hz"]))


def _design(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.design import plot_design

    return plot_design(ds)


def _indicators(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.indicators import plot_indicators

    return plot_indicators(ds)


def _runup(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.runup import plot_runup

    return plot_runup(ds)


def _analysis(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.diagnosis import figure_of_analysis_dataset

    return figure_of_analysis_dataset(ds, max_frequency_hz)


def _identification(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.identify import figure_of_identify_dataset

    return figure_of_identify_dataset(ds)


def _calibration(ds: xr.Dataset, max_frequency_hz: float | None) -> Figure:
    from millvib.plotting.calibration import plot_calibration

    return plot_calibration(ds)


#: The figure of each kind of file (every key of :data:`millvib.io.KINDS`).
FIGURES: dict[str, FigureOf] = {
    "run": _run, "waterfall": _waterfall, "indicators": _indicators, "design": _design,
    "runup": _runup, "runup_analysis": _runup, "analysis": _analysis,
    "identification": _identification, "calibration": _calibration,
}


def dataset_kind(ds: xr.Dataset) -> DatasetKind:
    """The kind of a millvib Dataset (its ``millvib_kind``, or what its older markers say).

    Raises :class:`MillvibError` for a Dataset of no kind or of one millvib cannot draw."""
    kind = file_kind(ds)
    if kind is None:
        raise MillvibError(f"the file names no kind (no {KIND_ATTR!r} attribute nor an older "
                           "marker); millvib draws the files it writes: "
                           f"{', '.join(KINDS)}")
    if kind not in FIGURES:
        raise MillvibError(f"{KIND_ATTR} = {kind!r}: not a kind of file this millvib draws; "
                           f"allowed: {', '.join(FIGURES)}")
    return kind


def figure_of_dataset(ds: xr.Dataset, max_frequency_hz: float | None = None) -> Figure:
    """The figure of a result Dataset as written by millvib, by its kind.

    The bearing lines and natural frequencies are read from the file's attributes (recorded
    when it was written), so nothing is recomputed. ``max_frequency_hz`` [Hz] is the upper
    end of a run's spectrum panel (1000 Hz when None) and of an analysis's spectra (its own
    choice when None); the other figures take their range from the file.
    """
    return FIGURES[dataset_kind(ds)](ds, max_frequency_hz)

