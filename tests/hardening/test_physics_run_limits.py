"""Work and memory of a run are estimated before it starts and refused beyond the documented
(overridable) limits, with the estimate in the message; ``config check`` applies the same."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from millvib import Parameters, SolverSettings, simulate
from millvib.cli import main
from millvib.errors import MillvibError
from millvib.limits import BYTES_PER_SAMPLE, DEFAULT_MAX_MEMORY_MB, DEFAULT_MAX_STEPS
from millvib.simulate import check_run, plan_run


def _must_not_run(*args: object, **kwargs: object) -> None:
    raise AssertionError("the integration started")


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    capsys.readouterr()
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_tiny_step_is_refused_with_its_estimate(monkeypatch: pytest.MonkeyPatch) -> None:
    # Hand: 1.5 s (0.3 s settling + 1.2 s = two revolutions at 100 r/min) / 1e-12 s = 1.5e12
    # steps; 88 bytes a sample: 1.32e14 bytes = 120 TiB.
    from millvib.integrate import kernels

    monkeypatch.setattr(kernels, "integrate_one", _must_not_run)
    with pytest.raises(MillvibError) as info:
        simulate(Parameters(), SolverSettings(dt_s=1e-12))
    text = str(info.value)
    assert "1.5e+12 RK4 steps" in text and "120 TiB" in text
    assert f"max_steps = {DEFAULT_MAX_STEPS:.3g}" in text
    assert BYTES_PER_SAMPLE == 88


def test_long_duration_and_high_speed_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    # the run integrates to every internal sample of its accelerometer (4 an output sample)
    dt = plan_run(Parameters(), SolverSettings()).dt_s / 4
    line = _one_line(capsys, ["simulate", "--duration", "1e6"])
    assert f"{round(1e6 / dt):.3g} RK4 steps" in line and "TiB" in line
    # 1e5 r/min is inside the speed range, but its pit passages need 4.8e-8 s steps: with
    # event-aligned steps (fine only over a pit) 1.3 s takes 1.2e6 of them, 20 s too many.
    line = _one_line(capsys, ["simulate", "--speed", "1e5", "--duration", "20"])
    assert "RK4 steps" in line and "max_steps" in line


def test_memory_limit_counts_the_stored_series() -> None:
    plan = plan_run(Parameters(), SolverSettings())
    assert plan.integration is not None  # the run integrates to its accelerometer's samples
    need_mb = (plan.integration.n_steps + 1) * 88 / 2**20  # about 26 MiB for the default run
    assert check_run(Parameters(), SolverSettings(max_memory_mb=need_mb * 1.01)) == plan
    with pytest.raises(MillvibError, match=r"allowed: max_memory_mb = "):
        check_run(Parameters(), SolverSettings(max_memory_mb=need_mb * 0.99))
    assert DEFAULT_MAX_MEMORY_MB >= 1024


def test_limits_are_overridable_in_the_config(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "long.toml"
    # 500 s at the accelerometer's 4 x 51200 internal samples a second: 1.02e8 samples
    path.write_text("[run]\nduration_s = 500.0\n")
    line = _one_line(capsys, ["config", "check", str(path)])
    assert "RK4 steps" in line and "max_steps" in line
    path.write_text("[run]\nduration_s = 500.0\nmax_steps = 200000000\n"
                    "max_memory_mb = 16384\n")
    capsys.readouterr()
    assert main(["config", "check", str(path)]) == 0
    plan = check_run(Parameters(), SolverSettings(duration_s=500.0, max_steps=200_000_000,
                                                  max_memory_mb=16384))
    assert plan.n_steps == pytest.approx(500.0 / plan.dt_s, rel=1e-6)
    assert math.isfinite(plan.duration_s)
