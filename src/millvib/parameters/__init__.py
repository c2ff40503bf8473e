"""Immutable, validated model parameters.

Every parameter object is a frozen (pydantic) dataclass: construction validates, so an object
that exists is a valid one, and :func:`dataclasses.replace` builds validated variants.
Units follow one rule: SI unless the field name says otherwise (``_mm``, ``_deg``, ``_rpm``).
The defaults are the paper's mill (Table 1), bearing (Table 2) and severity de1 (Table 3).

Modules: ``fields`` (the bounded number types and a field's declaration of meaning and
unit), ``fault_text`` (the presets and the error of a fault given as text), ``sections`` (the
sections and :class:`Parameters`), ``solver`` (:class:`SolverSettings`) and ``declared``
(every parameter's declaration read from its field).
"""

from millvib.parameters.declared import (
    Declared,
    declarations,
    declared,
    register,
)
from millvib.parameters.fault_text import (
    AREA_KEYS,
    ASPECT_LIMIT,
    FAULT_FORMS,
    INNER_AXIAL_PER_K_MM,
    INNER_CIRCUMFERENTIAL_PER_K_MM,
    INNER_SERIES,
    PRESETS,
    SEVERITIES,
    SEVERITY_K,
    FaultTextError,
    describe_fault,
    preset_sizes,
)
from millvib.parameters.fields import (
    BAND_MARGIN,
    PAPER_CONTACT_ANGLE_DEG,
    Backend,
    Bandwidth,
    ContactConstant,
    Damping,
    Diameter,
    Duration,
    Formulation,
    Mass,
    NonNegative,
    PitSize,
    Positive,
    RollerSize,
    SampleRate,
    Settle,
    Speed,
    Step,
    Stiffness,
)
from millvib.parameters.sections import (
    PARAMETER_SECTIONS,
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    max_rollers,
    parse_fault_text,
    require_params,
)
from millvib.parameters.solver import (
    SolverSettings,
)

__all__ = [
    "AREA_KEYS", "ASPECT_LIMIT", "BAND_MARGIN", "FAULT_FORMS", "INNER_AXIAL_PER_K_MM",
    "INNER_CIRCUMFERENTIAL_PER_K_MM", "INNER_SERIES", "PAPER_CONTACT_ANGLE_DEG",
    "PARAMETER_SECTIONS", "PRESETS", "SEVERITIES", "SEVERITY_K", "Backend", "Bandwidth",
    "BearingGeometry", "CompoundFault", "ContactConstant", "Damping", "Declared", "Diameter",
    "Duration", "FaultTextError", "Formulation", "Mass", "MillStructure", "NonNegative",
    "Operation", "Parameters", "PitSize", "Positive", "RollerSize", "SampleRate", "Settle",
    "SolverSettings", "Speed", "Step", "Stiffness", "declarations", "declared",
    "describe_fault", "max_rollers", "parse_fault_text", "preset_sizes", "register",
    "require_params",
]
