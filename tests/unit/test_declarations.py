"""Each parameter declared once: every field carries its meaning, unit and bounds, and the
config, the ranges table, the sweep axes, identify's and the calibration's ranges and the
one set-by-key method all refuse a value just outside a field's declared bound, naming the
key. The one fault-text reader accepts each documented form and refuses bad text in one line
naming the key."""

from __future__ import annotations

import math
import pickle
import re

import pytest

from millvib.config import parameter_ranges, parse_config
from millvib.errors import ConfigError, MillvibError
from millvib.identify.space import KEYS as IDENTIFY_KEYS
from millvib.identify.space import default_range, make_space, physical_range
from millvib.parameters import (
    PRESETS,
    CompoundFault,
    FaultTextError,
    Parameters,
    declarations,
    declared,
    parse_fault_text,
)
from millvib.reproduce.calib_space import Unknown, default_unknowns
from millvib.sweep.spec import AXES, Axis, SweepValueError


def test_every_field_declares_meaning_unit_and_bounds() -> None:
    table = declarations()
    assert len(table) >= 39  # every section's fields
    for key, d in table.items():
        assert d.description.strip(), key
        assert "\n" not in d.description, key
        if d.kind == "text":
            assert d.choices or key == "fault.label", key  # a choice lists what it allows
            continue
        assert d.unit, key  # "1" for a count or a ratio
        assert d.lo is not None and d.hi is not None, key
        assert d.lo < d.hi, key


def _outside(key: str) -> float:
    """A value just above the declared upper bound of ``key``."""
    d = declared(key)
    assert d.hi is not None
    return d.hi if d.hi_open else math.nextafter(d.hi, math.inf)


def _inside(key: str) -> float:
    d = declared(key)
    assert d.hi is not None
    return math.nextafter(d.hi, -math.inf) if d.hi_open else d.hi


def _table_bounds(allowed: str) -> dict[str, float]:
    """The bounds the ranges table prints, e.g. {'>=': 0.0, '<': 45.0}."""
    return {op: float(v) for op, v in re.findall(r"(>=|<=|>|<) ([-+0-9.e]+)(?=,|$| )", allowed)}


# Keys whose upper bound no cross-check reaches first (a bearing diameter at its bound fails
# the ordering of the diameters, many rollers do not fit the pitch circle).
FREE_KEYS = ("mill.m1", "mill.k0", "mill.c3", "bearing.contact_angle_deg", "bearing.rows",
             "bearing.stiffness_coefficient", "run.speed_rpm", "run.preload_y0_mm",
             "run.preload_z0_mm", "run.inner_fault_start_deg", "run.steps_per_event",
             "run.min_window_revolutions", "run.max_memory_mb")


@pytest.mark.parametrize("key", FREE_KEYS)
def test_config_and_ranges_table_follow_the_declared_bound(key: str) -> None:
    section, name = key.split(".")
    row = next(r for r in parameter_ranges() if r[0] == key)
    printed = _table_bounds(row[2])
    d = declared(key)
    assert printed.get("<" if d.hi_open else "<=") == d.hi  # the table prints the bound
    integer = d.kind == "integer"
    inside, outside = _inside(key), _outside(key)
    if integer:
        inside, outside = math.floor(inside), math.floor(outside) + 1
    parse_config({section: {name: inside}})  # accepted
    with pytest.raises(ConfigError) as info:
        parse_config({section: {name: outside}})
    message = str(info.value)
    assert message.startswith(f"{key} = ") and "\n" not in message


@pytest.mark.parametrize("name", [n for n in AXES if n != "severity"])
def test_sweep_axes_refuse_a_value_outside_the_declaration(name: str) -> None:
    d = declared(name)
    assert AXES[name].units == d.unit and AXES[name].integer == (d.kind == "integer")
    lo = d.lo
    assert lo is not None
    below = math.nextafter(lo, -math.inf) if not d.lo_open else lo
    value: float | int = int(math.ceil(below) - 1) if d.kind == "integer" else below
    with pytest.raises(SweepValueError) as info:
        Axis(name, (value,))
    assert info.value.key == name and str(info.value).startswith(f"{name} value ")
    Axis(name, (int(lo) if d.kind == "integer" else (_inside(name)),))  # within: accepted


@pytest.mark.parametrize("key", [k for k in IDENTIFY_KEYS if k in
                                 ("preload_z0_mm", "preload_y0_mm", "contact_angle_deg")])
def test_identify_ranges_come_from_the_declaration(key: str) -> None:
    p = Parameters()
    d = declared(key)
    lo, hi, hi_open = physical_range(key, p)
    assert (lo, hi, hi_open) == (d.lo, d.hi, d.hi_open)
    with pytest.raises(MillvibError, match=rf"^bounds {key}="):
        make_space(p, [key], {key: (lo, _outside(key))})
    space = make_space(p, [key], {key: (lo, _inside(key))})
    assert space.hi == (_inside(key),)


def test_identify_outer_width_is_the_declared_field_narrowed_by_the_roller() -> None:
    p = Parameters()
    lo, hi, hi_open = physical_range("outer_width_mm", p)
    assert lo == declared("fault.outer_width_mm").lo
    assert hi == p.bearing.roller_diameter_mm and hi_open


