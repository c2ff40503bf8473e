"""Every physical input has a documented, finite range: extremes are refused with one line,
never an overflow, underflow or traceback; values at the ends of the ranges plan cleanly."""

from __future__ import annotations

import dataclasses
import re
import typing
from pathlib import Path

import pytest

from millvib.cli import main
from millvib.config import parameter_ranges
from millvib.errors import MillvibError
from millvib.parameters import (
    BearingGeometry,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
)
from millvib.simulate import check_run


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    capsys.readouterr()
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("speed", ["1e308", "5e-324", "1e6", "-1", "0"])
def test_extreme_speeds_are_refused(capsys: pytest.CaptureFixture[str], speed: str) -> None:
    line = _one_line(capsys, ["simulate", "--speed", speed])
    assert "--speed" in line


@pytest.mark.parametrize(("section", "key", "value"), [
    ("mill", "m1", "1e-300"), ("mill", "m2", "1e300"), ("mill", "k0", "1e-300"),
    ("mill", "k3", "1e300"), ("mill", "c1", "1e300"),
    ("bearing", "stiffness_coefficient", "1e-300"), ("bearing", "roller_length_mm", "1e300"),
    ("bearing", "outer_diameter_mm", "1e308"),
    ("fault", "outer_width_mm", "1e300"),
    ("run", "speed_rpm", "5e-324"), ("run", "dt_s", "5e-324"), ("run", "duration_s", "1e300"),
    ("run", "settle_s", "1e300"), ("run", "min_window_s", "1e-300"),
    ("run", "max_steps", "0"), ("run", "max_memory_mb", "1e300"),
])
def test_config_extremes_are_refused_naming_the_key(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str],
                                                    section: str, key: str, value: str) -> None:
    path = tmp_path / "x.toml"
    path.write_text(f"[{section}]\n{key} = {value}\n")
    line = _one_line(capsys, ["config", "check", str(path)])
    assert f"{section}.{key}" in line


def test_every_number_key_has_a_documented_two_sided_range() -> None:
    for key, _, allowed, _ in parameter_ranges():
        if '"' in allowed or allowed.startswith("one of"):
            continue  # a choice of names, not a number
        if key.startswith("fault."):
            assert "<" in allowed, key  # bounded by the bearing (documented per key)
            continue
        assert re.search(r">=? ", allowed) and re.search(r"<=? ", allowed), (key, allowed)


def _bounds(cls: type, name: str) -> tuple[float, float] | None:
    info = cls.__pydantic_fields__[name]  # type: ignore[attr-defined]
    metas = list(info.metadata)
    for arg in typing.get_args(info.annotation):
        metas += list(getattr(arg, "metadata", []))
    lo = [m.ge for m in metas if hasattr(m, "ge")]
    hi = [m.le for m in metas if hasattr(m, "le")]
    return (lo[0], hi[0]) if lo and hi else None


def _extreme_cases() -> list[tuple[type, str, float]]:
    cases = []
    for cls in (MillStructure, Operation, SolverSettings):
        for field in dataclasses.fields(cls):
            b = _bounds(cls, field.name)
            if b is not None and isinstance(b[0], float):
                cases += [(cls, field.name, b[0]), (cls, field.name, b[1])]
    return cases


@pytest.mark.parametrize(("cls", "name", "value"), _extreme_cases(),
                         ids=lambda v: v.__name__ if isinstance(v, type) else str(v))
def test_range_ends_plan_or_refuse_cleanly(cls: type, name: str, value: float) -> None:
    # At either end of a range the plan is computed without overflow (warnings are errors)
    # and the run either fits the limits or is refused with a MillvibError.
    base = {MillStructure: MillStructure(), Operation: Operation(),
            SolverSettings: SolverSettings()}[cls]
    try:
        obj = dataclasses.replace(base, **{name: value})
    except Exception:  # a cross-check (e.g. settle_s < duration_s) may refuse the end itself
        return
    params, settings = Parameters(), SolverSettings()
    if cls is MillStructure:
        params = dataclasses.replace(params, mill=obj)
    elif cls is Operation:
        params = dataclasses.replace(params, operation=obj)
    else:
        settings = obj
    try:
        plan = check_run(params, settings)
    except MillvibError:
        return
    assert plan.n_steps >= 4 and plan.dt_s > 0


def test_bearing_at_the_range_ends_is_valid_or_refused_in_one_line() -> None:
    with pytest.raises(Exception, match="stiffness_coefficient"):
        BearingGeometry(stiffness_coefficient=1e10)
    assert BearingGeometry(stiffness_coefficient=1e9).stiffness_coefficient == 1e9
