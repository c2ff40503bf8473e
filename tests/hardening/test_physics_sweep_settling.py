"""Sweeps settle as long as their slowest point needs: a horizontal preload applies its static
load as a step at t = 0 (eq. 20), so a fixed 0.3 s would leave its transient in the window."""

from __future__ import annotations

import math
import re

import pytest

from millvib.operating import operating_point
from millvib.parameters import Operation, Parameters, SolverSettings
from millvib.sweep import make_spec


def _decay_settle(params: Parameters) -> float:
    """ln(1e6) = 13.8 decay times of the slowest mode at the operating point (decay to 1e-6
    of the step), from the damping ratios and natural frequencies of the modes rather than
    taken from settling_time. zeta*omega_n equals the decay rate of the complex eigenvalue
    only for modal damping; Table 1's damping is not quite modal (2e-5 apart), hence rel
    1e-4 below."""
    modal = operating_point(params).modal
    rates = [z * 2 * math.pi * f for z, f in
             zip(modal.damping_ratios, modal.natural_frequencies_hz, strict=True)]
    return max(0.3, math.log(1e6) / min(rates))


def test_no_static_load_keeps_the_default_settling() -> None:
    spec = make_spec(Parameters(), SolverSettings(), {"speed_rpm": [100.0, 200.0]})
    assert spec.settings.settle_s == 0.3


def test_a_preload_sweep_settles_for_its_slowest_point() -> None:
    spec = make_spec(Parameters(), SolverSettings(),
                     {"preload_y0_mm": [0.0, 0.01], "speed_rpm": [100.0, 300.0]})
    loaded = Parameters(operation=Operation(preload_y0_mm=0.01))
    assert spec.settings.settle_s == pytest.approx(_decay_settle(loaded), rel=1e-4)
    assert spec.settings.settle_s > 0.7
    assert spec.settings.duration_s == pytest.approx(spec.settings.settle_s + 1.0)


def test_a_given_settling_time_is_kept() -> None:
    spec = make_spec(Parameters(), SolverSettings(settle_s=0.2, duration_s=0.5),
                     {"preload_y0_mm": [0.01]})
    assert spec.settings.settle_s == 0.2


def test_the_indicators_command_settles_a_preloaded_config(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import json

    from millvib.cli import main

    config = tmp_path / "y0.toml"
    config.write_text("[run]\npreload_y0_mm = 0.01\n", encoding="utf-8")
    code = main(["indicators", "--config", str(config), "--speed", "1000",
                 "--severities", "de1", "--duration", "0.9", "--max-frequency", "300",
                 "--out", str(tmp_path / "i.nc"), "--json"])
    assert code == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    assert data["settle_s"] == pytest.approx(_decay_settle(
        Parameters(operation=Operation(preload_y0_mm=0.01, speed_rpm=1000.0))), rel=1e-4)


def test_a_duration_shorter_than_the_grid_settling_names_where_it_comes_from(
        tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """--settle was not typed: the message says the settling time is the grid's, not a flag's,
    and writes nothing."""
    from millvib.cli import main

    config = tmp_path / "y0.toml"
    config.write_text("[run]\npreload_y0_mm = 0.01\n", encoding="utf-8")
    out = tmp_path / "i.nc"
    code = main(["indicators", "--config", str(config), "--speed", "1000",
                 "--severities", "de1", "--duration", "0.5", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    settle = _decay_settle(Parameters(operation=Operation(preload_y0_mm=0.01)))
    found = re.match(r"error: the settling time ([0-9.]+) s ", lines[0])
    assert found, err
    assert float(found.group(1)) == pytest.approx(settle, rel=1e-4)
    assert "longest over the grid" in lines[0] and "--duration = 0.5" in lines[0]
    assert "--settle =" not in lines[0] and "settle_s" not in lines[0]
    assert not out.exists()