def test_identify_default_ranges_lie_within_the_physical_ranges() -> None:
    for p in (Parameters(), Parameters().with_values({"contact_angle_deg": 44.0,
                                                      "preload_z0_mm": 0.9})):
        for key in IDENTIFY_KEYS:
            lo, hi = default_range(key, p)
            plo, phi, hi_open = physical_range(key, p)
            assert plo <= lo < hi and (hi < phi if hi_open else hi <= phi), key


def test_calibration_ranges_are_checked_against_the_declaration() -> None:
    for unknown in default_unknowns(Parameters(), rows=True):
        if unknown.key in ("preload_z0_mm", "preload_y0_mm", "rows"):
            d = declared(unknown.key)
            assert d.admits(unknown.lo) and d.admits(unknown.hi)
    with pytest.raises(MillvibError) as info:
        Unknown("preload_z0_mm", 0.002, _outside("preload_z0_mm"), log=True)
    assert info.value.key == "preload_z0_mm" and "operation.preload_z0_mm" in str(info.value)
    with pytest.raises(MillvibError, match=r"bearing\.rows"):
        Unknown("rows", 0, 16, integer=True)


def test_with_values_sets_by_key_and_names_the_key() -> None:
    p = Parameters().with_values({"bearing.contact_angle_deg": 12.0, "preload_z0_mm": 0.03,
                                  "rollers": 40.0, "run.speed_rpm": 250,
                                  "formulation": "consistent"})
    assert p.bearing.contact_angle_deg == 12.0 and p.operation.preload_z0_mm == 0.03
    assert p.bearing.rollers == 40 and isinstance(p.bearing.rollers, int)
    assert p.operation.speed_rpm == 250.0 and p.formulation == "consistent"
    assert p.mill == Parameters().mill and p.fault == Parameters().fault
    with pytest.raises(MillvibError) as info:
        Parameters().with_values({"bearing.contact_angle_deg": 45.0})
    assert info.value.key == "bearing.contact_angle_deg"
    assert str(info.value) == "contact_angle_deg = 45.0: input should be less than 45"
    with pytest.raises(MillvibError) as info:  # a cross-check names the key given
        Parameters().with_values({"inner_axial_mm": 30.0})
    assert info.value.key == "inner_axial_mm"
    with pytest.raises(MillvibError) as info:
        Parameters().with_values({"bearing.nope": 1.0})
    assert info.value.key == "bearing.nope" and "unknown parameter" in str(info.value)
    with pytest.raises(MillvibError, match="not a parameter of the problem"):
        Parameters().with_values({"dt_s": 1e-5})


@pytest.mark.parametrize(("text", "sizes", "label"), [
    ("de3", (3.0, 10.0, 14.0), "de3"),
    (" IN2 ", (2.0, 5.0, 7.0), "in2"),
    ("healthy", (0.0, 0.0, 0.0), "healthy"),
    ("2/2.5/3.5", (2.0, 2.5, 3.5), "2/2.5/3.5"),
    ("1e0/ 5 /7.0", (1.0, 5.0, 7.0), "1/5/7"),
    ("0/0/0", (0.0, 0.0, 0.0), "0/0/0"),
])
def test_fault_text_forms(text: str, sizes: tuple[float, float, float], label: str) -> None:
    f = parse_fault_text(text)
    assert (f.outer_width_mm, f.inner_axial_mm, f.inner_circumferential_mm) == sizes
    assert f.label == label


def test_every_preset_reads_as_its_preset() -> None:
    for name in PRESETS:
        assert parse_fault_text(name) == CompoundFault.preset(name)


@pytest.mark.parametrize(("text", "why"), [
    ("de7", "unknown severity"),
    ("", "unknown severity"),
    ("2/2.5", "must give three sizes OUTER/A/B"),
    ("2/2.5/3.5/1", "must give three sizes OUTER/A/B"),
    ("2/x/3.5", "sizes must be numbers"),
    ("2/inf/3.5", "sizes must be numbers"),
    ("2/-1/3.5", "inner_axial_mm = -1.0: input should be greater than or equal to 0"),
])
def test_bad_fault_text_is_refused_naming_the_key(text: str, why: str) -> None:
    with pytest.raises(FaultTextError) as info:
        parse_fault_text(text, "fault.severity")
    exc = info.value
    assert exc.key == "fault.severity" and isinstance(exc, MillvibError)
    message = str(exc)
    assert message.startswith(f"fault.severity = {text!r}: {why}") and "\n" not in message
    again = pickle.loads(pickle.dumps(exc))  # raised in sweep workers too
    assert str(again) == message and again.key == "fault.severity"


def test_fault_text_names_the_item_of_a_list() -> None:
    with pytest.raises(FaultTextError) as info:
        parse_fault_text("2/q/1", "--severities", shown="de1,2/q/1", name_item=True,
                         allowed="the forms")
    assert str(info.value) == "--severities = 'de1,2/q/1': 'q' is not a number; allowed: the forms"


def test_config_errors_carry_the_key() -> None:
    with pytest.raises(ConfigError) as info:
        parse_config({"bearing": {"contact_angle_deg": 45.0}})
    assert info.value.key == "bearing.contact_angle_deg"
    with pytest.raises(ConfigError) as info:
        parse_config({"fault": {"severity": "de9"}})
    assert info.value.key == "fault.severity"
    assert str(info.value).startswith("fault.severity = 'de9': unknown preset")
