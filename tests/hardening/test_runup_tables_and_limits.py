"""Run-ups and their inputs as a hostile user meets them: speed tables in other units,
encodings and implausible speeds; run-ups beyond the run limits refused before anything is
integrated, naming what the command has; a tacho with more pulses per revolution than
given; a dask scheduler that never answers; a foreign calibration store; and a fit's range
of zero width never called identifiable."""

from __future__ import annotations

import socket
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from millvib import CompoundFault, Parameters, SolverSettings
from millvib.cli import main
from millvib.diagnosis.runup import speed_from_tacho
from millvib.errors import MillvibError, MillvibWarning
from millvib.identify.space import Space
from millvib.identify.uncertainty import assess
from millvib.limits import RUNUP_BYTES_PER_SAMPLE
from millvib.reproduce.calib_space import QUICK_CALIBRATION
from millvib.reproduce.calibrate import calibrate
from millvib.runup import SpeedProfile
from millvib.simulate import check_runup, plan_runup, run_up
from millvib.sweep import connect_dask
from progress_lines import error_lines

# ------------------------------------------------------------------ speed tables


def _table(tmp_path: Path, data: bytes, name: str = "speeds.csv") -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("header, rows, factor_t, factor_n", [
    ("time_s,speed_rpm", [(0, 300), (1, 300), (3, 600)], 1.0, 1.0),
    ("time_ms,speed_rpm", [(0, 300), (1000, 300), (3000, 600)], 1e-3, 1.0),
    ("time_s,speed_hz", [(0, 5), (1, 5), (3, 10)], 1.0, 60.0),
    ("Time_S;Speed_RPS", [(0, 5), (1, 5), (3, 10)], 1.0, 60.0),
])
def test_speed_table_units_come_from_the_header(tmp_path: Path, header: str,
                                                rows: list[tuple[float, float]],
                                                factor_t: float, factor_n: float) -> None:
    sep = ";" if ";" in header else ","
    text = header + "\n" + "".join(f"{a}{sep}{b}\n" for a, b in rows)
    prof = SpeedProfile.from_csv(_table(tmp_path, text.encode()))
    assert prof.time_s.tolist() == [a * factor_t for a, _ in rows]
    assert prof.speed_rpm.tolist() == [b * factor_n for _, b in rows]
    assert prof.duration_s == 3.0 and prof.max_rpm == 600.0
    # 300 r/min for 1 s, then a ramp to 600 over 2 s: 5 + 15 revolutions (by hand)
    assert prof.revolutions == pytest.approx(20.0)


@pytest.mark.parametrize("encoding, prefix", [
    ("utf-8", b"\xef\xbb\xbf"),                  # the mark spreadsheets write
    ("latin-1", b""), ("cp1252", b""), ("utf-16", b""),   # utf-16 writes its own mark
])
def test_speed_table_encodings(tmp_path: Path, encoding: str, prefix: bytes) -> None:
    text = "# Drehzahl über Zeit, 5 °C\ntime_s,speed_rpm\n0,300\n1,300\n3,600\n"
    prof = SpeedProfile.from_csv(_table(tmp_path, prefix + text.encode(encoding)))
    assert prof.speed_rpm.tolist() == [300.0, 300.0, 600.0]


