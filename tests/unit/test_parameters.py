"""Parameter objects: defaults of Tables 1-3, presets, validation, immutability."""

from __future__ import annotations

import dataclasses
import math

import pytest
from pydantic import ValidationError

from millvib.errors import MillvibError
from millvib.parameters import (
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
)

K_OF_LEVEL = (1, 2, 4, 6, 8, 10)  # Table 3: S = 8.75 pi k^2


def test_table1_defaults():
    m = MillStructure()
    assert (m.m1, m.m2, m.m3) == (7.59e4, 1.596e4, 6.34e3)
    assert (m.k0, m.k1, m.k2, m.k3) == (2.566e10, 3.241e10, 5.948e10, 1.184e11)
    assert (m.c1, m.c2, m.c3) == (3e6, 5e5, 3e5)


def test_table2_defaults():
    b = BearingGeometry()
    assert (b.outer_diameter_mm, b.bore_diameter_mm, b.outer_race_diameter_mm) == (
        900.0, 710.0, 845.0)
    assert (b.roller_diameter_mm, b.roller_length_mm, b.rollers) == (49.8, 53.64, 42)
    assert b.contact_angle_deg == pytest.approx(13 + 8 / 60 + 21 / 3600, rel=1e-15)
    assert b.pitch_mm == 805.0  # (900 + 710) / 2
    assert b.outer_race_radius_mm == 422.5
    assert b.alpha_rad == pytest.approx(math.radians(b.contact_angle_deg), rel=1e-15)
    assert BearingGeometry(pitch_diameter_mm=800.0).pitch_mm == 800.0


def test_operation_defaults_of_the_model_spec():
    op = Operation()
    assert (op.speed_rpm, op.preload_y0_mm, op.preload_z0_mm, op.inner_fault_start_deg) == (
        100.0, 0.0, 0.02, 0.0)
    assert BearingGeometry().rows == 8


@pytest.mark.parametrize("level", range(1, 7))
def test_compound_presets_table3(level):
    f = CompoundFault.preset(f"de{level}")
    k = K_OF_LEVEL[level - 1]
    assert f.outer_width_mm == float(level)
    assert f.inner_area_mm2 == pytest.approx(8.75 * math.pi * k**2, rel=1e-12)
    assert (f.inner_axial_mm, f.inner_circumferential_mm) == (2.5 * k, 3.5 * k)
    assert f.label == f"de{level}"
    assert f.has_inner and f.has_outer
    # Every level fits the Table 2 roller (2a < Le).
    Parameters(fault=f)


@pytest.mark.parametrize("level", range(1, 7))
def test_inner_series_presets(level):
    f = CompoundFault.preset(f"in{level}")
    k = K_OF_LEVEL[level - 1]
    assert f.outer_width_mm == 2.0
    assert f.inner_area_mm2 == pytest.approx(8.75 * math.pi * k**2, rel=1e-12)
    assert f.label == f"in{level}"


def test_table3_areas_quoted_in_the_paper():
    areas = [CompoundFault.preset(f"de{i}").inner_area_mm2 / math.pi for i in range(1, 7)]
    assert areas == pytest.approx([8.75, 35, 140, 315, 560, 875], rel=1e-12)


def test_healthy_preset_and_case_insensitive_names():
    h = CompoundFault.preset("healthy")
    assert not h.has_inner and not h.has_outer
    assert CompoundFault.preset(" DE3 ") == CompoundFault.preset("de3")


def test_unknown_preset_is_refused():
    with pytest.raises(MillvibError, match="de9"):
        CompoundFault.preset("de9")


def test_default_fault_is_de1():
    assert CompoundFault() == CompoundFault.preset("de1")
    assert Parameters().fault == CompoundFault.preset("de1")


def test_fault_from_area():
    f = CompoundFault.from_area(2.0, 140 * math.pi)
    assert f.inner_area_mm2 == pytest.approx(140 * math.pi, rel=1e-12)
    assert f.inner_axial_mm / f.inner_circumferential_mm == pytest.approx(2.5 / 3.5,
                                                                          rel=1e-12)
    assert f.inner_axial_mm == pytest.approx(10.0, rel=1e-12)  # k = 4
    with pytest.raises(MillvibError, match="inner_area_mm2"):
        CompoundFault.from_area(2.0, -1.0)
    with pytest.raises(MillvibError, match="inner_aspect"):
        CompoundFault.from_area(2.0, 10.0, aspect=0.0)


def test_parameters_are_frozen_and_replace_validates():
    m = MillStructure()
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.m1 = 1.0  # type: ignore[misc]
    with pytest.raises(ValidationError, match="m1"):
        dataclasses.replace(m, m1=-1.0)


def test_with_speed_and_with_fault():
    p = Parameters().with_speed(1225.0)
    assert p.operation.speed_rpm == 1225.0
    assert Parameters().operation.speed_rpm == 100.0
    assert p.with_fault(CompoundFault.preset("de4")).fault.label == "de4"


@pytest.mark.parametrize(
    ("build", "key"),
    [
        (lambda: MillStructure(m1=-7.59e4), "m1"),
        (lambda: MillStructure(k3=0.0), "k3"),
        (lambda: MillStructure(c2=-1.0), "c2"),
        (lambda: MillStructure(m2=math.inf), "m2"),
        (lambda: BearingGeometry(rollers=2), "rollers"),
        (lambda: BearingGeometry(rollers=42.5), "rollers"),
        (lambda: BearingGeometry(rollers="42"), "rollers"),
        (lambda: BearingGeometry(rollers=True), "rollers"),
        (lambda: BearingGeometry(contact_angle_deg=45.0), "contact_angle_deg"),
        (lambda: BearingGeometry(contact_angle_deg=-1.0), "contact_angle_deg"),
        (lambda: BearingGeometry(bore_diameter_mm=900.0), "bore_diameter_mm"),
        (lambda: BearingGeometry(roller_diameter_mm=430.0), "roller_diameter_mm"),
        (lambda: BearingGeometry(extra=1.0), "extra"),
        (lambda: CompoundFault(outer_width_mm=-1.0), "outer_width_mm"),
        (lambda: Operation(speed_rpm=0.0), "speed_rpm"),
        (lambda: Operation(preload_z0_mm=2.0), "preload_z0_mm"),
        (lambda: Parameters(fault=CompoundFault(inner_axial_mm=26.83)), "inner_axial_mm"),
        (lambda: Parameters(fault=CompoundFault(outer_width_mm=49.8)), "outer_width_mm"),
        (lambda: Parameters(formulation="other"), "formulation"),
        (lambda: SolverSettings(dt_s=0.0), "dt_s"),
        (lambda: SolverSettings(duration_s=0.1, settle_s=0.1), "settle_s"),
        (lambda: SolverSettings(backend="gpu"), "backend"),
    ],
)
def test_invalid_parameters_are_refused_naming_the_field(build, key):
    with pytest.raises(ValidationError) as info:
        build()
    assert key in str(info.value)


def test_inner_pit_as_long_as_the_roller_is_allowed():
    le = BearingGeometry().roller_length_mm
    p = Parameters(fault=CompoundFault(inner_axial_mm=le / 2))
    assert 2 * p.fault.inner_axial_mm == le


def test_integer_values_are_accepted_for_float_fields():
    assert MillStructure(m1=75900).m1 == 75900.0
