"""The parameter sections (mill, bearing, fault, operation) and the whole problem
(:class:`Parameters`): frozen, validated pydantic dataclasses whose fields declare their
meaning, unit and bounds; and the one reader of a fault given as text."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import Field, ValidationError, model_validator
from pydantic.dataclasses import dataclass

from millvib.errors import (
    MillvibError,
    as_real,
    format_validation_error,
    require_type,
)
from millvib.parameters.declared import (
    declared,
    register,
)
from millvib.parameters.fault_text import (
    _SIZE,
    ASPECT_LIMIT,
    FAULT_FORMS,
    INNER_AXIAL_PER_K_MM,
    INNER_CIRCUMFERENTIAL_PER_K_MM,
    PRESETS,
    FaultTextError,
    _names_other_sizes,
    describe_fault,
    preset_sizes,
)
from millvib.parameters.fields import (
    _CONFIG,
    PAPER_CONTACT_ANGLE_DEG,
    ContactConstant,
    Damping,
    Diameter,
    Formulation,
    Mass,
    PitSize,
    RollerSize,
    Speed,
    Stiffness,
    _declare,
)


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


def require_params(params: object, name: str = "params") -> None:
    """TypeError naming the argument unless ``params`` is a :class:`Parameters`."""
    require_type(params, Parameters, name, "a millvib.Parameters (for a preset: "
                 "Parameters(fault=CompoundFault.preset('de1')))")


# --- declarations: every parameter's meaning, unit and bounds, read from its field

#: The sections of :class:`Parameters` that hold parameters, by attribute name.
PARAMETER_SECTIONS: dict[str, type] = {"mill": MillStructure, "bearing": BearingGeometry,
                                       "fault": CompoundFault, "operation": Operation}


for _section, _owner in (*PARAMETER_SECTIONS.items(), ("", Parameters)):
    register(_section, _owner)


__all__ = [
    "PARAMETER_SECTIONS", "BearingGeometry", "CompoundFault", "MillStructure", "Operation",
    "Parameters", "max_rollers", "parse_fault_text", "require_params",
]