def test_speed_table_in_rev_per_second_under_an_rpm_header_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # 5 to 38 rev/s written as r/min: 1.07 revolutions in 3 s instead of 64
    table = _table(tmp_path, b"time_s,speed_rpm\n0,5\n3,38\n")
    with pytest.raises(MillvibError, match=r"turn the roll 1\.07 times in its 3 s; are the "
                       r"speeds in rev/s\? then name the column speed_hz; allowed: at least 5"):
        SpeedProfile.from_csv(table)
    assert main(["runup", "--speed-table", str(table)]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "speed_hz" in err[0], err


def test_speed_table_that_is_not_text(tmp_path: Path) -> None:
    with pytest.raises(MillvibError, match="not a text file"):
        SpeedProfile.from_csv(_table(tmp_path, b"time_s,speed_rpm\n\x00\x01\x02"))
    with pytest.raises(MillvibError, match="time_s and speed_rpm"):
        SpeedProfile.from_csv(_table(tmp_path, b"t [s],n [1/min]\n0,1\n"))


# ------------------------------------------------------------------ run limits


def test_runup_beyond_the_limits_is_refused_before_integrating() -> None:
    prof = SpeedProfile.ramp(100.0, 2300.0, 600.0)
    plan = plan_runup(Parameters(), prof, SolverSettings())
    # the estimate the message gives: steps and bytes by the documented rule, on the samples
    # the run integrates to (every internal sample of its accelerometer)
    grid = plan if plan.integration is None else plan.integration
    need = (grid.n_steps + 1) * RUNUP_BYTES_PER_SAMPLE
    assert plan.n_steps > SolverSettings().max_steps
    with pytest.raises(MillvibError, match=r"the run-up needs .* RK4 steps .*allowed: "
                       r"max_steps = 1e\+07; give a shorter profile"):
        run_up(Parameters(), prof)
    roomy = SolverSettings(max_steps=10**9, max_memory_mb=need / 2**20 / 2)
    with pytest.raises(MillvibError, match=r"allowed: max_memory_mb = .*raise max_memory_mb"):
        check_runup(Parameters(), prof, roomy)
    check_runup(Parameters(), prof, SolverSettings(max_steps=10**9,
                                                   max_memory_mb=need / 2**20 * 1.01))


@pytest.mark.parametrize("argv, names", [
    (["--from-rpm", "100", "--to-rpm", "2300", "--ramp-s", "600"], "--ramp-s"),
    (["--speed-table", "ms.csv"], "time_ms"),
])
def test_runup_command_names_its_own_flags(argv: list[str], names: str, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    # a table in ms under a time_s header: 3000 "s"
    (tmp_path / "ms.csv").write_text("time_s,speed_rpm\n0,300\n1000,300\n3000,600\n")
    assert main(["runup", *argv, "--out", "r.nc"]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and names in err[0] and "--dt" in err[0], err
    assert "--duration" not in err[0] and "duration_s" not in err[0], err
    assert not (tmp_path / "r.nc").exists()


def test_simulate_limits_name_its_flags(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--duration", "2000"]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1, err
    for flag in ("--dt", "--duration", "--speed", "--config"):
        assert flag in err[0], err
    assert "dt_s," not in err[0] and "speed_rpm" not in err[0], err


def test_memory_error_names_the_commands_flags(monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    import importlib

    simulate_module = importlib.import_module("millvib.simulate")  # the module

    def no_memory(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr(simulate_module, "simulate", no_memory)
    assert main(["runup", "--from-rpm", "100", "--to-rpm", "200", "--ramp-s", "1"]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "--ramp-s" in err[0] and "--duration" not in err[0], err


def test_runup_prints_plain_progress_off_a_terminal(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["runup", "--from-rpm", "300", "--to-rpm", "400", "--ramp-s", "0.2",
                 "--hold-before", "0", "--json"]) == 0
    err = capsys.readouterr().err.splitlines()
    steps = [ln for ln in err if ln.startswith("simulating: ")]
    assert steps and steps[-1].startswith("simulating: 100% ("), err


# ------------------------------------------------------------------ tacho


def _ramp_recording(pulses_per_rev: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    fs, duration = 5000.0, 10.0
    t = np.arange(round(fs * duration)) / fs
    rate = (1800.0 - 600.0) / duration
    rpm = 600.0 + rate * t
    rev = (600.0 * t + rate * t * t / 2.0) / 60.0
    # an unbalance line at the shaft frequency in noise, and a tacho of that many pulses
    x = np.sin(2 * np.pi * rev) + 0.5 * np.random.default_rng(0).standard_normal(t.size)
    tacho = np.where(np.mod(rev * pulses_per_rev, 1.0) < 0.1, 5.0, 0.0)
    return x, tacho, rpm, fs


def test_tacho_with_more_pulses_than_given_warns() -> None:
    x, tacho, rpm, fs = _ramp_recording(2)
    with pytest.warns(MillvibWarning, match=r"order 1/2 .*may give 2 pulses per revolution"):
        speed = speed_from_tacho(tacho, fs, 1, signal=x)
    assert np.median(speed / rpm) == pytest.approx(2.0, rel=1e-3)  # what it warns about
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        right = speed_from_tacho(tacho, fs, 2, signal=x)
        assert np.median(right / rpm) == pytest.approx(1.0, rel=1e-3)
        x1, tacho1, _, _ = _ramp_recording(1)
        speed_from_tacho(tacho1, fs, 1, signal=x1)
        speed_from_tacho(tacho1, fs, 1,
                         signal=np.random.default_rng(1).standard_normal(x.size))


# ------------------------------------------------------------------ dask, calibration store


@pytest.fixture
def silent_listener() -> Iterator[int]:
    """A port that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for c in held:
        c.close()
    server.close()


def test_a_scheduler_that_never_answers_is_refused(silent_listener: int) -> None:
    with pytest.raises(MillvibError, match=r"scheduler = 'tcp://127\.0\.0\.1:\d+': the "
                       r"address accepts connections but no dask scheduler answers there "
                       r"within 0\.3 s"):
        connect_dask(f"tcp://127.0.0.1:{silent_listener}", timeout_s=0.3)


def test_foreign_calibration_store_is_refused_before_any_work(tmp_path: Path) -> None:
    store = tmp_path / "calibration_quick.nc"
    store.write_bytes(b"someone else's NetCDF")
    calls: list[str] = []
    with pytest.raises(MillvibError, match="not a NetCDF file millvib wrote"):
        calibrate(Parameters(fault=CompoundFault.preset("de1")), SolverSettings(),
                  QUICK_CALIBRATION, store, notify=calls.append)
    assert calls == []  # not one candidate ran
    assert store.read_bytes() == b"someone else's NetCDF"


def test_reproduce_refuses_a_foreign_calibration_store_at_once(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "p" / "data").mkdir(parents=True)
    (tmp_path / "p" / "data" / "calibration_quick.nc").write_text("mine")
    assert main(["reproduce", "--quick", "--calibrate", "--out", str(tmp_path / "p")]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "calibration_quick.nc" in err[0], err
    assert not (tmp_path / "p" / "figures").exists()


# ------------------------------------------------------------------ degenerate ranges


def _evaluator(thetas: np.ndarray, costs: np.ndarray, keys: tuple[str, ...]) -> object:
    lo, hi = np.zeros(len(keys)), np.full(len(keys), 10.0)
    space = Space(keys, tuple(lo), tuple(hi))
    return SimpleNamespace(
        space=space, costs=lambda: costs, target=np.zeros(20), envelope=np.zeros(20, bool),
        thetas=list(thetas), units=list(space.to_unit(thetas)), feats=[None] * len(costs),
        residuals=lambda f: np.zeros(20))


def test_a_range_of_zero_width_is_never_identifiable() -> None:
    keys = ("outer_width_mm", "preload_z0_mm", "preload_y0_mm", "inner_aspect",
            "contact_angle_deg", "inner_area_mm2")
    rng = np.random.default_rng(0)
    thetas = rng.uniform(0.0, 10.0, (30, 6))
    costs = np.full(30, 1e6)
    costs[7] = 10.0  # one candidate within the noise, no Jacobian: nothing is measured
    unc = assess(_evaluator(thetas, costs, keys), None)  # type: ignore[arg-type]
    assert unc.low.tolist() == unc.high.tolist() == thetas[7].tolist()
    assert unc.identifiable == (False,) * 6
    assert sum("could not be measured" in s for s in unc.statements) == 6


def test_a_measured_narrow_range_is_identifiable() -> None:
    # the same rule on candidates that do measure the range: seven accepted points close
    # around the best (p + 1 = 3 needed for two free parameters), spread 0.2 of bounds 10
    keys = ("outer_width_mm", "preload_z0_mm")
    thetas = np.array([[5.0, 5.0], [5.1, 4.9], [4.9, 5.1], [5.05, 5.0], [4.95, 4.95],
                       [5.0, 5.1], [5.1, 5.1], [1.0, 9.0], [9.0, 1.0]])
    costs = np.array([10.0, 10.5, 10.5, 10.2, 10.3, 10.4, 10.6, 1e6, 1e6])
    unc = assess(_evaluator(thetas, costs, keys), None)  # type: ignore[arg-type]
    assert unc.identifiable == (True, True)
    assert unc.low.tolist() == [4.9, 4.9] and unc.high.tolist() == [5.1, 5.1]


def test_calibration_progress_counts_what_it_runs() -> None:
    from millvib.reproduce.calibrate import Calibrator

    profile = QUICK_CALIBRATION  # 1 default + 64 Sobol points, then at most 31 polish runs
    stages = ["default"] + ["sobol"] * 40
    shown = Calibrator._count(SimpleNamespace(profile=profile, stages=stages))  # type: ignore[arg-type]
    assert shown == "41/65 design candidates"
    stages = ["default"] + ["sobol"] * 64 + ["z0-line"] * 4 + ["polish"] * 16
    shown = Calibrator._count(SimpleNamespace(profile=profile, stages=stages))  # type: ignore[arg-type]
    assert shown.startswith("65 design candidates and 16 polish candidates (at most 31")
