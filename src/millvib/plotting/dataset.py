"""The figure of a saved result file: a run (Fig. 5 pair), a waterfall (Figs. 8-19), an
indicator sweep (Fig. 20), a design map (Fig. 21) or a run-up, chosen from what the Dataset
holds."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from millvib.errors import MillvibError

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

DatasetKind = Literal["run", "runup", "waterfall", "design", "indicators"]

#: Peaks labelled in the spectrum of a run figure.
RUN_FIGURE_PEAKS = 8


def dataset_kind(ds: xr.Dataset) -> DatasetKind:
    """What a millvib Dataset holds: one run, or the kind of sweep.

    Raises :class:`MillvibError` for a Dataset that is neither."""
    if ds.attrs.get("millvib_kind") == "runup":
        return "runup"
    kind = ds.attrs.get("sweep_kind")
    if kind is None:
        if "time" in ds.dims:
            return "run"
    elif kind == "waterfall" or ("amplitude" in ds and "speed_rpm" in ds["amplitude"].dims):
        return "waterfall"
    elif kind == "design":
        return "design"
    else:
        return "indicators"
    raise MillvibError("file holds neither a run nor a sweep millvib can draw")


def figure_of_dataset(ds: xr.Dataset, max_frequency_hz: float = 1000.0) -> Figure:
    """The figure of a run or sweep Dataset as written by millvib.

    The bearing lines and natural frequencies are read from the file's attributes (recorded
    when it was written), so nothing is recomputed. ``max_frequency_hz`` [Hz] is the upper
    end of a run's spectrum panel.
    """
    kind = dataset_kind(ds)
    a = ds.attrs
    if kind == "runup":
        from millvib.plotting.runup import plot_runup

        return plot_runup(ds)
    if kind == "run":
        from millvib.analysis import fault_lines, labelled_peaks
        from millvib.plotting.run import plot_run

        lines = fault_lines(float(a["f_axis_hz"]), float(a["bpfo_hz"]), float(a["bpfi_hz"]),
                            [float(f) for f in a["natural_frequencies_hz"]])
        peaks = labelled_peaks(ds["frequency"].values, ds["amplitude"].values, lines,
                               count=RUN_FIGURE_PEAKS)
        return plot_run(ds, peaks, max_frequency_hz=max_frequency_hz)
    if kind == "waterfall":
        from millvib.plotting.waterfall import plot_waterfall

        slopes = {"f_axis": a["f_axis_hz_per_rpm"], "BPFO": a["bpfo_hz_per_rpm"],
                  "BPFI": a["bpfi_hz_per_rpm"]}
        return plot_waterfall(ds, slopes, list(a["natural_frequencies_hz"]))
    if kind == "design":
        from millvib.plotting.design import plot_design

        return plot_design(ds)
    from millvib.plotting.indicators import plot_indicators

    return plot_indicators(ds)
