"""Immutable, validated model parameters.

Every parameter object is a frozen (pydantic) dataclass: construction validates, so an object
that exists is a valid one, and :func:`dataclasses.replace` builds validated variants.
Units follow one rule: SI unless the field name says otherwise (``_mm``, ``_deg``, ``_rpm``).
The defaults are the paper's mill (Table 1), bearing (Table 2) and severity de1 (Table 3).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import types
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, TypeAdapter, ValidationError, model_validator
from pydantic.dataclasses import dataclass

from millvib.errors import (
    MillvibError,
    as_real,
    format_validation_error,
    is_int,
    is_real,
    require_type,
)
from millvib.limits import (
    DEFAULT_MAX_MEMORY_MB,
    DEFAULT_MAX_STEPS,
    MAX_MEMORY_MB_CEILING,
    MAX_STEPS_CEILING,
)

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


@dataclass(frozen=True, config=_CONFIG)
class MillStructure:
    """Lumped vertical model of the four-high mill, Table 1 (R1 roughing mill, 1780 HSM).

    m1 back-up roll [kg], m2 work roll with bearing inner ring [kg], m3 bearing outer ring with
    chock [kg]; k0 work roll to strip, k1 back-up roll to frame, k2 back-up to work roll,
    k3 chock to frame [N/m]; c1, c2, c3 the matching dampings [N*s/m].
    """

    m1: Annotated[Mass, _declare("back-up roll equivalent mass [kg]", "kg")] = 7.59e4
    m2: Annotated[Mass, _declare(
        "work roll + bearing inner ring equivalent mass [kg]", "kg")] = 1.596e4
    m3: Annotated[Mass, _declare("bearing outer ring + chock equivalent mass [kg]", "kg")] = 6.34e3
    k0: Annotated[Stiffness, _declare("work roll - strip stiffness [N/m]", "N/m")] = 2.566e10
    k1: Annotated[Stiffness, _declare("back-up roll - frame stiffness [N/m]", "N/m")] = 3.241e10
    k2: Annotated[Stiffness, _declare(
        "back-up roll - work roll stiffness [N/m]", "N/m")] = 5.948e10
    k3: Annotated[Stiffness, _declare("chock - frame stiffness [N/m]", "N/m")] = 1.184e11
    c1: Annotated[Damping, _declare("back-up roll - frame damping [N*s/m]", "N*s/m")] = 3e6
    c2: Annotated[Damping, _declare("back-up roll - work roll damping [N*s/m]", "N*s/m")] = 5e5
    c3: Annotated[Damping, _declare("chock - frame damping [N*s/m]", "N*s/m")] = 3e5


@dataclass(frozen=True, config=_CONFIG)
class BearingGeometry:
    """Work-roll tapered roller bearing, Table 2.

    ``pitch_diameter_mm`` defaults to (do + di)/2 as in eq. (23). ``rows`` is the number of
    roller rows acting in parallel (the printed eq. (21) carries the factor 8).
    ``stiffness_coefficient`` is the constant of the line-contact law eq. (9)
    [N/mm^(10/9) per mm^(8/9) of contact length].
    """

    outer_diameter_mm: Annotated[Diameter, _declare(
        "bearing outer diameter do [mm]", "mm")] = 900.0
    bore_diameter_mm: Annotated[Diameter, _declare("bearing bore di [mm]", "mm")] = 710.0
    outer_race_diameter_mm: Annotated[Diameter, _declare(
        "outer raceway mean diameter D0 [mm]", "mm")] = 845.0
    roller_diameter_mm: Annotated[RollerSize, _declare(
        "roller mean diameter Db [mm]", "mm")] = 49.8
    roller_length_mm: Annotated[RollerSize, _declare(
        "effective roller length Le [mm]", "mm")] = 53.64
    rollers: Annotated[int, Field(ge=3, le=1000), _declare(
        "number of rollers Z per row (integer >= 3)", "1")] = 42
    contact_angle_deg: Annotated[float, Field(ge=0, lt=45, allow_inf_nan=False), _declare(
        "contact angle alpha [deg], 0 <= alpha < 45 (13 deg 8' 21\")", "deg")] = (
        PAPER_CONTACT_ANGLE_DEG
    )
    pitch_diameter_mm: Annotated[Diameter | None, _declare(
        "pitch diameter dm [mm]; leave out for (do + di)/2", "mm")] = None
    rows: Annotated[int, Field(ge=1, le=64), _declare(
        "roller rows acting in parallel (the factor 8 of eq. 21)", "1")] = 8
    stiffness_coefficient: Annotated[ContactConstant, _declare(
        "line-contact stiffness constant of eq. (9)", "N/mm^(10/9) per mm^(8/9)")] = 8.06e4

    @model_validator(mode="after")
    def _check_geometry(self) -> BearingGeometry:
        """The bearing as a whole must be able to exist: the diameters ordered bore < pitch <
        outer raceway < outer diameter, the roller within the ring section (do - di)/2 and the
        rollers side by side on the pitch circle, Z*Db < pi*dm."""
        do, di, d0 = self.outer_diameter_mm, self.bore_diameter_mm, self.outer_race_diameter_mm
        db, dm = self.roller_diameter_mm, self.pitch_mm
        if di >= do:
            raise ValueError(f"bore_diameter_mm = {di:g} must be smaller than "
                             f"outer_diameter_mm = {do:g}")
        if d0 >= do:
            raise ValueError(f"outer_race_diameter_mm = {d0:g}: the outer raceway must lie "
                             f"inside the ring; allowed: < outer_diameter_mm = {do:g}")
        if not di < dm < d0:
            key = "pitch_diameter_mm" if self.pitch_diameter_mm is not None else (
                "outer_race_diameter_mm")
            value = dm if key == "pitch_diameter_mm" else d0
            raise ValueError(f"{key} = {value:g}: the raceways must be ordered bore "
                             f"{di:g} < pitch {dm:g} < outer raceway {d0:g} mm")
        section = 0.5 * (do - di)
        if db >= section:
            raise ValueError(f"roller_diameter_mm = {db:g}: the roller must fit in the ring "
                             f"section (outer_diameter_mm - bore_diameter_mm)/2; allowed: < "
                             f"{section:g} mm")
        if db >= d0 / 2:
            raise ValueError(f"roller_diameter_mm = {db:g} must be smaller than the "
                             f"outer raceway radius {d0 / 2:g} mm")
        fit = max_rollers(db, dm)
        if self.rollers > fit:
            raise ValueError(f"rollers = {self.rollers}: {self.rollers} rollers of "
                             f"{db:g} mm do not fit on the {dm:g} mm pitch circle (Z*Db < "
                             f"pi*dm); allowed: <= {fit}")
        return self

    @property
    def pitch_mm(self) -> float:
        """Pitch diameter dm [mm]: the given one, or (do + di)/2 (eq. 23)."""
        if self.pitch_diameter_mm is not None:
            return self.pitch_diameter_mm
        return 0.5 * (self.outer_diameter_mm + self.bore_diameter_mm)

    @property
    def alpha_rad(self) -> float:
        """Contact angle alpha [rad]."""
        return math.radians(self.contact_angle_deg)

    @property
    def outer_race_radius_mm(self) -> float:
        """Outer raceway mean radius r0 = D0/2 [mm]."""
        return 0.5 * self.outer_race_diameter_mm


def max_rollers(roller_diameter_mm: float, pitch_diameter_mm: float) -> int:
    """Most rollers of diameter Db that fit side by side on the pitch circle dm: the largest
    Z with Z*Db < pi*dm."""
    ratio = math.pi * pitch_diameter_mm / roller_diameter_mm
    z = math.floor(ratio)
    return z - 1 if z >= ratio else z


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


def parse_fault_text(text: str, key: str = "severity", *, shown: str | None = None,
                     allowed: str = FAULT_FORMS, name_item: bool = False) -> CompoundFault:
    """The one reader of a fault written as text: a preset name (``"de3"``, ``"in2"``,
    ``"healthy"``, any case, surrounding blanks ignored) or explicit sizes ``"OUTER/A/B"``
    [mm] (outer pit width, inner semi-axes along the roller and the raceway); the label is
    the preset name or the sizes (``"2/2.5/3.5"``).

    Errors are a :class:`FaultTextError` naming ``key`` and ``shown`` (the whole text the
    user wrote, default ``text``) with ``allowed``; ``name_item`` quotes the item or size at
    fault in the reason (for a list, where the text holds several)."""
    if not isinstance(text, str):
        raise FaultTextError(key, str(text), "must be text", allowed)
    whole = text if shown is None else shown
    item = text.strip()
    if "/" in item:
        parts = [part.strip() for part in item.split("/")]
        if len(parts) != 3:
            why = "must give three sizes OUTER/A/B"
            raise FaultTextError(key, whole, f"{item!r} {why}" if name_item else why, allowed)
        for part in parts:
            if not _SIZE.fullmatch(part):
                why = f"{part!r} is not a number" if name_item else "sizes must be numbers"
                raise FaultTextError(key, whole, why, allowed)
        sizes = [float(part) for part in parts]
        try:
            return CompoundFault(outer_width_mm=sizes[0], inner_axial_mm=sizes[1],
                                 inner_circumferential_mm=sizes[2],
                                 label="/".join(f"{v:g}" for v in sizes))
        except ValidationError as exc:
            raise FaultTextError(key, whole, format_validation_error(exc), None) from None
    if preset_sizes(item) is None:
        why = f"unknown severity {item!r}" if name_item else "unknown severity"
        raise FaultTextError(key, whole, why, allowed)
    return CompoundFault.preset(item)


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


@dataclass(frozen=True, config=_CONFIG)
class CompoundFault:
    """Compound raceway fault: a rectangular outer pit and an elliptical inner pit.

    ``outer_width_mm`` is the circumferential width b of the outer pit (eq. 13), 0 for none.
    The inner pit is an ellipse with semi-axis ``inner_axial_mm`` (a, along the roller, eq. 8)
    and ``inner_circumferential_mm`` (b, along the raceway, eq. 7); either 0 means no inner pit.
    ``label`` names the fault in result files, tables and figures. It always describes the
    fault it is on: a preset name only when the sizes are that preset's, otherwise the sizes
    (``"outer 4 mm + inner 15x21 mm"``). None, or a preset name whose sizes differ (for
    example after :func:`dataclasses.replace`), is replaced by that description; any other
    text is kept as the caller's own name for the fault.
    """

    outer_width_mm: Annotated[PitSize, _declare(
        "outer pit width b [mm] (0: no outer pit)", "mm")] = 1.0
    inner_axial_mm: Annotated[PitSize, _declare(
        "inner pit semi-axis a along the roller [mm]", "mm")] = INNER_AXIAL_PER_K_MM
    inner_circumferential_mm: Annotated[PitSize, _declare(
        "inner pit semi-axis b along the raceway [mm]", "mm")] = INNER_CIRCUMFERENTIAL_PER_K_MM
    label: Annotated[str | None, _declare(
        "the fault's name in result files, tables and figures", "")] = None

    @model_validator(mode="after")
    def _describe(self) -> CompoundFault:
        sizes = (self.outer_width_mm, self.inner_axial_mm, self.inner_circumferential_mm)
        if self.label is None or _names_other_sizes(self.label, sizes):
            object.__setattr__(self, "label", describe_fault(*sizes))
        elif self.label.strip().lower() in PRESETS:
            object.__setattr__(self, "label", self.label.strip().lower())
        return self

    @property
    def inner_area_mm2(self) -> float:
        """Area of the inner pit S = pi*a*b [mm^2]."""
        return math.pi * self.inner_axial_mm * self.inner_circumferential_mm

    @property
    def has_inner(self) -> bool:
        return self.inner_axial_mm > 0 and self.inner_circumferential_mm > 0

    @property
    def has_outer(self) -> bool:
        return self.outer_width_mm > 0

    @classmethod
    def preset(cls, name: str) -> CompoundFault:
        """A named fault: ``de1``..``de6`` (Table 3), ``in1``..``in6`` (outer width fixed at
        2 mm, inner area of Table 3 level i: the series of Figs. 8-13) or ``healthy``."""
        if not isinstance(name, str):
            raise TypeError(f"CompoundFault.preset(name): expected a preset name (str), one of "
                            f"{', '.join(PRESETS)}; got {type(name).__name__}")
        sizes = preset_sizes(name)
        if sizes is None:
            raise MillvibError(
                f"severity = {name!r}: unknown preset; allowed: {', '.join(PRESETS)}",
                key="severity")
        return cls(outer_width_mm=sizes[0], inner_axial_mm=sizes[1],
                   inner_circumferential_mm=sizes[2], label=name.strip().lower())

    @classmethod
    def from_area(
        cls,
        outer_width_mm: float,
        inner_area_mm2: float,
        aspect: float = INNER_AXIAL_PER_K_MM / INNER_CIRCUMFERENTIAL_PER_K_MM,
        label: str | None = None,
    ) -> CompoundFault:
        """Inner pit from its area S [mm^2] and the axis ratio a/b (default 2.5/3.5)."""
        if not (math.isfinite(inner_area_mm2) and inner_area_mm2 >= 0):
            raise MillvibError(f"inner_area_mm2 = {inner_area_mm2}: must be a finite number >= 0",
                               key="inner_area_mm2")
        if not (math.isfinite(aspect) and 0 < aspect < ASPECT_LIMIT):
            raise MillvibError(f"inner_aspect = {aspect}: must be a finite number > 0, < 1e6",
                               key="inner_aspect")
        b = math.sqrt(inner_area_mm2 / (math.pi * aspect))
        return cls(outer_width_mm=outer_width_mm, inner_axial_mm=aspect * b,
                   inner_circumferential_mm=b, label=label)


@dataclass(frozen=True, config=_CONFIG)
class Operation:
    """Operating point: roll speed n [r/min] (eq. 5), the initial contact deformations
    y0 (horizontal) and z0 (axial) of eq. (20) [mm], and the angle of the inner pit centre at
    t = 0, measured from 3 o'clock [deg]."""

    speed_rpm: Annotated[Speed, _declare("roll speed n [r/min]", "r/min")] = 100.0
    preload_y0_mm: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False), _declare(
        "initial horizontal contact deformation y0 of eq. (20) [mm]", "mm")] = 0.0
    preload_z0_mm: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False), _declare(
        "initial axial contact deformation z0 of eq. (20) [mm]", "mm")] = 0.02
    inner_fault_start_deg: Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False),
                                     _declare("inner pit angle at t = 0 from 3 o'clock [deg]",
                                              "deg")] = 0.0


