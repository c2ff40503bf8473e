"""A fault's label describes the fault it is on: a preset's name only for that preset's
sizes, otherwise the sizes; every user of the label (summary, sweep coordinates, CLI) sees it."""

from __future__ import annotations

import dataclasses
import json

import pytest

from millvib import CompoundFault, Parameters
from millvib.cli import main
from millvib.config import parse_config
from millvib.parameters import PRESETS
from millvib.sweep import fault_label, parse_severities


def test_api_built_faults_carry_their_own_label() -> None:
    # Table 3 level 4: outer 4 mm, k = 6, a = 2.5*6 = 15 mm, b = 3.5*6 = 21 mm.
    assert CompoundFault(outer_width_mm=4, inner_axial_mm=15,
                         inner_circumferential_mm=21).label == "de4"
    assert CompoundFault(outer_width_mm=4, inner_axial_mm=15,
                         inner_circumferential_mm=20).label == "outer 4 mm + inner 15x20 mm"
    assert CompoundFault(outer_width_mm=1.5, inner_axial_mm=0,
                         inner_circumferential_mm=3.5).label == "outer 1.5 mm"
    assert CompoundFault(outer_width_mm=0, inner_axial_mm=3,
                         inner_circumferential_mm=4).label == "inner 3x4 mm"
    assert CompoundFault().label == "de1"  # the defaults are de1's sizes


def test_replace_of_a_preset_does_not_keep_its_name() -> None:
    de3 = CompoundFault.preset("de3")
    changed = dataclasses.replace(de3, outer_width_mm=2.5)
    assert changed.label == "outer 2.5 mm + inner 10x14 mm"
    assert dataclasses.replace(changed, outer_width_mm=3.0).label == "de3"
    assert dataclasses.replace(de3, label="de5").label != "de5"  # a name that is not its own
    assert dataclasses.replace(de3, label="my pit").label == "my pit"  # the caller's own name


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_is_named_for_itself(name: str) -> None:
    assert CompoundFault.preset(name).label == name


def test_config_and_cli_overrides_are_described(capsys: pytest.CaptureFixture[str]) -> None:
    params, _ = parse_config({"fault": {"severity": "de2", "inner_axial_mm": 4.0}})
    assert params.fault.label == "outer 2 mm + inner 4x7 mm"
    capsys.readouterr()
    code = main(["simulate", "--severity", "de1", "--outer-width", "1.5", "--duration", "0.35",
                 "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["severity"] == "outer 1.5 mm + inner 2.5x3.5 mm"


def test_sweep_coordinates_use_the_label() -> None:
    faults = parse_severities("de1:de3")
    assert [fault_label(f) for f in faults] == ["de1", "de2", "de3"]
    custom = dataclasses.replace(CompoundFault.preset("de1"), outer_width_mm=1.2)
    assert fault_label(custom) == "outer 1.2 mm + inner 2.5x3.5 mm"
    assert Parameters(fault=custom).fault.label == fault_label(custom)
