"""What the verdict rules share: :func:`judge` (the ratio rule of numerical claims), the
:class:`Context` a rule measures on, and the builder of a report row from a table row.

Numerical verdicts: "agree" within 25 %, "partly" within a factor of 2, "differ" beyond.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from millvib.parameters import BearingGeometry
from millvib.reproduce import measures as m
from millvib.reproduce.paper_values import PaperValue
from millvib.reproduce.report import Claim, Verdict
from millvib.reproduce.results import Reproduction

AGREE = 0.25
PARTLY = 2.0

#: (y0, z0) [mm] and the sweep made with them.
PreloadRows = Sequence[tuple[float, float, xr.Dataset]]


def judge(paper: float, ours: float) -> Verdict:
    """agree within 25 %, partly within a factor of 2, else differ."""
    if paper == 0 or not np.isfinite(ours) or ours <= 0:
        return "differ"
    ratio = ours / paper
    if abs(ratio - 1) <= AGREE:
        return "agree"
    if 1 / PARTLY <= ratio <= PARTLY:
        return "partly"
    return "differ"


def metres(x: float | None) -> str:
    """A length [m] as the report shows it; "n/a" for none."""
    return "n/a" if x is None else f"{x:.2e} m"


def trend(values: Sequence[float] | np.ndarray) -> str:
    """A series as the report shows it (three significant digits)."""
    return ", ".join(f"{v:.3g}" for v in values)


def rank(v: Verdict) -> int:
    """0 for agree, 1 for partly, 2 for differ: the best of several verdicts is the least."""
    return {"agree": 0, "partly": 1, "differ": 2}[v]


def graded(full: bool, some: bool) -> Verdict:
    """agree when ``full`` holds, else partly when ``some`` does, else differ."""
    return "agree" if full else ("partly" if some else "differ")


@dataclass
class Context:
    """What the rules measure on: the reproduction's base parameters, natural frequencies,
    runs and sweeps, and the preload study's sweeps."""

    rep: Reproduction
    indicator_rows: PreloadRows = ()  #: the Fig. 20 series for each preload tried
    de3_rows: PreloadRows = ()  #: the de3 waterfall for each preload tried
    modes: dict[str, float] = field(default_factory=dict)  #: f1, f2 [Hz]
    _primary: dict[tuple[int, str, str | None], float | None] = field(default_factory=dict)

    @property
    def bearing(self) -> BearingGeometry:
        """The bearing of the reproduction's base parameters."""
        return self.rep.base.bearing

    def series(self, name: str) -> xr.Dataset:
        """The waterfall sweep of a fault preset (``in1`` .. ``de6``)."""
        return self.rep.sweeps[f"waterfall_{name}"]

    def primary(self, ds: xr.Dataset, mode: str, source: str | None = None) -> float | None:
        """:func:`measures.primary_resonance` at mode ``f1`` or ``f2`` (kept once measured)."""
        key = (id(ds), mode, source)
        if key not in self._primary:
            self._primary[key] = m.primary_resonance(ds, self.bearing, self.modes[mode], source)
        return self._primary[key]

    def best(self, ds: xr.Dataset, mode: str) -> float:
        """The stronger primary resonance (BPFO or BPFI) at ``mode`` [m]; NaN if neither."""
        value = self.primary(ds, mode)
        return float("nan") if value is None else value

    def races(self, ds: xr.Dataset, mode: str) -> tuple[float | None, float | None]:
        """The BPFO and the BPFI primary resonance at ``mode`` [m]."""
        return self.primary(ds, mode, "BPFO"), self.primary(ds, mode, "BPFI")


Rule = Callable[[PaperValue, Context], list[Claim]]


def paper_text(row: PaperValue) -> str:
    """The "paper" cell of a row: its own text, else its value in its unit."""
    if row.paper:
        return row.paper
    return metres(row.value[0]) if row.unit == "m" else f"{row.value[0]:.1f} {row.unit}"


def claim_row(row: PaperValue, ours: str, verdict: Verdict, reason: str | None = None,
              **fill: Any) -> list[Claim]:
    """The row's claim; ``reason`` defaults to the row's "why" unless it agrees."""
    if reason is None:
        reason = "" if verdict == "agree" else row.why
    return [Claim(row.key, row.figure, row.statement.format(**fill), paper_text(row), ours,
                  verdict, reason)]


def words(row: PaperValue, name: str) -> list[str]:
    """A space-separated ``on`` entry of a row as a list (series names, harmonics)."""
    return str(row.at(name)).split()
