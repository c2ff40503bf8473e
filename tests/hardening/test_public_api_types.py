"""Every public function checks the type and form of its arguments: wrong types end in a
TypeError or MillvibError whose message names the argument, never an AttributeError (or
another raw error) from deep inside; numpy integer and floating scalars are accepted
wherever Python ints and floats are, bools and strings are refused as types."""

from __future__ import annotations

import operator
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import millvib
from millvib import CompoundFault, Parameters, SolverSettings
from millvib.errors import MillvibError, as_int, as_real, is_int, is_real
from millvib.runup import SpeedProfile
from millvib.simulate import run_many, run_up
from millvib.sweep import make_spec, run_sweep

NOISE = np.random.default_rng(0).standard_normal(25600)
SHORT = SpeedProfile.ramp(100.0, 200.0, 0.05)

#: (call, words the message must hold): each a public function given a wrong type.
WRONG: dict[str, tuple[Callable[[], Any], str]] = {
    "simulate params str": (lambda: millvib.simulate("de1"), "params"),
    "simulate settings str": (lambda: millvib.simulate(Parameters(), "fast"), "settings"),
    "plan_run params int": (lambda: millvib.plan_run(1, SolverSettings()), "params"),
    "run_many one Parameters": (lambda: run_many(Parameters(), SolverSettings()), "points"),
    "run_many str": (lambda: run_many("abc", SolverSettings()), "points"),
    "run_many settings None": (lambda: run_many([Parameters()], None), "settings"),
    "run_up params str": (lambda: run_up("de3", SHORT), "params"),
    "run_up profile str": (lambda: run_up(Parameters(), "ramp"), "profile"),
    "run_up profile tuple": (lambda: run_up(Parameters(), (0.0, 100.0)), "profile"),
    "run_up settings str": (lambda: run_up(Parameters(), SHORT, "fast"), "settings"),
    "run_up progress str": (lambda: run_up(Parameters(), SHORT, progress="bar"), "progress"),
    "SpeedProfile str": (lambda: SpeedProfile("0,1", "100,200"), "time_s"),
    "SpeedProfile words": (lambda: SpeedProfile(["a", "b"], [1.0, 2.0]), "numbers"),
    "ramp str": (lambda: SpeedProfile.ramp("100", 200.0, 1.0), "from_rpm"),
    "ramp bool": (lambda: SpeedProfile.ramp(100.0, True, 1.0), "to_rpm"),
    "identify client str": (lambda: millvib.identify(NOISE, 25600.0, 1225.0,
                                                     client="tcp://x:8786"), "client"),
    "identify params str": (lambda: millvib.identify(NOISE, 25600.0, 1225.0, params="de1"),
                            "params"),
    "identify free int": (lambda: millvib.identify(NOISE, 25600.0, 1225.0, free=5), "free"),
    "identify bounds list": (lambda: millvib.identify(NOISE, 25600.0, 1225.0,
                                                      bounds=[0.0, 6.0]), "bounds"),
    "identify budget float": (lambda: millvib.identify(NOISE, 25600.0, 1225.0, budget=300.0),
                              "budget"),
    "identify budget bool": (lambda: millvib.identify(NOISE, 25600.0, 1225.0, budget=True),
                             "budget"),
    "identify speed str": (lambda: millvib.identify(NOISE, 25600.0, "1225"), "speed_rpm"),
    "identify notify str": (lambda: millvib.identify(NOISE, 25600.0, 1225.0, notify="x"),
                            "notify"),
    "with_speed str": (lambda: Parameters().with_speed("1000"), "speed_rpm"),
    "with_fault str": (lambda: Parameters().with_fault("de3"), "fault"),
    "preset int": (lambda: CompoundFault.preset(5), "preset"),
    "make_spec base str": (lambda: make_spec("P", SolverSettings(), {"speed_rpm": [100.0]}),
                           "base"),
    "make_spec settings None": (lambda: make_spec(Parameters(), None, {"speed_rpm": [100.0]}),
                                "settings"),
    "make_spec grid list": (lambda: make_spec(Parameters(), SolverSettings(), [100.0]),
                            "grid"),
    "run_sweep str": (lambda: run_sweep("spec"), "spec"),
    "result peaks str": (lambda: _tiny_run().peaks("5"), "count"),
    "result spectrum str": (lambda: _tiny_run().spectrum("x2", max_frequency_hz="1k"),
                            "max_frequency_hz"),
}


