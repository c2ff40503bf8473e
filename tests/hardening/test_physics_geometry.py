"""A bearing that cannot exist is refused as a whole, with the limit in the message."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pydantic import ValidationError

from millvib.cli import main
from millvib.parameters import BearingGeometry


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], body: str) -> str:
    path = tmp_path / "bearing.toml"
    path.write_text("[bearing]\n" + body + "\n")
    capsys.readouterr()
    code = main(["config", "check", str(path)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_rollers_must_fit_on_the_pitch_circle(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    # Hand: pi * 805 / 49.8 = 50.78, so 50 rollers of 49.8 mm fit side by side, 51 do not.
    assert math.floor(math.pi * 805.0 / 49.8) == 50
    assert BearingGeometry(rollers=50).rollers == 50
    with pytest.raises(ValidationError, match=r"allowed: <= 50"):
        BearingGeometry(rollers=51)
    line = _check(tmp_path, capsys, "rollers = 1000")
    assert "bearing.rollers = 1000" in line and "805 mm pitch circle" in line
    assert "allowed: <= 50" in line


def test_roller_must_fit_in_the_ring_section(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    # Hand: the section (do - di)/2 = (900 - 710)/2 = 95 mm.
    line = _check(tmp_path, capsys, "roller_diameter_mm = 400.0")
    assert "bearing.roller_diameter_mm = 400" in line and "allowed: < 95 mm" in line
    with pytest.raises(ValidationError, match="ring section"):
        BearingGeometry(roller_diameter_mm=95.0)
    assert BearingGeometry(roller_diameter_mm=60.0, rollers=40).roller_diameter_mm == 60.0


@pytest.mark.parametrize(("body", "key"), [
    ("outer_race_diameter_mm = 700.0", "outer_race_diameter_mm"),   # below the pitch 805
    ("outer_race_diameter_mm = 950.0", "outer_race_diameter_mm"),   # outside the ring 900
    ("pitch_diameter_mm = 850.0", "pitch_diameter_mm"),             # beyond the raceway 845
    ("pitch_diameter_mm = 700.0", "pitch_diameter_mm"),             # inside the bore 710
    ("bore_diameter_mm = 900.0", "bore_diameter_mm"),
])
def test_diameters_must_be_ordered(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   body: str, key: str) -> None:
    line = _check(tmp_path, capsys, body)
    assert f"bearing.{key} = " in line


def test_a_consistent_small_bearing_is_accepted() -> None:
    # A 6205-like bearing: bore 25 < pitch 39.04 < raceway 47 < outer 52; 9 * 7.94 < pi*39.04.
    b = BearingGeometry(outer_diameter_mm=52.0, bore_diameter_mm=25.0,
                        outer_race_diameter_mm=47.0, roller_length_mm=7.94, rollers=9,
                        roller_diameter_mm=7.94, pitch_diameter_mm=39.04)
    assert b.pitch_mm == 39.04
