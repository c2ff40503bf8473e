"""The public Python API refuses wrong arguments with a TypeError or ValueError naming the
argument and what it expects."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import millvib
from millvib import CompoundFault, Parameters, SolverSettings
from millvib.analysis import amplitude_spectrum, indicators, labelled_peaks
from millvib.analysis.resonance import resonance_speeds
from millvib.parameters import BearingGeometry
from millvib.simulate import SimulationResult, natural_frequencies, plan_run, run_many


@pytest.fixture(scope="module")
def result() -> SimulationResult:
    return millvib.simulate(Parameters(), SolverSettings(duration_s=0.35, settle_s=0.3))


@pytest.mark.parametrize("bad", ["de1", {"fault": "de1"}, 3.0, CompoundFault()])
def test_simulate_wants_parameters(bad: Any) -> None:
    with pytest.raises(TypeError, match=r"params: expected a millvib.Parameters"):
        millvib.simulate(bad)


def test_simulate_wants_settings_and_a_callable_progress() -> None:
    with pytest.raises(TypeError, match=r"settings: expected a millvib.SolverSettings"):
        millvib.simulate(Parameters(), {"dt_s": 1e-5})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="progress"):
        millvib.simulate(Parameters(), SolverSettings(), progress=5)  # type: ignore[arg-type]


@pytest.mark.parametrize(("call", "exc", "name"), [
    (lambda r: r.peaks(-1), ValueError, "count"),
    (lambda r: r.peaks(2.5), TypeError, "count"),
    (lambda r: r.peaks("3"), TypeError, "count"),
    (lambda r: r.peaks(3, name="x9"), ValueError, "signal"),
    (lambda r: r.summary(peaks=-2), ValueError, "peaks"),
    (lambda r: r.spectrum("x2", -5.0), ValueError, "max_frequency_hz"),
    (lambda r: r.spectrum("x2", "high"), TypeError, "max_frequency_hz"),
    (lambda r: r.plot(max_frequency_hz=0.0), ValueError, "max_frequency_hz"),
    (lambda r: r.steady(2), TypeError, "name"),
])
def test_result_methods_name_the_argument(result: SimulationResult, call: Any, exc: type,
                                          name: str) -> None:
    with pytest.raises(exc, match=name):
        call(result)


def test_peaks_zero_is_empty(result: SimulationResult) -> None:
    assert result.peaks(0) == []
    assert len(result.peaks(2)) == 2


def test_module_functions_name_the_argument() -> None:
    with pytest.raises(TypeError, match="params"):
        plan_run("de1", SolverSettings())  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="settings"):
        plan_run(Parameters(), None)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="params"):
        natural_frequencies(None)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"points\[1\]"):
        run_many([Parameters(), "de2"], SolverSettings())  # type: ignore[list-item]
    with pytest.raises(TypeError, match="preset name"):
        CompoundFault.preset(3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="with_fault"):
        Parameters().with_fault("de2")  # type: ignore[arg-type]


def test_analysis_functions_name_the_argument() -> None:
    x = np.sin(np.arange(64.0))
    with pytest.raises(ValueError, match="dt"):
        amplitude_spectrum(x, 0.0)
    with pytest.raises(TypeError, match="dt"):
        amplitude_spectrum(x, "1e-3")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_frequency_hz"):
        amplitude_spectrum(x, 1e-3, -1.0)
    with pytest.raises(ValueError, match="signal"):
        indicators(np.ones((3, 3)))
    f, a = amplitude_spectrum(x, 1e-3)
    lines = {"f_axis": 1.0, "BPFO": 30.0, "BPFI": 40.0}
    with pytest.raises(ValueError, match="count"):
        labelled_peaks(f, a, lines, count=-1)
    with pytest.raises(ValueError, match="frequency_hz and amplitude"):
        labelled_peaks(f, a[:-1], lines)
    with pytest.raises(ValueError, match="harmonics"):
        resonance_speeds(BearingGeometry(), [122.7], harmonics=0)
    with pytest.raises(ValueError, match="speed_range_rpm"):
        resonance_speeds(BearingGeometry(), [122.7], speed_range_rpm=(2300.0, 100.0))