@dataclass(frozen=True, config=_CONFIG)
class Parameters:
    """Everything that defines the physical problem.

    ``formulation`` selects the contact deformation of eq. (20): ``"paper"`` as printed
    (relative displacement projected with cos(phi_j), force with sin(phi_j)), or
    ``"consistent"`` (both with sin(phi_j), release gamma along the contact normal).
    """

    mill: MillStructure = dataclasses.field(default_factory=MillStructure)
    bearing: BearingGeometry = dataclasses.field(default_factory=BearingGeometry)
    fault: CompoundFault = dataclasses.field(default_factory=CompoundFault)
    operation: Operation = dataclasses.field(default_factory=Operation)
    formulation: Annotated[Formulation, _declare(
        "contact model of eq. (20): \"paper\" (as printed) or \"consistent\"", "")] = "paper"

    @model_validator(mode="after")
    def _check_fault_fits(self) -> Parameters:
        b, f = self.bearing, self.fault
        if 2.0 * f.inner_axial_mm > b.roller_length_mm:
            raise ValueError(
                f"fault.inner_axial_mm = {f.inner_axial_mm:g}: the inner pit (2a = "
                f"{2 * f.inner_axial_mm:g} mm) must not be longer than the roller "
                f"(roller_length_mm = {b.roller_length_mm:g}); allowed: <= "
                f"{b.roller_length_mm / 2:g}"
            )
        if f.outer_width_mm >= b.roller_diameter_mm:
            raise ValueError(
                f"fault.outer_width_mm = {f.outer_width_mm:g}: the outer pit must be narrower "
                f"than the roller (roller_diameter_mm = {b.roller_diameter_mm:g})"
            )
        if 2.0 * f.inner_circumferential_mm >= b.outer_race_diameter_mm:
            raise ValueError(
                f"fault.inner_circumferential_mm = {f.inner_circumferential_mm:g}: must be "
                f"smaller than the outer raceway radius {b.outer_race_radius_mm:g} mm"
            )
        return self

    def with_speed(self, speed_rpm: float) -> Parameters:
        """A copy at another roll speed [r/min] (a number; numpy scalars accepted)."""
        speed = as_real(speed_rpm, "speed_rpm", "a roll speed [r/min] (a number)")
        return dataclasses.replace(
            self, operation=dataclasses.replace(self.operation, speed_rpm=speed)
        )

    def with_values(self, values: Mapping[str, object]) -> Parameters:
        """A copy with parameters set by key, validated once: ``{"bearing.contact_angle_deg":
        12.0, "preload_z0_mm": 0.03}``. A key is ``section.field`` (sections ``mill``,
        ``bearing``, ``fault``, ``operation``; ``run.`` for ``operation.``), a field name
        that only one section has, ``formulation``, or a whole section (``"fault"``: a
        :class:`CompoundFault`). Numbers are taken as the field's type (an integral float
        for an integer field). Errors are one-line :class:`MillvibError` whose ``key`` is the
        key given."""
        changes: dict[str, dict[str, Any]] = {}
        whole: dict[str, Any] = {}
        given: dict[str, str] = {}
        for key, value in values.items():
            if key in PARAMETER_SECTIONS and isinstance(value, PARAMETER_SECTIONS[key]):
                whole[key] = value
                given[key] = key
                continue
            d = declared(key)
            if d.section not in (*PARAMETER_SECTIONS, ""):
                raise MillvibError(f"{key}: not a parameter of the problem (a "
                                   f"{d.owner.__name__} setting)", key=key)
            given[d.name] = key
            if d.section == "":
                whole[d.name] = d.coerce(value)
            else:
                changes.setdefault(d.section, {})[d.name] = d.coerce(value)
        try:
            for section, fields in changes.items():
                base = whole.get(section, getattr(self, section))
                whole[section] = dataclasses.replace(base, **fields)
            return dataclasses.replace(self, **whole)
        except ValidationError as exc:
            message = format_validation_error(exc)
            named = message.split(" ", 1)[0].rstrip(":").rsplit(".", 1)[-1]
            raise MillvibError(message, key=given.get(named, next(iter(given)))) from None

    def with_fault(self, fault: CompoundFault) -> Parameters:
        """A copy with another fault."""
        if not isinstance(fault, CompoundFault):
            raise TypeError(f"with_fault(fault): expected a CompoundFault, got "
                            f"{type(fault).__name__}")
        return dataclasses.replace(self, fault=fault)


