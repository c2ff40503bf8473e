"""Defined behaviour at the physical limits of the model and the numerical guards."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from millvib import CompoundFault, Parameters, SolverSettings, simulate
from millvib.bearing import faults
from millvib.cli import main
from millvib.errors import IntegrationError, MillvibError, NoMotionWarning
from millvib.integrate import rk4
from millvib.parameters import BearingGeometry, Operation
from millvib.simulate import ResolutionWarning, plan_run

SHORT = SolverSettings(duration_s=0.04, settle_s=0.01, backend="reference")


def test_inner_pit_as_long_as_roller_removes_the_whole_contact_line() -> None:
    le = BearingGeometry().roller_length_mm
    # Pit centre in the load zone (3*pi/2), roller on the centre: y = 2a = Le.
    length = faults.effective_contact_length(
        np.array([1.5 * np.pi]), np.array([1.5 * np.pi]), le, le / 2, 3.5, 845.0)
    assert length[0] == 0.0
    params = Parameters(fault=CompoundFault(outer_width_mm=1.0, inner_axial_mm=le / 2,
                                            inner_circumferential_mm=3.5, label=None),
                        operation=Operation(speed_rpm=1000.0))
    result = simulate(params, SHORT)
    assert np.all(np.isfinite(result.states))
    assert np.all(np.isfinite(result.bearing_force))


def test_inner_pit_longer_than_roller_is_refused() -> None:
    le = BearingGeometry().roller_length_mm
    with pytest.raises(Exception, match="inner_axial_mm"):
        Parameters(fault=CompoundFault(inner_axial_mm=le / 2 + 1e-6))


def test_outer_pit_wider_than_roller_spacing_holds_two_rollers() -> None:
    bearing = BearingGeometry(rollers=50)  # the most that fit on the pitch circle
    # Two rollers fit in the pit once phi_do = 2*arcsin(b/r0) exceeds 2*pi/Z.
    threshold_mm = bearing.outer_race_radius_mm * math.sin(math.pi / bearing.rollers)  # 26.5
    width = 30.0
    assert width > threshold_mm
    params = Parameters(bearing=bearing,
                        fault=CompoundFault(outer_width_mm=width, inner_axial_mm=0.0,
                                            inner_circumferential_mm=0.0, label=None),
                        operation=Operation(speed_rpm=1000.0))
    # At some roller positions two rollers sit in the pit at once.
    t = np.linspace(0, 2 * np.pi / bearing.rollers, 50)[:, None]
    phi = 2 * np.pi * np.arange(bearing.rollers) / bearing.rollers + t
    gamma = faults.outer_release(phi, width, bearing.outer_race_radius_mm,
                                 bearing.roller_diameter_mm)
    assert (np.count_nonzero(gamma > 0, axis=1) >= 2).any()
    result = simulate(params, SHORT)
    assert np.all(np.isfinite(result.states))


def test_zero_preload_carries_no_load_and_the_mill_stays_at_rest() -> None:
    params = Parameters(operation=Operation(speed_rpm=1000.0, preload_y0_mm=0.0,
                                            preload_z0_mm=0.0))
    with pytest.warns(NoMotionWarning, match="carries no load"):
        result = simulate(params, SHORT)
    assert any("carries no load" in w for w in result.summary()["warnings"])
    assert np.all(result.states == 0.0)
    ind = result.indicators()
    assert ind.rms == 0.0 and math.isnan(ind.crest) and math.isnan(ind.kurtosis)


def test_zero_preload_json_is_standard(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "zero.toml"
    config.write_text("[run]\npreload_z0_mm = 0.0\n")
    code = main(["simulate", "--config", str(config), "--speed", "1000", "--duration", "0.03",
                 "--settle", "0.01", "--backend", "reference", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    data = json.loads(out)  # strict JSON: undefined indicators are null, not NaN
    assert data["vibration"] is False and data["peaks"] == []
    assert data["acceleration"]["crest"] is None


def test_step_beyond_rk4_stability_is_refused() -> None:
    with pytest.raises(MillvibError, match="stability"):
        plan_run(Parameters(), SolverSettings(dt_s=1e-3))


def test_step_coarser_than_the_rule_warns() -> None:
    rule = plan_run(Parameters(), SolverSettings()).dt_rule_s
    with pytest.warns(ResolutionWarning, match="coarser than the resolution rule"):
        plan_run(Parameters(), SolverSettings(dt_s=2 * rule))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan_run(Parameters(), SolverSettings(dt_s=0.5 * rule))


def test_cli_refuses_unstable_step_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["simulate", "--dt", "1e-3"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and "dt_s" in err[0]


def test_non_finite_state_stops_the_integration_with_time_and_state() -> None:
    # y' = 1e3 * y with dt = 1: grows past float range within a few hundred steps.
    with pytest.raises(IntegrationError, match=r"diverged at t = \d+"):
        with np.errstate(over="ignore", invalid="ignore"):
            rk4.integrate(lambda t, y: 1e3 * y, np.array([1.0]), 1.0, 10_000)
