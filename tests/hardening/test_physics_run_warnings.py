"""Runs whose numbers cannot mean what they seem finish with a millvib warning saying why,
and the summary (the JSON of ``millvib simulate``) carries the same texts."""

from __future__ import annotations

import json
import warnings

import pytest

from millvib import CompoundFault, Operation, Parameters, SolverSettings, simulate
from millvib.cli import main
from millvib.errors import MillvibWarning, NoMotionWarning, ShortWindowWarning


def test_window_shorter_than_the_slowest_fault_line_warns() -> None:
    # 1 r/min: f_axis = 1/60 Hz, a 60 s period; 0.4 s - 0.3 s settling leaves a 0.1 s window.
    with pytest.warns(ShortWindowWarning, match=r"f_axis = 0.01667 Hz, period 60 s") as rec:
        result = simulate(Parameters().with_speed(1.0), SolverSettings(duration_s=0.4))
    assert len(rec) == 1
    assert result.summary()["warnings"] == [str(rec[0].message)]


def test_outer_only_fault_is_judged_by_bpfo() -> None:
    # No inner pit: the slowest line is BPFO = Z * FTF = 42 * 0.7831 = 32.89 Hz at 100 r/min.
    outer = CompoundFault(outer_width_mm=1.0, inner_axial_mm=0.0, inner_circumferential_mm=0.0)
    params = Parameters(fault=outer)
    with pytest.warns(ShortWindowWarning, match=r"BPFO = 32.89 Hz"):
        simulate(params, SolverSettings(duration_s=0.32, settle_s=0.3))
    with warnings.catch_warnings():
        warnings.simplefilter("error", MillvibWarning)
        assert simulate(params, SolverSettings(duration_s=0.35, settle_s=0.3)).warnings == ()


def test_default_run_has_no_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", MillvibWarning)
        result = simulate()
    assert result.summary()["warnings"] == []


def test_zero_preload_warns_and_json_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    params = Parameters(operation=Operation(preload_y0_mm=0.0, preload_z0_mm=0.0))
    with pytest.warns(NoMotionWarning, match="carries no load"):
        result = simulate(params, SolverSettings(duration_s=0.32, settle_s=0.3))
    assert not result.vibration
    capsys.readouterr()
    code = main(["simulate", "--speed", "1", "--duration", "0.4", "--json"])
    captured = capsys.readouterr()
    assert code == 0
    data = json.loads(captured.out)
    assert len(data["warnings"]) == 1 and "slowest fault line" in data["warnings"][0]
    assert "warning: the steady window" in captured.err
