"""The building blocks of the parameter declarations: the bounded number types, a field's
declaration of its meaning and unit, and the pydantic configuration every section shares."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field

_CONFIG = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


# Every physical input has a documented range (docs/parameters.md): a finite float in [lo, hi],
# wide enough for any rolling mill and its bearing, narrow enough that no step of the model
# overflows or underflows.
Mass = Annotated[float, Field(ge=1.0, le=1e8, allow_inf_nan=False)]  # [kg]
Stiffness = Annotated[float, Field(ge=1e3, le=1e14, allow_inf_nan=False)]  # [N/m]
Damping = Annotated[float, Field(ge=0.0, le=1e12, allow_inf_nan=False)]  # [N*s/m]
Diameter = Annotated[float, Field(ge=1.0, le=1e4, allow_inf_nan=False)]  # [mm]
RollerSize = Annotated[float, Field(ge=0.1, le=1e3, allow_inf_nan=False)]  # [mm]
ContactConstant = Annotated[float, Field(ge=1.0, le=1e9, allow_inf_nan=False)]
PitSize = Annotated[float, Field(ge=0.0, le=1e3, allow_inf_nan=False)]  # [mm]
Speed = Annotated[float, Field(ge=1e-3, le=1e5, allow_inf_nan=False)]  # [r/min]
Step = Annotated[float, Field(ge=1e-12, le=1.0, allow_inf_nan=False)]  # [s]
Duration = Annotated[float, Field(ge=1e-4, le=1e7, allow_inf_nan=False)]  # [s]
Settle = Annotated[float, Field(ge=0.0, le=1e7, allow_inf_nan=False)]  # [s]
SampleRate = Annotated[float, Field(ge=1000.0, le=1e7, allow_inf_nan=False)]  # [Hz]
Bandwidth = Annotated[float, Field(ge=10.0, le=5e6, allow_inf_nan=False)]  # [Hz]
#: The anti-alias filter needs a transition band: bandwidth_hz <= (1 - BAND_MARGIN)*fs/2.
BAND_MARGIN = 0.05


def _declare(description: str, unit: str) -> Any:
    """The rest of a parameter's declaration besides its type and bounds: its meaning (one
    line, shown by ``millvib config ranges`` and the config template) and its unit (``"1"``
    for a count or a ratio, ``""`` for a text choice)."""
    return Field(description=description, json_schema_extra={"unit": unit})

#: Contact angle of the paper's bearing, 13 deg 8' 21" (Table 2) [deg].
PAPER_CONTACT_ANGLE_DEG = 13.0 + 8.0 / 60.0 + 21.0 / 3600.0

Formulation = Literal["paper", "consistent"]
Backend = Literal["reference", "fast"]


__all__ = [
    "BAND_MARGIN", "PAPER_CONTACT_ANGLE_DEG", "Backend", "Bandwidth", "ContactConstant",
    "Damping", "Diameter", "Duration", "Formulation", "Mass", "NonNegative", "PitSize",
    "Positive", "RollerSize", "SampleRate", "Settle", "Speed", "Step", "Stiffness",
]