def _tiny_run() -> millvib.SimulationResult:
    if not hasattr(_tiny_run, "run"):
        settings = SolverSettings(duration_s=0.06, settle_s=0.03)
        _tiny_run.run = millvib.simulate(Parameters().with_speed(1000.0), settings)  # type: ignore[attr-defined]
    return _tiny_run.run  # type: ignore[attr-defined,no-any-return]


@pytest.mark.parametrize("case", sorted(WRONG))
def test_wrong_types_are_named_never_raw(case: str) -> None:
    call, word = WRONG[case]
    with pytest.raises((TypeError, MillvibError)) as info:
        call()
    message = str(info.value)
    assert word in message, message
    assert "\n" not in message and len(message) < 300, message
    # not an error from inside the code: a raw "'str' object has no attribute"/"is not
    # iterable"/"not callable" names no argument
    for raw in ("object has no attribute", "is not iterable", "object is not callable",
                "should be called on dataclass"):
        assert raw not in message, message


@pytest.mark.parametrize("kwargs", [{"bearing": "skf"}, {"mill": "r1"},
                                    {"harmonics": np.int64(3)}])
def test_analyze_argument_types(kwargs: dict[str, Any]) -> None:
    x = np.random.default_rng(1).standard_normal(2 * 51200)
    name, value = next(iter(kwargs.items()))
    if isinstance(value, str):
        with pytest.raises(TypeError, match=name):
            millvib.analyze(x, fs=51200.0, speed_rpm=1225.0, **kwargs)
    else:  # numpy scalars are numbers
        millvib.analyze(x, fs=np.float32(51200.0), speed_rpm=np.float32(1225.0), **kwargs)


# ----------------------------------------------------------------- numpy scalars


def test_numpy_scalars_are_numbers_bools_and_strings_are_not() -> None:
    for v in (5, np.int64(5), np.int32(5), np.uint8(5)):
        assert is_int(v) and as_int(v, "n") == 5 and type(as_int(v, "n")) is int
    for v in (2.5, np.float32(2.5), np.float64(2.5), 3, np.int16(3)):
        assert is_real(v) and as_real(v, "x") == float(v) and type(as_real(v, "x")) is float
    for v in (True, np.bool_(False), "5", b"5", 5.0, None, np.array([5]), [5]):
        assert not is_int(v)
        with pytest.raises(TypeError, match=r"^harmonics: expected an integer, got"):
            as_int(v, "harmonics")
    for v in (True, np.bool_(True), "2.5", None, np.array([2.5]), 1j):
        assert not is_real(v)
        with pytest.raises(TypeError, match=r"^speed_rpm: expected a number, got"):
            as_real(v, "speed_rpm")
    assert operator.index(np.int64(7)) == 7


def test_numpy_scalars_where_the_api_takes_numbers() -> None:
    p = Parameters().with_speed(np.float32(1000.0))
    assert p.operation.speed_rpm == 1000.0
    prof = SpeedProfile.ramp(np.float32(100.0), np.int64(200), np.float64(0.5),
                             hold_before_s=np.int32(0))
    assert prof.speed_at([0.25]).tolist() == [150.0]
    run = _tiny_run()
    assert len(run.peaks(np.int64(3))) == 3
    assert run.peaks(3) == run.peaks(np.int64(3))
    f, _ = run.spectrum("x2", max_frequency_hz=np.float32(500.0))
    assert f[-1] <= 500.0
    with pytest.raises(MillvibError, match=r"budget = 2: allowed an integer 8\.\.100000"):
        millvib.identify(NOISE, 25600.0, 1225.0, budget=np.int64(2))