@dataclass(frozen=True, config=_CONFIG)
class SolverSettings:
    """How to integrate and what to analyse.

    ``dt_s`` None picks the step from the resolution rule (see
    :func:`millvib.simulate.plan_run`): each fault passage spans ``steps_per_event`` steps and
    the highest natural period ``steps_per_period`` steps and 2*``steps_per_period`` output
    samples (a fixed step: twice as many of each). ``duration_s`` is the total
    simulated time from rest, ``settle_s`` the initial part discarded before any spectrum or
    statistic. None picks ``settle_s`` from the operating point (see
    :func:`millvib.simulate.settling_time`: 0.3 s unless a static load must decay) and a steady
    window of at least ``min_window_s`` seconds and ``min_window_revolutions`` roll
    revolutions. ``max_steps`` and ``max_memory_mb`` [MiB] bound one run's work and the memory
    of its stored time series (:mod:`millvib.limits`); a run beyond them is refused before it
    starts.
    """

    dt_s: Annotated[Step | None, _declare(
        "time step [s]; leave out for the resolution rule", "s")] = None
    duration_s: Annotated[Duration | None, _declare(
        "total simulated time from rest [s]; leave out for settle + window", "s")] = None
    settle_s: Annotated[Settle | None, _declare(
        "initial time discarded before analysis [s]; leave out for the operating-point rule "
        "(0.3 s without a static load)", "s")] = None
    steps_per_event: Annotated[int, Field(ge=1, le=10_000), _declare(
        "resolution rule: at least N steps per fault passage (a fixed step: 2N)", "1")] = 10
    steps_per_period: Annotated[int, Field(ge=4, le=100_000), _declare(
        "resolution rule: at least N steps per highest natural period (a fixed step: 2N "
        "steps)", "1")] = 20
    min_window_s: Annotated[Duration, _declare(
        "shortest steady window when duration_s is not given [s]", "s")] = 1.0
    min_window_revolutions: Annotated[float, Field(ge=0.0, le=1e6, allow_inf_nan=False),
                                      _declare("... and at least this many roll revolutions",
                                               "1")] = 2.0
    backend: Annotated[Backend, _declare(
        "\"reference\" (readable numpy) or \"fast\" (compiled)", "")] = "fast"
    max_steps: Annotated[int, Field(ge=1, le=MAX_STEPS_CEILING), _declare(
        "refuse a run of more RK4 steps than this (work limit)", "1")] = DEFAULT_MAX_STEPS
    max_memory_mb: Annotated[float, Field(gt=0, le=MAX_MEMORY_MB_CEILING, allow_inf_nan=False),
                             _declare("refuse a run whose stored time series needs more [MiB]",
                                      "MiB")] = DEFAULT_MAX_MEMORY_MB
    sample_rate_hz: Annotated[SampleRate, _declare(
        "simulated accelerometer: output samples a second [Hz]", "Hz")] = 51200.0
    bandwidth_hz: Annotated[Bandwidth, _declare(
        "simulated accelerometer: band in which the output is faithful (anti-alias filtered) "
        "[Hz], < sample_rate_hz/2", "Hz")] = 20000.0

    @model_validator(mode="after")
    def _check_times(self) -> SolverSettings:
        if self.bandwidth_hz >= 0.5 * self.sample_rate_hz * (1 - BAND_MARGIN):
            raise ValueError(
                f"bandwidth_hz = {self.bandwidth_hz:g}: must be below sample_rate_hz/2 "
                f"= {0.5 * self.sample_rate_hz:g} by at least {100 * BAND_MARGIN:g} % "
                f"(allowed: 10 .. {0.5 * self.sample_rate_hz * (1 - BAND_MARGIN):g}; "
                f"usual: sample_rate_hz/2.56 = {self.sample_rate_hz / 2.56:g})"
            )
        if (
            self.duration_s is not None
            and self.settle_s is not None
            and self.settle_s >= self.duration_s
        ):
            raise ValueError(
                f"settle_s = {self.settle_s:g} must be shorter than duration_s = "
                f"{self.duration_s:g} (duration is the total simulated time)"
            )
        return self


