"""Config errors name the key the user wrote, and no document, however deeply nested, ends in
a traceback."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from millvib.cli import main
from millvib.config import MAX_DEPTH


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> str:
    path = tmp_path / "c.toml"
    path.write_text(text)
    capsys.readouterr()
    code = main(["config", "check", str(path)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "Traceback" not in err and "RecursionError" not in err
    return lines[0]


def test_inner_area_too_large_names_the_area(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    line = _check(tmp_path, capsys, "[fault]\ninner_area_mm2 = 1e9\n")
    assert line.startswith("error: fault.inner_area_mm2 = 1e+09")
    assert "inner_axial_mm" not in line
    # Hand: a <= Le/2 = 26.82 mm, b = a / (2.5/3.5) = 37.548 mm, S = pi*a*b = 3163.7 mm^2.
    s_max = math.pi * 26.82 * 26.82 * 3.5 / 2.5
    assert f"allowed: <= {s_max:.6g} mm^2" in line
    line = _check(tmp_path, capsys, "[fault]\ninner_area_mm2 = 5000.0\n")
    assert "fault.inner_area_mm2 = 5000" in line


def test_preset_that_does_not_fit_names_the_preset(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    # de6: a = 25 mm, so 2a = 50 mm is longer than a 20 mm roller.
    line = _check(tmp_path, capsys,
                  '[bearing]\nroller_length_mm = 20.0\n[fault]\nseverity = "de6"\n')
    assert "fault.severity = 'de6'" in line and "roller_length_mm = 20" in line


def test_cross_checks_name_section_and_key(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    line = _check(tmp_path, capsys, "[run]\nduration_s = 0.1\nsettle_s = 0.2\n")
    assert "run.settle_s = 0.2" in line
    line = _check(tmp_path, capsys, "[bearing]\nrollers = 1000\n")
    assert "bearing.rollers = 1000" in line


@pytest.mark.parametrize("kind", ["arrays", "inline tables", "dotted table"])
def test_toml_nested_50000_deep_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            kind: str) -> None:
    n = 50_000
    text = {
        "arrays": "[run]\nspeed_rpm = " + "[" * n + "]" * n + "\n",
        "inline tables": "x = " + "{a = " * n + "1" + "}" * n + "\n",
        "dotted table": "[" + ".".join(["a"] * n) + "]\n",
    }[kind]
    line = _check(tmp_path, capsys, text)
    assert "c.toml" in line and ("nested" in line or "unknown section" in line)


def test_moderate_nesting_is_refused_by_depth(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    depth = MAX_DEPTH + 4
    line = _check(tmp_path, capsys, "[run]\nspeed_rpm = " + "[" * depth + "]" * depth + "\n")
    assert f"deeper than {MAX_DEPTH}" in line
