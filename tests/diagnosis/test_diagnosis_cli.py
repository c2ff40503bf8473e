"""``millvib analyze``: every input format gives the same verdict, the JSON has the keys the
issue lists, outputs are written, and every bad input ends in one line and status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io.wavfile
import xarray as xr
from bearing_signals import bearing_signal

from millvib.io import SCHEMA_VERSION, write_dataset

FS, SPEED = 25600.0, 1200.0
TOP_KEYS = {"speed_rpm", "fs_hz", "duration_s", "quantity", "band_hz", "indicators",
            "detected", "lines"}
LINE_KEYS = {"name", "harmonic", "frequency_hz", "amplitude", "snr_db", "spectrum",
             "detected"}


def _write(fmt: str, x: np.ndarray, folder) -> tuple[str, list[str]]:
    """Write ``x`` in ``fmt``; returns the path and the extra flags it needs."""
    t = np.arange(x.size) / FS
    if fmt == "csv":
        p = folder / "rec.csv"
        np.savetxt(p, np.column_stack([t, x]), delimiter=",", header="time_s,acc_m_s2",
                   comments="", fmt="%.10g")
        return str(p), []
    if fmt == "tsv":
        p = folder / "rec.tsv"
        np.savetxt(p, np.column_stack([x, -x]), delimiter="\t", header="acc\tother",
                   comments="", fmt="%.10g")
        return str(p), ["--fs", str(FS)]
    if fmt == "wav":
        p = folder / "rec.wav"
        full = float(np.max(np.abs(x)))
        scipy.io.wavfile.write(p, int(FS), np.round(x / full * 30000).astype(np.int16))
        return str(p), ["--scale", repr(full / 30000)]
    if fmt in ("nc", "zarr"):
        # The layout of a 'millvib simulate' result file (built here with xarray), written
        # by millvib's writer so that it carries the marker and checksum every reader checks.
        p = folder / f"rec.{fmt}"
        ds = xr.Dataset({"a2": ("time", x, {"units": "m/s^2"})},
                        coords={"time": ("time", t, {"units": "s"})},
                        attrs={"millvib_schema_version": SCHEMA_VERSION, "settle_s": 0.0})
        write_dataset(ds, p)
        return str(p), []
    p = folder / "rec.npy"
    np.save(p, x)
    return str(p), ["--fs", str(FS)]


@pytest.mark.parametrize("fmt", ["csv", "tsv", "wav", "nc", "zarr", "npy"])
@pytest.mark.parametrize("kind", ["outer", "inner", "healthy"])
def test_every_format_gives_the_verdict(fmt, kind, tmp_path, millvib_main):
    path, extra = _write(fmt, bearing_signal(kind, seed=5), tmp_path)
    r = millvib_main(["analyze", path, "--speed", str(SPEED), "--json", *extra])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["fs_hz"] == pytest.approx(FS, rel=1e-9)
    assert d["duration_s"] == pytest.approx(1.2, rel=1e-9)
    expected = {"outer": ["BPFO"], "inner": ["BPFI"], "healthy": []}[kind]
    assert [n for n in d["detected"] if n in ("BPFO", "BPFI")] == expected


def test_json_keys_and_output_files(tmp_path, millvib_main):
    path, _ = _write("csv", bearing_signal("inner", seed=1), tmp_path)
    nc, png = tmp_path / "an.nc", tmp_path / "an.png"
    r = millvib_main(["analyze", path, "--speed", str(SPEED), "--json", "--out", nc,
                      "--plot", png])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert TOP_KEYS <= set(d)
    assert d["quantity"] == "acceleration" and d["speed_rpm"] == SPEED
    assert set(d["indicators"]) == {"peak", "rms", "crest", "kurtosis"}
    lo, hi = d["band_hz"]
    assert 0 <= lo < hi <= FS / 2
    assert d["lines"] and all(LINE_KEYS <= set(ln) for ln in d["lines"])
    assert {ln["spectrum"] for ln in d["lines"]} == {"direct", "envelope"}
    assert {ln["name"] for ln in d["lines"]} == {"FTF", "BPFO", "BPFI", "BSF", "2xBSF"}
    assert any(s["detected"] for s in d["sidebands"] if s["name"] == "BPFI")
    assert d["severity"]["velocity_rms_mm_s"] > 0 and "guide" in d["severity"]["note"]
    assert set(d["resonance"]) >= {"natural_frequencies_hz", "lines", "speeds"}
    assert png.stat().st_size > 10_000
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert {"amplitude", "envelope_amplitude", "line_snr_db", "kurtosis"} <= set(ds)
        assert ds.attrs["detected"] == ",".join(d["detected"])
        assert ds["line_snr_db"].size == len(d["lines"]) + len(d["sidebands"])


def test_given_band_and_table_output(tmp_path, millvib_main):
    path, _ = _write("csv", bearing_signal("outer", seed=2), tmp_path)
    r = millvib_main(["analyze", path, "--speed", str(SPEED), "--band", "3000", "5000"])
    assert r.code == 0, r.stderr
    assert "band 3000-5000 Hz (given)" in r.stdout
    assert "detected: BPFO" in r.stdout
    assert "ISO 10816-3" in r.stdout and "guide" in r.stdout


def _bad_files(folder):
    x = bearing_signal("outer", seed=0)
    t = np.arange(x.size) / FS
    jitter = t.copy()
    jitter[1000:] += 0.4 / FS  # a jump of 0.4 samples: not a uniform grid
    np.savetxt(folder / "jitter.csv", np.column_stack([jitter, x]), delimiter=",",
               header="time_s,a", comments="", fmt="%.10g")
    y = x.copy()
    y[123] = np.nan
    np.savetxt(folder / "nan.csv", np.column_stack([t, y]), delimiter=",",
               header="time_s,a", comments="", fmt="%.10g")
    n = int(0.2 * FS)
    np.savetxt(folder / "short.csv", np.column_stack([t[:n], x[:n]]), delimiter=",",
               header="time_s,a", comments="", fmt="%.10g")
    np.savetxt(folder / "notime.csv", x[:, None], header="a", comments="", fmt="%.10g")
    np.save(folder / "rec.npy", x)


BAD = [
    (["jitter.csv"], "not uniformly sampled"),
    (["nan.csv"], "NaN"),
    (["short.csv"], "too short"),
    (["rec.npy", "--fs", "1000"], "--fs = 1000 Hz: too low"),
    (["nan.csv", "--column", "nope"], "--column = 'nope'"),
    (["rec.npy"], "give --fs"),
    (["notime.csv"], "--fs"),
    (["missing.csv"], "does not exist"),
    (["rec.xls"], "unknown format"),
    (["rec.mat"], "not a readable MATLAB file"),
    (["rec.npy", "--fs", "25600", "--quantity", "jerk"], "--quantity = 'jerk'"),
    (["rec.npy", "--fs", "25600", "--band", "100", "90000"], "--band = 100 90000"),
    (["rec.npy", "--fs", "25600", "--components", "outer,axle"], "--components"),
    (["rec.npy", "--fs", "25600", "--harmonics", "1"], "--harmonics = 1"),
    (["rec.npy", "--fs", "-5"], "--fs"),
]


@pytest.mark.parametrize(("args", "needle"), BAD, ids=[b[1] for b in BAD])
def test_bad_input_is_one_line_and_status_2(args, needle, tmp_path, millvib_main):
    _bad_files(tmp_path)
    (tmp_path / "rec.mat").write_text("x")
    (tmp_path / "rec.xls").write_text("x")
    argv = ["analyze", str(tmp_path / args[0]), *args[1:]]
    if "--speed" not in argv:
        argv += ["--speed", str(SPEED)]
    r = millvib_main(argv)
    assert r.code == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ")
    assert needle in lines[0], lines[0]
    assert "Traceback" not in r.stderr


def test_missing_speed_for_a_plain_recording(tmp_path, millvib_main):
    _bad_files(tmp_path)
    r = millvib_main(["analyze", str(tmp_path / "rec.npy"), "--fs", str(FS)])
    assert r.code == 2
    assert "--speed: required" in r.stderr


def test_config_gives_the_users_bearing(tmp_path, millvib_main):
    """A config with 30 rollers: BPFO = 30 * FTF (hand formula) in the lines searched (at the
    stated speed: --speed-tolerance 0)."""
    cfg = tmp_path / "mill.toml"
    cfg.write_text("[bearing]\nrollers = 30\n")
    path, _ = _write("npy", bearing_signal("healthy", seed=0), tmp_path)
    r = millvib_main(["analyze", path, "--fs", str(FS), "--speed", str(SPEED), "--config",
                      cfg, "--json", "--speed-tolerance", "0"])
    assert r.code == 0, r.stderr
    lf = json.loads(r.stdout)["line_frequencies_hz"]
    assert lf["BPFO"] == pytest.approx(30 * lf["FTF"])
    assert lf["BPFI"] == pytest.approx(30 * (SPEED / 60 - lf["FTF"]))


def test_installed_command_reports_one_line(tmp_path):
    """The console script itself (when installed): one line, status 2, no traceback."""
    import subprocess

    from console_script import MILLVIB

    exe = MILLVIB
    if exe is None:
        pytest.skip("millvib console script not on PATH")
    np.save(tmp_path / "rec.npy", np.zeros(100))
    proc = subprocess.run([exe, "analyze", str(tmp_path / "rec.npy"), "--speed", "1200"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "give --fs" in proc.stderr
    assert "Traceback" not in proc.stderr
