"""The fault presets of the paper (Table 3), the description of a fault's sizes, and the
error of a fault given as text (:func:`~millvib.parameters.parse_fault_text` reads it)."""

from __future__ import annotations

import re
from typing import Any

from millvib.errors import (
    MillvibError,
)

#: Axial and circumferential semi-axes of the inner pit per unit of the severity factor k
#: (model spec: a = 2.5 k mm, b_i = 3.5 k mm, so S = 8.75 pi k^2 mm^2).
INNER_AXIAL_PER_K_MM = 2.5
INNER_CIRCUMFERENTIAL_PER_K_MM = 3.5
#: Severity factors k of Table 3 (S = 8.75 pi k^2).
SEVERITY_K = (1, 2, 4, 6, 8, 10)
SEVERITIES = tuple(f"de{i}" for i in range(1, 7))
INNER_SERIES = tuple(f"in{i}" for i in range(1, 7))
PRESETS = SEVERITIES + INNER_SERIES + ("healthy",)


def preset_sizes(name: str) -> tuple[float, float, float] | None:
    """(outer width, inner axial, inner circumferential semi-axis) [mm] of a preset, or None
    for an unknown name."""
    key = name.strip().lower()
    if key == "healthy":
        return (0.0, 0.0, 0.0)
    if key in SEVERITIES or key in INNER_SERIES:
        level = int(key[2:])
        k = SEVERITY_K[level - 1]
        outer = float(level) if key.startswith("de") else 2.0
        return (outer, INNER_AXIAL_PER_K_MM * k, INNER_CIRCUMFERENTIAL_PER_K_MM * k)
    return None


def describe_fault(outer_width_mm: float, inner_axial_mm: float,
                   inner_circumferential_mm: float) -> str:
    """The label of a fault of these sizes [mm]: the preset's name when they are exactly a
    preset's (de presets first, then in, then healthy), else the sizes, e.g.
    ``"outer 4 mm + inner 15x21 mm"`` (inner: semi-axes along the roller x along the
    raceway), ``"outer 2 mm"``, ``"no pit"``."""
    sizes = (outer_width_mm, inner_axial_mm, inner_circumferential_mm)
    for name in PRESETS:
        if preset_sizes(name) == sizes:
            return name
    parts = []
    if outer_width_mm > 0:
        parts.append(f"outer {outer_width_mm:g} mm")
    if inner_axial_mm > 0 and inner_circumferential_mm > 0:
        parts.append(f"inner {inner_axial_mm:g}x{inner_circumferential_mm:g} mm")
    return " + ".join(parts) if parts else "no pit"


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"
_DESCRIPTION = re.compile(rf"(?:outer {_NUMBER} mm)?(?: \+ )?(?:inner {_NUMBER}x{_NUMBER} mm)?"
                          r"|no pit")
_SIZE = re.compile(_NUMBER, re.IGNORECASE)

#: Keys that give the inner pit by its area instead of its two semi-axes (config ``[fault]``,
#: identify's free parameters; :meth:`CompoundFault.from_area`): meaning and unit.
AREA_KEYS: dict[str, tuple[str, str]] = {
    "inner_area_mm2": ("inner pit area S [mm^2], instead of the two semi-axes", "mm^2"),
    "inner_aspect": ("a/b used with inner_area_mm2 (default 2.5/3.5)", "1"),
}

#: Upper bound (exclusive) of the inner pit's axis ratio a/b given with its area.
ASPECT_LIMIT = 1e6

#: The forms of one fault in text (:func:`parse_fault_text`).
FAULT_FORMS = (f"presets {', '.join(PRESETS)}, or explicit sizes OUTER/A/B in mm (outer pit "
               "width, inner semi-axes along the roller and the raceway), e.g. 2/2.5/3.5")


class FaultTextError(MillvibError):
    """Fault text that names no fault: ``key`` is the key or flag it was given for, ``why``
    what is wrong with it (the message is ``key = 'text': why; allowed: ...``)."""

    def __init__(self, key: str, text: str, why: str, allowed: str | None = FAULT_FORMS
                 ) -> None:
        tail = f"; allowed: {allowed}" if allowed else ""
        super().__init__(f"{key} = {text!r}: {why}{tail}", key=key)
        self.text, self.why = text, why

    def __reduce__(self) -> tuple[Any, ...]:  # may be raised in a worker process
        return (_fault_text_error, (self.args[0], self.key, self.text, self.why))


def _fault_text_error(message: str, key: str, text: str, why: str) -> FaultTextError:
    exc = FaultTextError(key, text, why, None)
    exc.args = (message,)
    return exc


def _size_text(label: str) -> tuple[float, float, float] | None:
    """The sizes of a label written ``OUTER/A/B`` [mm] (no blanks), else None."""
    parts = label.split("/")
    if len(parts) != 3 or not all(_SIZE.fullmatch(p) and p.strip() == p for p in parts):
        return None
    return (float(parts[0]), float(parts[1]), float(parts[2]))


def _names_other_sizes(label: str, sizes: tuple[float, float, float]) -> bool:
    """Whether ``label`` names a fault by sizes (a preset name, a :func:`describe_fault`
    text or ``OUTER/A/B``) other than ``sizes``: such a label is stale, e.g. after
    :func:`dataclasses.replace`."""
    key = label.strip().lower()
    if key in PRESETS:
        return preset_sizes(key) != sizes
    if label and _DESCRIPTION.fullmatch(label):
        return label != describe_fault(*sizes)
    given = _size_text(label.strip())
    return given is not None and given != sizes


__all__ = [
    "AREA_KEYS", "ASPECT_LIMIT", "FAULT_FORMS", "INNER_AXIAL_PER_K_MM",
    "INNER_CIRCUMFERENTIAL_PER_K_MM", "INNER_SERIES", "PRESETS", "SEVERITIES", "SEVERITY_K",
    "FaultTextError", "describe_fault", "preset_sizes",
]