def require_params(params: object, name: str = "params") -> None:
    """TypeError naming the argument unless ``params`` is a :class:`Parameters`."""
    require_type(params, Parameters, name, "a millvib.Parameters (for a preset: "
                 "Parameters(fault=CompoundFault.preset('de1')))")


# --- declarations: every parameter's meaning, unit and bounds, read from its field

#: The sections of :class:`Parameters` that hold parameters, by attribute name.
PARAMETER_SECTIONS: dict[str, type] = {"mill": MillStructure, "bearing": BearingGeometry,
                                       "fault": CompoundFault, "operation": Operation}

_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


@dataclasses.dataclass(frozen=True)
class Declared:
    """One parameter as its field declares it: ``key`` (``section.field``; the section is
    ``""`` for a field of :class:`Parameters` itself, ``settings`` for
    :class:`SolverSettings`), meaning, unit, kind, bounds (``lo``/``hi``, None for none;
    ``*_open`` for a strict bound), whether it may be left unset, the allowed texts of a
    choice, and the default."""

    key: str
    section: str
    name: str
    owner: type
    description: str
    unit: str
    kind: Literal["integer", "number", "text"]
    lo: float | None
    hi: float | None
    lo_open: bool
    hi_open: bool
    optional: bool
    choices: tuple[str, ...]
    default: Any

    def bounds(self) -> list[str]:
        """The bounds as text, e.g. ``[">= 0", "< 45"]``."""
        out = []
        if self.lo is not None:
            out.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            out.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return out

    def allowed(self) -> str:
        """What a value may be, in words: ``finite number >= 0, < 45``."""
        if self.choices:
            return " or ".join(f'"{v}"' for v in self.choices)
        if self.kind == "text":
            return "text" + (", or not set" if self.optional else "")
        text = ("integer" if self.kind == "integer" else "finite number") + (
            " " + ", ".join(self.bounds()) if self.bounds() else "")
        return text + (", or not set" if self.optional else "")

    def admits(self, value: float) -> bool:
        """Whether the number ``value`` lies within the bounds."""
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return not (self.hi is not None and (value >= self.hi if self.hi_open
                                             else value > self.hi))

    def check_range(self, lo: float, hi: float, what: str) -> None:
        """Refuse a range [lo, hi] (``what`` names it) that leaves the bounds."""
        if not (self.admits(lo) and self.admits(hi)):
            raise MillvibError(f"{what} {self.name} = {lo:g}:{hi:g}: outside the declared "
                               f"range of {self.key} ({self.allowed()})", key=self.name)

    def coerce(self, value: object) -> object:
        """A number as the field's type: a float for a number, an int for an integer (an
        integral float accepted); anything else is left to the validation."""
        if self.kind == "integer" and is_int(value):
            return int(value)  # type: ignore[call-overload]
        if self.kind == "integer" and is_real(value) and float(value).is_integer():  # type: ignore[arg-type]
            return int(float(value))  # type: ignore[arg-type]
        if self.kind == "number" and is_real(value):
            return float(value)  # type: ignore[arg-type]
        return value

    def check(self, value: object, key: str | None = None) -> object:
        """``value`` (coerced) validated against this field alone; a one-line
        :class:`MillvibError` naming ``key`` (default the field's name) otherwise."""
        key = self.name if key is None else key
        value = self.coerce(value)
        try:
            return _adapter(self.owner, self.name).validate_python(value)
        except ValidationError as exc:
            raise MillvibError(format_validation_error(exc, prefix=key), key=key) from None


@functools.cache
def _adapter(owner: type, name: str) -> TypeAdapter[Any]:
    info = owner.__pydantic_fields__[name]  # type: ignore[attr-defined]
    return TypeAdapter(Annotated[info.annotation, *info.metadata],  # type: ignore[arg-type]
                       config=ConfigDict(strict=True, allow_inf_nan=False))


def _declare_field(section: str, owner: type, name: str) -> Declared:
    info = owner.__pydantic_fields__[name]  # type: ignore[attr-defined]
    ann = info.annotation
    union = typing.get_origin(ann) in (typing.Union, types.UnionType)
    args = typing.get_args(ann) if union else ()
    optional = type(None) in args
    metas = list(info.metadata)
    core = ann
    for arg in args:
        metas += list(getattr(arg, "metadata", []))
        for inner in typing.get_args(arg)[1:]:
            metas += list(getattr(inner, "metadata", []))
        if arg is not type(None):
            core = typing.get_args(arg)[0] if typing.get_origin(arg) is Annotated else arg
    bounds: dict[str, float] = {}
    for m in metas:
        for attr, _ in _BOUNDS:
            if getattr(m, attr, None) is not None:
                bounds[attr] = float(getattr(m, attr))
    choices = tuple(typing.get_args(core)) if typing.get_origin(core) is Literal else ()
    kind: Literal["integer", "number", "text"] = (
        "integer" if core is int else "number" if core is float else "text")
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    return Declared(
        key=f"{section}.{name}" if section else name, section=section, name=name, owner=owner,
        description=info.description or "", unit=str(extra.get("unit", "")), kind=kind,
        lo=bounds.get("gt", bounds.get("ge")), hi=bounds.get("lt", bounds.get("le")),
        lo_open="gt" in bounds, hi_open="lt" in bounds, optional=optional, choices=choices,
        default=info.default)


