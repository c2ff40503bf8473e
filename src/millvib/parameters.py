"""Immutable, validated model parameters.

Every parameter object is a frozen (pydantic) dataclass: construction validates, so an object
that exists is a valid one, and :func:`dataclasses.replace` builds validated variants.
Units follow one rule: SI unless the field name says otherwise (``_mm``, ``_deg``, ``_rpm``).
The defaults are the paper's mill (Table 1), bearing (Table 2) and severity de1 (Table 3).
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Annotated, Literal

from pydantic import ConfigDict, Field, model_validator
from pydantic.dataclasses import dataclass

from millvib.errors import MillvibError, as_real, require_type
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

    m1: Mass = 7.59e4
    m2: Mass = 1.596e4
    m3: Mass = 6.34e3
    k0: Stiffness = 2.566e10
    k1: Stiffness = 3.241e10
    k2: Stiffness = 5.948e10
    k3: Stiffness = 1.184e11
    c1: Damping = 3e6
    c2: Damping = 5e5
    c3: Damping = 3e5


@dataclass(frozen=True, config=_CONFIG)
class BearingGeometry:
    """Work-roll tapered roller bearing, Table 2.

    ``pitch_diameter_mm`` defaults to (do + di)/2 as in eq. (23). ``rows`` is the number of
    roller rows acting in parallel (the printed eq. (21) carries the factor 8).
    ``stiffness_coefficient`` is the constant of the line-contact law eq. (9)
    [N/mm^(10/9) per mm^(8/9) of contact length].
    """

    outer_diameter_mm: Diameter = 900.0
    bore_diameter_mm: Diameter = 710.0
    outer_race_diameter_mm: Diameter = 845.0
    roller_diameter_mm: RollerSize = 49.8
    roller_length_mm: RollerSize = 53.64
    rollers: Annotated[int, Field(ge=3, le=1000)] = 42
    contact_angle_deg: Annotated[float, Field(ge=0, lt=45, allow_inf_nan=False)] = (
        PAPER_CONTACT_ANGLE_DEG
    )
    pitch_diameter_mm: Diameter | None = None
    rows: Annotated[int, Field(ge=1, le=64)] = 8
    stiffness_coefficient: ContactConstant = 8.06e4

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
_SIZES = re.compile(rf"({_NUMBER})/({_NUMBER})/({_NUMBER})")


def _names_other_sizes(label: str, sizes: tuple[float, float, float]) -> bool:
    """Whether ``label`` names a fault by sizes (a preset name, a :func:`describe_fault`
    text or ``OUTER/A/B``) other than ``sizes``: such a label is stale, e.g. after
    :func:`dataclasses.replace`."""
    key = label.strip().lower()
    if key in PRESETS:
        return preset_sizes(key) != sizes
    if label and _DESCRIPTION.fullmatch(label):
        return label != describe_fault(*sizes)
    m = _SIZES.fullmatch(label.strip())
    if m:
        return tuple(float(v) for v in m.groups()) != sizes
    return False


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

    outer_width_mm: PitSize = 1.0
    inner_axial_mm: PitSize = INNER_AXIAL_PER_K_MM
    inner_circumferential_mm: PitSize = INNER_CIRCUMFERENTIAL_PER_K_MM
    label: str | None = None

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
                f"severity = {name!r}: unknown preset; allowed: {', '.join(PRESETS)}"
            )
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
            raise MillvibError(f"inner_area_mm2 = {inner_area_mm2}: must be a finite number >= 0")
        if not (math.isfinite(aspect) and 0 < aspect < 1e6):
            raise MillvibError(f"inner_aspect = {aspect}: must be a finite number > 0, < 1e6")
        b = math.sqrt(inner_area_mm2 / (math.pi * aspect))
        return cls(outer_width_mm=outer_width_mm, inner_axial_mm=aspect * b,
                   inner_circumferential_mm=b, label=label)


@dataclass(frozen=True, config=_CONFIG)
class Operation:
    """Operating point: roll speed n [r/min] (eq. 5), the initial contact deformations
    y0 (horizontal) and z0 (axial) of eq. (20) [mm], and the angle of the inner pit centre at
    t = 0, measured from 3 o'clock [deg]."""

    speed_rpm: Speed = 100.0
    preload_y0_mm: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)] = 0.0
    preload_z0_mm: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)] = 0.02
    inner_fault_start_deg: Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)] = 0.0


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
    formulation: Formulation = "paper"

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

    dt_s: Step | None = None
    duration_s: Duration | None = None
    settle_s: Settle | None = None
    steps_per_event: Annotated[int, Field(ge=1, le=10_000)] = 10
    steps_per_period: Annotated[int, Field(ge=4, le=100_000)] = 20
    min_window_s: Duration = 1.0
    min_window_revolutions: Annotated[float, Field(ge=0.0, le=1e6, allow_inf_nan=False)] = 2.0
    backend: Backend = "fast"
    max_steps: Annotated[int, Field(ge=1, le=MAX_STEPS_CEILING)] = DEFAULT_MAX_STEPS
    max_memory_mb: Annotated[float, Field(gt=0, le=MAX_MEMORY_MB_CEILING,
                                          allow_inf_nan=False)] = DEFAULT_MAX_MEMORY_MB
    #: the simulated accelerometer (:mod:`millvib.integrate.accelerometer`): output samples
    #: a second [Hz] and the band [Hz] in which the output is faithful (< sample_rate_hz/2)
    sample_rate_hz: SampleRate = 51200.0
    bandwidth_hz: Bandwidth = 20000.0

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
