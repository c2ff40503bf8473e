"""``millvib analyze`` of a run-up with a speed column or a tacho column.

The recordings are made here, by a model that shares nothing with millvib: the roll speed
ramps linearly from 600 to 1800 r/min over 10 s (200 revolutions), an outer-race defect
strikes at every BPFO order of the shaft angle (the order computed by hand from the paper's
bearing, Table 2 and eq. 23), each strike rings a 3 kHz resonance, and white noise is added.
A tacho column carries one pulse per revolution.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

FS = 12_000.0
DURATION = 10.0
RPM0, RPM1 = 600.0, 1800.0
REVOLUTIONS = (RPM0 + RPM1) / 2 / 60 * DURATION  # 200 revolutions of the linear ramp
ORDER_CELL = 1.0 / REVOLUTIONS  # order resolution of the whole run
# Paper's bearing: Z = 42, Db = 49.8 mm, dm = (900 + 710)/2 mm, alpha = 13 deg 8' 21".
ALPHA = math.radians(13 + 8 / 60 + 21 / 3600)
BPFO_ORDER = 42 / 2 * (1 - 49.8 * math.cos(ALPHA) / ((900 + 710) / 2))


def _ramp(t):
    """Speed [r/min] and revolutions since t = 0 of the linear ramp."""
    rate = (RPM1 - RPM0) / DURATION
    return RPM0 + rate * t, (RPM0 * t + rate * t**2 / 2) / 60


def _write(path, fault: bool, seed: int) -> None:
    n = round(FS * DURATION)
    t = np.arange(n) / FS
    rpm, rev = _ramp(t)
    rng = np.random.default_rng(seed)
    x = 0.5 * rng.standard_normal(n)
    if fault:
        hits = np.arange(1, math.floor(rev[-1] * BPFO_ORDER)) / BPFO_ORDER  # [revolutions]
        k = np.arange(round(0.02 * FS)) / FS
        ring = np.exp(-0.03 * 2 * np.pi * 3000 * k) * np.sin(2 * np.pi * 3000 * k)
        for i in np.round(np.interp(hits, rev, t) * FS).astype(int):
            seg = x[i : i + ring.size]
            seg += ring[: seg.size]
    tacho = np.where(np.mod(rev, 1.0) < 0.1, 5.0, 0.0)
    np.savetxt(path, np.column_stack([t, x, rpm, tacho]), delimiter=",", comments="",
               header="time_s,acceleration,speed,tacho", fmt="%.9g")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runup")
    faulty, healthy = d / "faulty.csv", d / "healthy.csv"
    _write(faulty, True, 1)
    _write(healthy, False, 2)
    return faulty, healthy


def _bpfo_fundamentals(d):
    return [o for o in d["orders"] if o["name"] == "BPFO" and o["harmonic"] == 1]


@pytest.mark.parametrize("flags", [["--speed-column", "speed"], ["--tacho-column", "tacho"]])
def test_bpfo_order_found_at_the_hand_computed_order(flags, files, millvib_main):
    r = millvib_main(["analyze", files[0], *flags, "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["speed_range_rpm"][0] == pytest.approx(RPM0, rel=0.01)
    assert d["speed_range_rpm"][1] == pytest.approx(RPM1, rel=0.01)
    assert "BPFO" in d["detected"]
    env = [o for o in _bpfo_fundamentals(d) if o["spectrum"] == "envelope"]
    assert len(env) == 1 and env[0]["detected"]
    assert abs(env[0]["order"] - BPFO_ORDER) <= ORDER_CELL
    assert "BPFI" not in d["detected"]


def test_tacho_speed_matches_the_ramp_and_files_are_written(files, tmp_path, millvib_main):
    import xarray as xr

    nc, png = tmp_path / "runup.nc", tmp_path / "runup.png"
    r = millvib_main(["analyze", files[0], "--tacho-column", "tacho", "--out", nc,
                      "--plot", png])
    assert r.code == 0, r.stderr
    assert "BPFO" in r.stdout and png.stat().st_size > 10_000
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        t = ds["time"].values
        speed = ds["speed_rpm"].values
        assert ds["spectrogram"].dims == ("stft_time", "frequency")
        assert "stft_speed_rpm" in ds.coords
        assert float(ds.attrs["order_bpfo"]) == pytest.approx(BPFO_ORDER, rel=1e-9)
    true_rpm, _ = _ramp(t)
    assert np.max(np.abs(speed / true_rpm - 1)) < 0.01


def test_python_tacho_speed_matches_the_ramp():
    from millvib.diagnosis.runup import speed_from_tacho

    t = np.arange(round(FS * DURATION)) / FS
    true_rpm, rev = _ramp(t)
    pulses = np.where(np.mod(2 * rev, 1.0) < 0.2, 1.0, -1.0)  # two pulses per revolution
    speed = speed_from_tacho(pulses, FS, pulses_per_rev=2)
    assert np.max(np.abs(speed / true_rpm - 1)) < 0.01


def test_healthy_runup_has_no_bpfo_order(files, millvib_main):
    r = millvib_main(["analyze", files[1], "--speed-column", "speed", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert "BPFO" not in d["detected"]
    assert not any(o["detected"] for o in _bpfo_fundamentals(d))


def _small(path, speed, tacho=None):
    n = speed.size
    t = np.arange(n) / 1000.0
    cols = [t, np.sin(t), speed] + ([tacho] if tacho is not None else [])
    header = "time_s,acceleration,speed" + (",tacho" if tacho is not None else "")
    np.savetxt(path, np.column_stack(cols), delimiter=",", comments="", header=header)
    return path


@pytest.mark.parametrize("case, args, needle", [
    ("ok", ["--speed-column", "speed", "--tacho-column", "tacho"], "--tacho-column"),
    ("ok", ["--speed-column", "speed", "--speed", "900"], "--speed = 900"),
    ("ok", ["--tacho-column", "tacho", "--speed", "900"], "--speed = 900"),
    ("ok", ["--speed-column", "rpm"], "--speed-column = 'rpm'"),
    ("ok", ["--tacho-column", "pulse"], "--tacho-column = 'pulse'"),
    ("zero", ["--speed-column", "speed"], "--speed-column = 'speed'"),
    ("nan", ["--speed-column", "speed"], "--speed-column = 'speed'"),
    ("two_pulses", ["--tacho-column", "tacho"], "--tacho-column = 'tacho'"),
    ("ok", ["--tacho-column", "tacho", "--pulses-per-rev", "0"], "--pulses-per-rev"),
])
def test_bad_runup_input_is_one_line_and_status_2(case, args, needle, tmp_path, millvib_main):
    n = 2000
    speed = np.full(n, 900.0)
    tacho = np.where(np.mod(np.arange(n), 67) < 5, 1.0, 0.0)  # 30 pulses
    if case == "zero":
        speed[700] = 0.0
    elif case == "nan":
        speed[5] = np.nan
    elif case == "two_pulses":
        tacho = np.zeros(n)
        tacho[[100, 900]] = 1.0
    path = _small(tmp_path / "rec.csv", speed, tacho)
    r = millvib_main(["analyze", path, *args])
    assert r.code == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "allowed" in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_api_refuses_a_speed_of_the_wrong_length():
    from millvib.diagnosis import analyze_runup
    from millvib.errors import MillvibError

    with pytest.raises(MillvibError, match="speed_rpm"):
        analyze_runup(np.zeros(1000), 1000.0, np.full(999, 900.0))


def test_orders_are_those_of_the_bearing_in_the_config(files, tmp_path, millvib_main):
    cfg = tmp_path / "mill.toml"
    cfg.write_text("[bearing]\nrollers = 30\n")
    r = millvib_main(["analyze", files[0], "--speed-column", "speed", "--config", cfg,
                      "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["line_orders"]["BPFO"] == pytest.approx(BPFO_ORDER * 30 / 42, rel=1e-9)
    assert "BPFO" not in d["detected"]  # the strikes are at the 42-roller order


def test_speed_column_needs_a_text_recording(tmp_path, millvib_main):
    path = tmp_path / "rec.npy"
    np.save(path, np.zeros(2000))
    r = millvib_main(["analyze", path, "--fs", "1000", "--speed-column", "speed"])
    assert r.code == 2
    assert r.stderr.count("\n") == 1 and "--speed-column = 'speed'" in r.stderr
