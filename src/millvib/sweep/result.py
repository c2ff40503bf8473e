"""A sweep's result: its Dataset (:func:`~millvib.sweep.run_sweep` returns it) with the
protocol every result has: ``kind``, ``to_xarray()``, ``to_dict()``, ``plot()``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from millvib.io import file_kind
from millvib.sweep.assemble import summarise

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A sweep's Dataset (see docs/file-format.md, *Sweep files*) as a result."""

    dataset: xr.Dataset

    def __repr__(self) -> str:
        sizes = ", ".join(f"{k}: {v}" for k, v in self.dataset["x2_p2p"].sizes.items())
        return f"SweepResult({self.kind} over {sizes or 'one point'})"

    @property
    def kind(self) -> str:
        """The kind of its file (``millvib_kind``): waterfall, indicators or design."""
        return str(file_kind(self.dataset))

    def to_xarray(self) -> xr.Dataset:
        """The sweep's Dataset (the one :func:`~millvib.sweep.run_sweep` returned)."""
        return self.dataset

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (:func:`~millvib.sweep.summarise`; the sweep commands'
        ``--json`` adds the path, the format and the wall time)."""
        return summarise(self.dataset)

    def plot(self, path: str | None = None) -> Figure:
        """The figure of its kind (:func:`millvib.plotting.dataset.figure_of_dataset`)."""
        from millvib.plotting.dataset import figure_of_dataset

        fig = figure_of_dataset(self.dataset)
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig
