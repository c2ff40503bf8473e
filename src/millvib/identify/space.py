"""The free parameters of a fit, their bounds and the unit cube the search works in.

Each free parameter has a physical range (from :mod:`millvib.parameters` and the geometry of
the bearing), a default search range, and a map from the unit interval: linear, except the
inner pit area, searched linearly in sqrt(S) (the pit's linear size), so that small pits get
their share of the design.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.errors import MillvibError
from millvib.parameters import (
    AREA_KEYS,
    ASPECT_LIMIT,
    INNER_AXIAL_PER_K_MM,
    INNER_CIRCUMFERENTIAL_PER_K_MM,
    CompoundFault,
    Declared,
    Parameters,
    declared,
)

Array = NDArray[np.float64]

#: Free parameters that are declared fields, by free key.
DECLARED: dict[str, Declared] = {key: declared(full) for key, full in (
    ("outer_width_mm", "fault.outer_width_mm"), ("preload_z0_mm", "operation.preload_z0_mm"),
    ("preload_y0_mm", "operation.preload_y0_mm"),
    ("contact_angle_deg", "bearing.contact_angle_deg"))}


def _shown_unit(unit: str) -> str:
    return "" if unit == "1" else unit


#: Parameters that can be free, with their units for messages (from their declarations).
UNITS = {"outer_width_mm": DECLARED["outer_width_mm"].unit,
         "inner_area_mm2": AREA_KEYS["inner_area_mm2"][1],
         "preload_z0_mm": DECLARED["preload_z0_mm"].unit,
         "preload_y0_mm": DECLARED["preload_y0_mm"].unit,
         "inner_aspect": _shown_unit(AREA_KEYS["inner_aspect"][1]),
         "contact_angle_deg": DECLARED["contact_angle_deg"].unit}
KEYS = tuple(UNITS)
#: The axis ratios a/b searched: a subrange of (0, ASPECT_LIMIT) wide enough for any pit
#: a recording can tell apart.
ASPECT_RANGE = (0.05, 20.0)
assert 0.0 < ASPECT_RANGE[0] < ASPECT_RANGE[1] < ASPECT_LIMIT
DEFAULT_FREE = ("outer_width_mm", "inner_area_mm2")
#: Largest inner pit area searched by default: Table 3's de6, 8.75*pi*10^2 mm^2.
DEFAULT_MAX_AREA_MM2 = 8.75 * math.pi * 100.0
DEFAULT_ASPECT = INNER_AXIAL_PER_K_MM / INNER_CIRCUMFERENTIAL_PER_K_MM


def base_aspect(params: Parameters) -> float:
    """The pit aspect a/b of ``params`` (2.5/3.5 when it has no inner pit)."""
    f = params.fault
    return f.inner_axial_mm / f.inner_circumferential_mm if f.has_inner else DEFAULT_ASPECT


def physical_range(key: str, params: Parameters) -> tuple[float, float, bool]:
    """(lo, hi, hi_open) of a free parameter for the bearing of ``params``: the declared
    bounds of its field, narrowed by the bearing where a cross-check applies (the outer pit
    narrower than the roller, the inner pit no longer than the roller)."""
    b = params.bearing
    if key == "outer_width_mm":  # declared 0..1000, and < roller_diameter_mm
        d = DECLARED[key]
        assert d.lo is not None and d.hi is not None
        return d.lo, min(d.hi, b.roller_diameter_mm), True
    if key == "inner_area_mm2":
        a_max = b.roller_length_mm / 2.0  # 2a <= roller length
        return 0.0, math.pi * a_max * a_max / base_aspect(params), False
    if key == "inner_aspect":
        return ASPECT_RANGE[0], ASPECT_RANGE[1], False
    if key in DECLARED:
        d = DECLARED[key]
        assert d.lo is not None and d.hi is not None
        return d.lo, d.hi, d.hi_open
    raise KeyError(key)


def default_range(key: str, params: Parameters) -> tuple[float, float]:
    """The range searched when none is given: a subrange of :func:`physical_range` chosen
    for the mill (pits up to de6's, z0 up to twice the given one, the contact angle within 8
    deg of the given one)."""
    _, hi, _ = physical_range(key, params)
    op = params.operation
    return {
        "outer_width_mm": (0.0, min(8.0, 0.5 * hi)),
        "inner_area_mm2": (0.0, min(DEFAULT_MAX_AREA_MM2, hi)),
        "preload_z0_mm": (0.0, min(hi, max(0.1, 2.0 * op.preload_z0_mm))),
        "preload_y0_mm": (-0.05, 0.05),
        "inner_aspect": (0.3, 3.0),
        "contact_angle_deg": (max(0.0, params.bearing.contact_angle_deg - 8.0),
                              min(40.0, params.bearing.contact_angle_deg + 8.0)),
    }[key]


@dataclass(frozen=True)
class Space:
    """The free parameters (in order) and their search bounds [their units]."""

    keys: tuple[str, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]

    @property
    def dim(self) -> int:
        return len(self.keys)

    def _sq(self, i: int) -> bool:
        return self.keys[i] == "inner_area_mm2"

    def from_unit(self, u: Array) -> Array:
        """Unit-cube points (n, dim) -> parameter values (n, dim)."""
        u = np.clip(np.atleast_2d(np.asarray(u, dtype=np.float64)), 0.0, 1.0)
        out = np.empty_like(u)
        for i in range(self.dim):
            lo, hi = self.lo[i], self.hi[i]
            if self._sq(i):
                out[:, i] = (math.sqrt(lo) + (math.sqrt(hi) - math.sqrt(lo)) * u[:, i]) ** 2
            else:
                out[:, i] = lo + (hi - lo) * u[:, i]
        return out

    def to_unit(self, theta: Array) -> Array:
        theta = np.atleast_2d(np.asarray(theta, dtype=np.float64))
        out = np.empty_like(theta)
        for i in range(self.dim):
            lo, hi = self.lo[i], self.hi[i]
            if self._sq(i):
                out[:, i] = (np.sqrt(np.maximum(theta[:, i], 0.0)) - math.sqrt(lo)) / (
                    math.sqrt(hi) - math.sqrt(lo))
            else:
                out[:, i] = (theta[:, i] - lo) / (hi - lo)
        return out


def make_space(params: Parameters, free: Sequence[str] | str | None,
               bounds: Mapping[str, tuple[float, float]] | None,
               names: Mapping[str, str] | None = None) -> Space:
    """Validate ``free`` and ``bounds`` and build the :class:`Space`. ``names`` gives the
    argument names for messages (``free``/``bounds`` in Python, ``--free``/``--bounds`` on
    the command line)."""
    nm = {"free": "free", "bounds": "bounds", **(names or {})}
    if free is None:
        keys: list[str] = list(DEFAULT_FREE)
    else:
        items = free.split(",") if isinstance(free, str) else list(free)
        keys = [str(k).strip() for k in items if str(k).strip()]
        bad = [k for k in keys if k not in UNITS]
        if bad or not keys or len(set(keys)) != len(keys):
            raise MillvibError(f"{nm['free']} = {','.join(map(str, items))!r}: allowed one or "
                               f"more distinct of {', '.join(KEYS)}")
    bounds = dict(bounds or {})
    for key in bounds:
        if key not in keys:
            raise MillvibError(f"{nm['bounds']} {key}: not a free parameter; allowed: "
                               f"{', '.join(keys)} (add it to {nm['free']})")
    lo_all, hi_all = [], []
    for key in keys:
        plo, phi, hi_open = physical_range(key, params)
        if key in bounds:
            pair = bounds[key]
            try:
                lo, hi = (float(pair[0]), float(pair[1]))
            except (TypeError, ValueError, IndexError):
                raise MillvibError(f"{nm['bounds']} {key} = {pair!r}: give LO:HI") from None
            op = "<" if hi_open else "<="
            if not (math.isfinite(lo) and math.isfinite(hi) and plo <= lo < hi
                    and (hi < phi if hi_open else hi <= phi)):
                raise MillvibError(
                    f"{nm['bounds']} {key}={lo:g}:{hi:g}: allowed {plo:g} <= LO < HI {op} "
                    f"{phi:.6g} {UNITS[key]}".rstrip())
        else:
            lo, hi = default_range(key, params)
        lo_all.append(lo)
        hi_all.append(hi)
    return Space(tuple(keys), tuple(lo_all), tuple(hi_all))


def apply(params: Parameters, keys: Sequence[str], values: Sequence[float]) -> Parameters:
    """``params`` with the free parameters set (the fault rebuilt from outer width, inner area
    and aspect; the label describes the sizes)."""
    f = params.fault
    outer = f.outer_width_mm
    area = f.inner_area_mm2
    aspect = base_aspect(params)
    changes: dict[str, object] = {}
    for key, v in zip(keys, values, strict=True):
        v = float(v)
        if key == "outer_width_mm":
            outer = v
        elif key == "inner_area_mm2":
            area = v
        elif key == "inner_aspect":
            aspect = v
        elif key in DECLARED:
            changes[DECLARED[key].key] = v
    fault = CompoundFault.from_area(outer, area, aspect) if area > 0 else CompoundFault(
        outer_width_mm=outer, inner_axial_mm=0.0, inner_circumferential_mm=0.0)
    return params.with_values({**changes, "fault": fault})
