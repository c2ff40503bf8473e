"""Units of recorded values: what each unit measures and its factor to SI.

A unit names the quantity (acceleration, velocity, displacement), so ``--units`` also says
what was measured. Factors are exact by definition: the standard gravity g = 9.80665 m/s^2
(3rd CGPM, 1901), the inch = 0.0254 m (international yard and pound, 1959), the mil
= 0.001 in = 25.4 um.
"""

from __future__ import annotations

from collections.abc import Mapping

from millvib.errors import ParameterError

G = 9.80665  #: standard gravity [m/s^2]
INCH = 0.0254  #: [m]

#: Unit -> (quantity, factor to the SI unit of that quantity).
UNITS: dict[str, tuple[str, float]] = {
    "g": ("acceleration", G),
    "mg": ("acceleration", 1e-3 * G),
    "m/s2": ("acceleration", 1.0),
    "mm/s2": ("acceleration", 1e-3),
    "in/s2": ("acceleration", INCH),
    "m/s": ("velocity", 1.0),
    "mm/s": ("velocity", 1e-3),
    "um/s": ("velocity", 1e-6),
    "in/s": ("velocity", INCH),
    "m": ("displacement", 1.0),
    "mm": ("displacement", 1e-3),
    "um": ("displacement", 1e-6),
    "in": ("displacement", INCH),
    "mil": ("displacement", 1e-3 * INCH),
}
#: Other spellings of the same units.
ALIASES = {"m/s^2": "m/s2", "m/s²": "m/s2", "m s-2": "m/s2", "mm/s^2": "mm/s2",
           "in/s^2": "in/s2", "ips": "in/s", "µm/s": "um/s", "μm/s": "um/s", "µm": "um",
           "μm": "um", "micron": "um", "microns": "um", "mils": "mil", "thou": "mil",
           "inch": "in", "in.": "in"}


_LISTING = "; ".join(
    f"{q} " + ", ".join(u for u, (uq, _) in UNITS.items() if uq == q)
    for q in ("acceleration", "velocity", "displacement"))


def resolve_units(units: object, what: str = "units") -> tuple[str, float]:
    """(quantity, factor to SI) of a unit name (case and the spellings of :data:`ALIASES`
    aside); anything else is refused naming ``what`` and the units allowed."""
    if not isinstance(units, str):
        raise ParameterError(f"{what} = {units!r}: allowed a unit name: {_LISTING}", "units")
    key = units.strip()
    key = ALIASES.get(key, ALIASES.get(key.lower(), key))
    if key not in UNITS and key.lower() in UNITS:
        key = key.lower()
    if key not in UNITS:
        raise ParameterError(f"{what} = {units!r}: unknown unit; allowed: {_LISTING}",
                             "units")
    return UNITS[key]


def check_quantity(quantity: str | None, units: str | None, names: Mapping[str, str]) -> None:
    """A ``quantity`` given beside ``units`` must be the one the units measure."""
    if quantity is None or units is None:
        return
    implied, _ = resolve_units(units, names["units"])
    if quantity != implied:
        raise ParameterError(f"{names['quantity']} = {quantity!r}: contradicts "
                             f"{names['units']} = {units!r}, a unit of {implied}; leave "
                             f"{names['quantity']} out (the units say what was measured)",
                             "quantity")
