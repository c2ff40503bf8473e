"""AnalysisSettings and FitSettings: one check of each option, the same for analyze, the
run-up analysis, identify and the command line; errors of the Python API carry the key of
the parameter and name it as the caller wrote it, the command line names its flag."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from bearing_signals import bearing_signal

import millvib
from millvib import AnalysisSettings, FitSettings, ParameterError
from millvib.diagnosis import analyze_runup
from millvib.diagnosis.signals import read_recording
from millvib.errors import MillvibError

FS = 25600.0
SPEED = 1200.0
SIGNAL = bearing_signal("outer", seed=2)


def test_defaults_are_those_of_analyze_before_settings():
    """The defaults of analyze's keywords before the settings object held them."""
    s = AnalysisSettings()
    assert (s.band, s.harmonics, s.slip, s.components, s.speed_tolerance, s.separation) == (
        None, 5, 0.01, None, 0.02, "auto")
    assert s.component_list == ["outer race", "inner race", "roller", "cage"]
    f = FitSettings()
    assert (f.free, f.bounds, f.budget, f.max_budget, f.window_s, f.seed) == (
        None, None, 300, 2000, None, 0)


def test_settings_are_frozen_and_show_their_fields():
    s = AnalysisSettings(band=(2000, 6000), harmonics=np.int64(8), components=["cage"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.harmonics = 3  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        FitSettings().budget = 10  # type: ignore[misc]
    assert repr(s) == ("AnalysisSettings(band=(2000.0, 6000.0), harmonics=8, slip=0.01, "
                       "components=('cage',), speed_tolerance=0.02, separation='auto')")
    assert type(s.harmonics) is int and type(s.band[0]) is float  # type: ignore[index]
    assert repr(FitSettings(free="outer_width_mm", budget=20)) == (
        "FitSettings(free='outer_width_mm', bounds=None, budget=20, max_budget=2000, "
        "window_s=None, seed=0)")
    assert s.replace(slip=0.02) == dataclasses.replace(s, slip=0.02)
    assert s.replace(slip=None) is s


@pytest.mark.parametrize("harmonics", [1, 51, 2.0, "5", True])
def test_one_harmonics_check_for_every_function(harmonics, tmp_path):
    """The same out-of-range value is refused alike by the settings, analyze, the run-up
    analysis and identify, each naming the key, none a flag."""
    expected = f"harmonics = {harmonics!r}: allowed an integer 2..50"
    rpm = np.full(SIGNAL.size, SPEED)
    calls = [lambda: AnalysisSettings(harmonics=harmonics),
             lambda: millvib.analyze(SIGNAL, FS, SPEED, harmonics=harmonics),
             lambda: analyze_runup(SIGNAL, FS, rpm, harmonics=harmonics),
             lambda: millvib.identify(SIGNAL, FS, SPEED, harmonics=harmonics, budget=8)]
    for call in calls:
        with pytest.raises(ParameterError) as err:
            call()
        assert str(err.value) == expected
        assert err.value.key == "harmonics"


@pytest.mark.parametrize("harmonics", [2, 50])
def test_the_bounds_themselves_are_allowed(harmonics):
    assert AnalysisSettings(harmonics=harmonics).harmonics == harmonics


def test_the_command_line_refuses_the_same_value_naming_its_flag(tmp_path, millvib_main):
    t = np.arange(SIGNAL.size) / FS
    p = tmp_path / "rec.csv"
    np.savetxt(p, np.c_[t, SIGNAL, np.full(t.size, SPEED)], delimiter=",",
               header="time_s,a,speed", comments="")
    steady = millvib_main(["analyze", p, "--speed", SPEED, "--harmonics", "51"])
    runup = millvib_main(["analyze", p, "--speed-column", "speed", "--harmonics", "51"])
    for r in (steady, runup):
        assert r.code == 2
        assert r.stderr == "error: --harmonics = 51: allowed an integer 2..50\n"
    r = millvib_main(["identify", p, "--speed", SPEED, "--budget", "3"])
    assert r.code == 2 and r.stderr == ("error: --budget = 3: allowed an integer 8..100000 "
                                        "(simulations)\n")


def test_keywords_and_settings_give_the_same_analysis():
    by_keywords = millvib.analyze(SIGNAL, FS, SPEED, harmonics=8, slip=0.02, band=(2e3, 6e3))
    by_settings = millvib.analyze(SIGNAL, FS, SPEED, settings=AnalysisSettings(
        harmonics=8, slip=0.02, band=(2e3, 6e3)))
    assert by_keywords.to_dict() == by_settings.to_dict()
    assert by_settings.harmonics == 8 and by_settings.band_hz == (2000.0, 6000.0)
    # a keyword replaces the field of the settings given beside it
    mixed = millvib.analyze(SIGNAL, FS, SPEED, settings=AnalysisSettings(harmonics=3),
                            harmonics=8, slip=0.02, band=(2e3, 6e3))
    assert mixed.to_dict() == by_keywords.to_dict()
    with pytest.raises(TypeError, match=r"settings: expected a millvib\.AnalysisSettings"):
        millvib.analyze(SIGNAL, FS, SPEED, settings={"harmonics": 5})  # type: ignore[arg-type]


def _csv(tmp_path):
    p = tmp_path / "rec.csv"
    np.savetxt(p, np.c_[np.arange(SIGNAL.size) / FS, SIGNAL], delimiter=",",
               header="time_s,a", comments="")
    return p


@pytest.mark.parametrize(("call", "key", "start"), [
    (lambda p: millvib.analyze(SIGNAL, 0.0, SPEED), "fs", "fs = 0.0: "),
    (lambda p: millvib.analyze(p, speed_rpm=SPEED, column="zz"), "column", "column = 'zz': "),
    (lambda p: read_recording(p, fs_hz=1000.0), "fs", "fs = 1000: contradicts"),
    (lambda p: read_recording(p, scale=0.0), "scale", "scale = 0: "),
    (lambda p: millvib.analyze(p, speed_rpm=SPEED, units="furlong"), "units",
     "units = 'furlong': "),
    (lambda p: millvib.analyze(SIGNAL, FS, SPEED, slip=0.5), "slip", "slip = 0.5: "),
    (lambda p: millvib.analyze(SIGNAL, FS, SPEED, separation="x"), "separation",
     "separation = 'x': "),
    (lambda p: millvib.analyze(SIGNAL, FS, SPEED, band=(10.0, 1e6)), "band",
     "band = 10 1e+06: "),
    (lambda p: millvib.analyze(SIGNAL, FS, -1.0), "speed_rpm", "speed_rpm = -1.0: "),
    (lambda p: millvib.identify(SIGNAL, FS, SPEED, budget=3), "budget", "budget = 3: "),
    (lambda p: analyze_runup(SIGNAL, FS, np.full(SIGNAL.size, 0.0)), "speed_rpm",
     "speed_rpm: value 0 at row 1"),
])
def test_library_errors_carry_the_key_and_no_flag(tmp_path, call, key, start):
    with pytest.raises(ParameterError) as err:
        call(_csv(tmp_path))
    assert err.value.key == key
    assert str(err.value).startswith(start)
    assert "--" not in str(err.value)
    assert isinstance(err.value, MillvibError) and isinstance(err.value, ValueError)


def test_a_parameter_error_is_named_by_a_table_and_survives_pickling():
    exc = ParameterError("harmonics = 1: allowed an integer 2..50", "harmonics")
    assert exc.named({"harmonics": "--harmonics"}) == "--harmonics = 1: allowed an integer 2..50"
    assert exc.named({}) == str(exc)
    # only the leading key, and only the whole word, is replaced
    other = ParameterError("harmonics_extra = 1: x", "harmonics")
    assert other.named({"harmonics": "--harmonics"}) == "harmonics_extra = 1: x"
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is ParameterError and back.key == "harmonics" and str(back) == str(exc)


def test_identify_renames_keys_for_its_callers():
    with pytest.raises(ParameterError) as err:
        millvib.identify(SIGNAL, FS, SPEED, harmonics=1, names={"harmonics": "--harmonics"})
    assert str(err.value) == "--harmonics = 1: allowed an integer 2..50"
    with pytest.raises(TypeError, match=r"fit: expected a millvib\.FitSettings"):
        millvib.identify(SIGNAL, FS, SPEED, fit={"budget": 8})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="budget: expected"):
        FitSettings(budget=300.0)  # type: ignore[arg-type]
