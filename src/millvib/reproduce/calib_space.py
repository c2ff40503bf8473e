"""What the calibration fits and how finely: the unknowns (the values the paper does not give),
their search box, and the calibration profiles.

The unknowns are the axial and horizontal initial contact deformations z0 and y0 of eq. (20),
the axis ratio a/b of the elliptical inner pit (each preset keeps its Table 3 area S), and,
optionally, the number of roller rows acting in parallel. The search works in the unit cube:
z0 and a/b are mapped logarithmically (a factor matters, not a difference), y0 linearly
(its range contains 0, the default), the rows logarithmically and rounded.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.errors import MillvibError
from millvib.parameters import (
    AREA_KEYS,
    CompoundFault,
    Declared,
    Parameters,
    declared,
    preset_sizes,
)

Array = NDArray[np.float64]

#: The unknowns that are declared fields, by key.
DECLARED: dict[str, Declared] = {key: declared(full) for key, full in (
    ("preload_z0_mm", "operation.preload_z0_mm"), ("preload_y0_mm", "operation.preload_y0_mm"),
    ("rows", "bearing.rows"))}
#: The keys of the unknowns, with their units for the report (from their declarations; a
#: count or ratio shows none).
UNITS = {key: "" if unit == "1" else unit for key, unit in (
    ("preload_z0_mm", DECLARED["preload_z0_mm"].unit),
    ("preload_y0_mm", DECLARED["preload_y0_mm"].unit),
    ("inner_aspect", AREA_KEYS["inner_aspect"][1]), ("rows", DECLARED["rows"].unit))}
#: The largest inner pit of the presets (de6, in6): its area S = pi*a*b [mm^2].
LARGEST_PIT_MM2 = math.pi * math.prod(preset_sizes("de6")[1:])  # type: ignore[index]


@dataclass(frozen=True)
class Unknown:
    """One unknown: its key, its search bounds [its unit] and how the unit interval maps
    onto them."""

    key: str
    lo: float
    hi: float
    log: bool = False
    integer: bool = False

    def __post_init__(self) -> None:
        if self.key in DECLARED:  # a search box within the field's declared bounds
            DECLARED[self.key].check_range(self.lo, self.hi, "calibration range")

    def value(self, u: float) -> float:
        """The value at ``u`` in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        v = (math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
             if self.log else self.lo + u * (self.hi - self.lo))
        return float(round(v)) if self.integer else v

    def unit(self, v: float) -> float:
        """The unit-interval coordinate of the value ``v``."""
        if self.log:
            return (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (v - self.lo) / (self.hi - self.lo)


def largest_aspect(params: Parameters) -> float:
    """The largest a/b for which the largest preset pit still fits the roller (2a <= Le)."""
    half = params.bearing.roller_length_mm / 2.0
    return math.pi * half * half / LARGEST_PIT_MM2


def default_unknowns(params: Parameters, rows: bool = False) -> tuple[Unknown, ...]:
    """The search box: z0 from 0.002 to 0.2 mm (a decade either side of the default 0.02
    mm), y0 from -0.05 to 0.05 mm, a/b from 0.25 to the largest that fits the roller and,
    with ``rows``, 2 to 16 rows."""
    box = [Unknown("preload_z0_mm", 0.002, 0.2, log=True),
           Unknown("preload_y0_mm", -0.05, 0.05),
           Unknown("inner_aspect", 0.25, largest_aspect(params) * (1 - 1e-9), log=True)]
    if rows:
        box.append(Unknown("rows", 2, 16, log=True, integer=True))
    return tuple(box)


def default_values(params: Parameters, keys: Sequence[str]) -> list[float]:
    """The values of the unknowns in ``params`` (a/b of the presets: 2.5/3.5)."""
    f = CompoundFault.preset("de1")
    found = {"preload_z0_mm": params.operation.preload_z0_mm,
             "preload_y0_mm": params.operation.preload_y0_mm,
             "inner_aspect": f.inner_axial_mm / f.inner_circumferential_mm,
             "rows": float(params.bearing.rows)}
    return [float(found[k]) for k in keys]


def with_unknowns(params: Parameters, keys: Sequence[str], values: Sequence[float] | Array
                  ) -> tuple[Parameters, float]:
    """``params`` with the preloads and rows set, and the pit aspect a/b to apply to the
    presets (see :func:`fault`)."""
    aspect = default_values(params, ["inner_aspect"])[0]
    changes: dict[str, object] = {}
    for key, v in zip(keys, values, strict=True):
        if key == "rows":
            changes[DECLARED[key].key] = round(v)
        elif key in DECLARED:
            changes[DECLARED[key].key] = float(v)
        elif key == "inner_aspect":
            aspect = float(v)
        else:
            raise MillvibError(f"calibration unknown {key!r}: allowed {', '.join(UNITS)}")
    return params.with_values(changes), aspect


def fault(preset: str, aspect: float) -> CompoundFault:
    """A preset with its inner pit of the same area S reshaped to the axis ratio a/b."""
    f = CompoundFault.preset(preset)
    if math.isclose(aspect, f.inner_axial_mm / f.inner_circumferential_mm, rel_tol=1e-12):
        return f
    return CompoundFault.from_area(f.outer_width_mm, f.inner_area_mm2, aspect,
                                   label=f"{preset}, a/b {aspect:.3g}")


@dataclass(frozen=True)
class CalibrationProfile:
    """How much the calibration spends: the Sobol design's size, the evaluations of the
    local polish, the steady window and settling time of the runs at the resonances, the
    relative speed offsets around each crossing at which the resonance is sampled, and the
    points of the z0 line."""

    name: str
    sobol_points: int  #: a power of 2
    polish_evals: int
    window_s: float
    settle_s: float
    offsets: tuple[float, ...]
    seed: int = 0
    #: z0 values (log-spaced over its interval, the other unknowns at their defaults) run
    #: besides the budget: how z0 alone scales the amplitudes
    z0_line: int = 5

    @property
    def budget(self) -> int:
        """Candidates in all: the defaults, the design and the polish."""
        return 1 + self.sobol_points + self.polish_evals

    def with_budget(self, budget: int) -> CalibrationProfile:
        """The profile cut (or extended) to ``budget`` candidates in all: six tenths of the
        rest after the defaults (rounded down to a power of 2) for the design, the rest for
        the polish."""
        if budget < 2:
            raise MillvibError(f"calibration budget = {budget}: allowed >= 2 candidates")
        rest = budget - 1
        design = 2 ** max(0, math.floor(math.log2(max(1.0, 0.6 * rest))))
        return dataclasses.replace(self, sobol_points=min(design, rest),
                                   polish_evals=rest - min(design, rest))


QUICK_CALIBRATION = CalibrationProfile("quick", sobol_points=64, polish_evals=31,
                                       window_s=0.5, settle_s=0.2, offsets=(0.0,))
FULL_CALIBRATION = CalibrationProfile("full", sobol_points=128, polish_evals=47,
                                      window_s=1.0, settle_s=0.3, offsets=(-0.01, 0.0, 0.01))