@functools.cache
def declarations() -> dict[str, Declared]:
    """Every declared parameter by key: the fields of the :data:`PARAMETER_SECTIONS`
    (``bearing.rollers``), of :class:`Parameters` itself (``formulation``) and of
    :class:`SolverSettings` (``settings.dt_s``), in declaration order."""
    owners: list[tuple[str, type]] = [*PARAMETER_SECTIONS.items(), ("", Parameters),
                                      ("settings", SolverSettings)]
    out: dict[str, Declared] = {}
    for section, owner in owners:
        for name in owner.__pydantic_fields__:  # type: ignore[attr-defined]
            if section == "" and name in PARAMETER_SECTIONS:
                continue
            d = _declare_field(section, owner, name)
            out[d.key] = d
    return out


@functools.cache
def _by_name() -> dict[str, tuple[Declared, ...]]:
    out: dict[str, tuple[Declared, ...]] = {}
    for d in declarations().values():
        out[d.name] = (*out.get(d.name, ()), d)
    return out


def declared(key: str) -> Declared:
    """The declaration of ``key``: ``section.field``, ``run.field`` (a config key: the
    operating point, ``formulation`` or a solver setting) or a field name only one section
    has. A :class:`MillvibError` naming the key for anything else."""
    table = declarations()
    if key in table:
        return table[key]
    section, _, name = key.rpartition(".")
    if section == "run":
        for candidate in (f"operation.{name}", name, f"settings.{name}"):
            if candidate in table:
                return table[candidate]
    elif not section:
        found = _by_name().get(name, ())
        if len(found) == 1:
            return found[0]
    raise MillvibError(f"{key}: unknown parameter; allowed: {', '.join(table)}", key=key)
