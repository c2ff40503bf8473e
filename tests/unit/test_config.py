"""TOML configuration: template round trip, accepted forms, refused inputs."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import pytest

from millvib.config import config_template, load_config, parse_config
from millvib.errors import ConfigError, MillvibError
from millvib.parameters import (
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
)


def _write(tmp_path: Path, text: str, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_template_parses_back_to_the_defaults(tmp_path):
    params, settings = load_config(_write(tmp_path, config_template()))
    assert params == Parameters()
    assert settings == SolverSettings()


def test_template_lists_every_field_of_every_section():
    text = config_template()
    sections: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        m = re.match(r"^\[(\w+)\]$", line)
        if m:
            current = m.group(1)
            sections[current] = []
            continue
        m = re.match(r"^#? ?(\w+) = ", line)
        if m and current is not None:
            sections[current].append(m.group(1))
    assert list(sections) == ["mill", "bearing", "fault", "run"]
    fields = {
        "mill": [f.name for f in dataclasses.fields(MillStructure)],
        "bearing": [f.name for f in dataclasses.fields(BearingGeometry)],
        "fault": ["severity"] + [f.name for f in dataclasses.fields(CompoundFault)
                                 if f.name != "label"],
        "run": [f.name for f in dataclasses.fields(Operation)] + ["formulation"]
        + [f.name for f in dataclasses.fields(SolverSettings)],
    }
    for section, names in fields.items():
        missing = set(names) - set(sections[section])
        assert not missing, (section, missing)


def test_template_is_valid_toml_with_commented_optional_keys():
    data = tomllib.loads(config_template())
    assert data["fault"] == {"severity": "de1"}
    assert "pitch_diameter_mm" not in data["bearing"]  # commented: (do + di)/2
    assert "dt_s" not in data["run"]


def test_empty_config_is_the_defaults(tmp_path):
    assert load_config(_write(tmp_path, "")) == (Parameters(), SolverSettings())


def test_config_values_reach_the_parameters(tmp_path):
    path = _write(tmp_path, """
[mill]
m1 = 80000  # an integer for a float key
[bearing]
rollers = 40
contact_angle_deg = 12.0
[fault]
severity = "de3"
outer_width_mm = 2.5
[run]
speed_rpm = 1225.0
formulation = "consistent"
dt_s = 1e-5
duration_s = 0.5
settle_s = 0.2
backend = "fast"
""")
    params, settings = load_config(path)
    assert params.mill.m1 == 80000.0
    assert params.bearing.rollers == 40
    assert params.bearing.contact_angle_deg == 12.0
    de3 = CompoundFault.preset("de3")
    assert params.fault.outer_width_mm == 2.5
    assert params.fault.inner_axial_mm == de3.inner_axial_mm
    assert params.fault.inner_circumferential_mm == de3.inner_circumferential_mm
    assert params.fault.label == "outer 2.5 mm + inner 10x14 mm"  # no longer de3
    assert params.operation.speed_rpm == 1225.0
    assert params.formulation == "consistent"
    assert (settings.dt_s, settings.duration_s, settings.settle_s, settings.backend) == (
        1e-5, 0.5, 0.2, "fast")


def test_fault_from_area_in_config():
    params, _ = parse_config({"fault": {"outer_width_mm": 3.0, "inner_area_mm2": 140 * math.pi}})
    assert params.fault.outer_width_mm == 3.0
    assert params.fault.inner_area_mm2 == pytest.approx(140 * math.pi, rel=1e-12)
    assert params.fault.inner_axial_mm == pytest.approx(10.0, rel=1e-12)


def test_inner_pit_as_long_as_the_roller_is_allowed():
    params, _ = parse_config({"bearing": {"roller_length_mm": 50.0},
                              "fault": {"inner_axial_mm": 25.0}})
    assert 2 * params.fault.inner_axial_mm == params.bearing.roller_length_mm


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[mill]\nm1 = -7.59e4\n", "mill.m1"),
        ("[bearing]\nrollers = 2\n", "bearing.rollers"),
        ("[bearing]\nrollers = 42.5\n", "bearing.rollers"),
        ('[bearing]\nrollers = "42"\n', "bearing.rollers"),
        ("[bearing]\ncontact_angle_deg = 45.0\n", "bearing.contact_angle_deg"),
        ("[bearing]\ncontact_angle_deg = -1.0\n", "bearing.contact_angle_deg"),
        ("[fault]\ninner_axial_mm = 26.83\n", "fault.inner_axial_mm"),
        ("[bearing]\nroller_length_mm = 10.0\n[fault]\ninner_axial_mm = 6.0\n",
         "fault.inner_axial_mm"),
        ("[bearing]\nrollerz = 42\n", "bearing.rollerz"),
        ("[fault]\nwidth = 1.0\n", "fault.width"),
        ("[run]\nspeed = 100.0\n", "run.speed"),
        ("[solver]\ndt_s = 1e-5\n", "[solver]"),
        ('[fault]\nseverity = "de9"\n', "fault.severity"),
        ("[fault]\nseverity = 3\n", "fault.severity"),
        ('[run]\nformulation = "exact"\n', "run.formulation"),
        ("[run]\nspeed_rpm = -5.0\n", "run.speed_rpm"),
        ("[run]\nduration_s = 0.1\nsettle_s = 0.2\n", "settle_s"),
        ("[fault]\ninner_area_mm2 = 10.0\ninner_axial_mm = 1.0\n", "fault.inner_area_mm2"),
        ("[fault]\ninner_aspect = 0.5\n", "fault.inner_aspect"),
        ("mill = 3\n", "mill"),
    ],
)
def test_refused_config_names_the_key(tmp_path, text, key):
    with pytest.raises(ConfigError) as info:
        load_config(_write(tmp_path, text))
    message = str(info.value)
    assert key in message
    assert "\n" not in message


def test_malformed_toml_is_refused(tmp_path):
    path = _write(tmp_path, "[bearing\nrollers = 3\n", name="broken.toml")
    with pytest.raises(ConfigError, match="malformed TOML") as info:
        load_config(path)
    assert "broken.toml" in str(info.value)


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="does not exist") as info:
        load_config(tmp_path / "nope.toml")
    assert "nope.toml" in str(info.value)


def test_a_folder_is_not_a_config_file(tmp_path):
    with pytest.raises(ConfigError, match="not a file"):
        load_config(tmp_path)


def test_config_error_is_a_millvib_error():
    assert issubclass(ConfigError, MillvibError)
    assert issubclass(MillvibError, ValueError)
