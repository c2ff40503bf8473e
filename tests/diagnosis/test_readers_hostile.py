"""Recordings as a hostile or unlucky user brings them: every class of bad file ends in one
line naming the file (status 2, no traceback) or is read correctly, never silently wrong."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from wav_bytes import rf64_bytes, wav_bytes, write

import millvib
from millvib.diagnosis.signals import read_recording
from millvib.errors import MillvibError, ParameterError
from millvib.io import SCHEMA_VERSION, write_dataset

FS, SPEED = 25600.0, 1200.0


def _x(n=30720, seed=0):
    rng = np.random.default_rng(seed)
    return np.round(rng.normal(size=n), 6)


def _one_line(r, needle):
    assert r.code == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert needle in lines[0], lines[0]
    return lines[0]


# ------------------------------------------------------------------------ WAV headers

@pytest.mark.parametrize(("field", "needle"), [("rate", "a sampling rate of 0 Hz"),
                                               ("channels", "0 channels")])
def test_wav_header_with_zero_rate_or_channels(field, needle, tmp_path, millvib_main):
    data = (1000 * _x(2000)).astype("<i2").tobytes()
    raw = bytearray(wav_bytes(data, rate=int(FS)))
    offset = {"rate": 24, "channels": 22}[field]
    raw[offset:offset + (4 if field == "rate" else 2)] = bytes(4 if field == "rate" else 2)
    p = write(tmp_path / "rec.wav", bytes(raw))
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--scale", "1"]),
              f"rec.wav: not a readable WAV file ({'its header gives ' + needle})")


def test_wav_shorter_than_its_header_is_read_with_a_note(tmp_path):
    counts = (1000 * _x(4000)).astype("<i2")
    p = write(tmp_path / "cut.wav", wav_bytes(counts.tobytes(), claimed=2 * 10000))
    rec = read_recording(p, scale=1.0)
    np.testing.assert_array_equal(rec.values, counts.astype(float))
    assert any("claims 10000 samples" in n and "holds 4000" in n for n in rec.notes)


def test_wav_claiming_8_tb_reads_only_what_is_there(tmp_path):
    counts = (1000 * _x(3000)).astype("<i2")
    p = write(tmp_path / "huge.wav", rf64_bytes(counts.tobytes(), claimed=8 * 10**12))
    rec = read_recording(p, units="g")
    assert rec.values.size == 3000
    assert any("claims 4e+12" in n or "claims 4000000000000" in n for n in rec.notes)


def test_a_file_that_really_is_huge_is_refused_before_reading(tmp_path, millvib_main):
    """A sparse file of 16 GiB: the size is checked from the header, no sample is read."""
    p = write(tmp_path / "big.wav", rf64_bytes(b"", claimed=2**34))
    try:
        os.truncate(p, p.stat().st_size + 2**34)
    except OSError:
        pytest.skip("the file system cannot hold a sparse 16 GiB file")
    line = _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--units", "g"]),
                     "more than the limit of 5e+07 (--max-samples")
    assert "8.59e+09 samples" in line


@pytest.mark.parametrize("name", ["rec.wav", "rec.npy", "rec.csv", "rec.mat", "rec.nc"])
def test_a_link_to_dev_zero_is_refused(name, tmp_path, millvib_main):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero on this system")
    link = tmp_path / name
    link.symlink_to("/dev/zero")
    _one_line(millvib_main(["analyze", link, "--speed", SPEED, "--fs", FS]),
              f"{name}: is a device, not a recording file")


# ------------------------------------------------------------------------ .npy

def test_a_1e8_sample_npy_is_refused_without_reading_it(tmp_path, millvib_main):
    p = tmp_path / "long.npy"
    big = np.lib.format.open_memmap(p, mode="w+", dtype=np.float64, shape=(10**8,))
    del big  # a sparse file: nothing of it is ever read
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--fs", FS]),
              "about 1e+08 samples, more than the limit of 5e+07 (--max-samples")
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--fs", FS, "--max-samples",
                            "1000000"]), "more than the limit of 1e+06")


def test_npz_named_npy(tmp_path, millvib_main):
    p = tmp_path / "rec.npy"
    with p.open("wb") as fh:
        np.savez(fh, acc=_x(), speed=np.ones(3))
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--fs", FS]),
              "rec.npy: is an .npz archive (arrays acc, speed) named .npy")


def test_complex_and_object_npy(tmp_path, millvib_main):
    p = tmp_path / "z.npy"
    np.save(p, _x() + 1j * _x(seed=1))
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--fs", FS]),
              "z.npy: holds complex numbers (complex128); a vibration signal is real")
    with pytest.raises(MillvibError, match="complex"):
        millvib.analyze(_x() + 1j * _x(seed=1), FS, SPEED)
    p = tmp_path / "o.npy"
    np.save(p, np.array([1, "a"], dtype=object), allow_pickle=True)
    _one_line(millvib_main(["analyze", p, "--speed", SPEED, "--fs", FS]),
              "holds Python objects")


# ------------------------------------------------------------------------ text

def _rows(x, fs=FS, time_scale=1.0):
    t = np.arange(x.size) / fs * time_scale
    return [f"{ti:.10g},{xi:.6f}" for ti, xi in zip(t, x, strict=True)]


def test_latin1_and_utf16_text_are_decoded(tmp_path):
    x = _x(2000)
    text = "time_s,accélération [m/s²]\n" + "\n".join(_rows(x)) + "\n"
    for encoding, note in [("latin-1", "Latin-1"), ("utf-16", "UTF-16"),
                           ("utf-16-le", "UTF-16")]:
        p = tmp_path / f"{encoding}.csv"
        p.write_bytes(text.encode(encoding))
        rec = read_recording(p)
        assert rec.column == "accélération [m/s²]"
        np.testing.assert_array_equal(rec.values, x)
        assert rec.fs_hz == pytest.approx(FS, rel=1e-9)
        assert any(note in n for n in rec.notes), rec.notes


def test_binary_data_is_not_text(tmp_path, millvib_main):
    p = tmp_path / "bin.csv"
    p.write_bytes(bytes(range(256)) * 10)
    _one_line(millvib_main(["analyze", p, "--speed", SPEED]), "bin.csv: not a text file")


def test_utf8_bom_keeps_the_time_column_a_time_column(tmp_path):
    x = _x(2000)
    p = tmp_path / "bom.csv"
    p.write_bytes(("\ufefftime_s,a\n" + "\n".join(_rows(x))).encode("utf-8"))
    rec = read_recording(p)
    assert rec.column == "a" and rec.fs_hz == pytest.approx(FS, rel=1e-9)
    np.testing.assert_array_equal(rec.values, x)


def test_decimal_commas(tmp_path, millvib_main):
    x = _x(2000)
    t = np.arange(x.size) / FS
    p = tmp_path / "eu.csv"
    p.write_text("time_s;a\n" + "\n".join(f"{ti:.10f};{xi:.6f}".replace(".", ",")
                                          for ti, xi in zip(t, x, strict=True)))
    rec = read_recording(p)
    np.testing.assert_array_equal(rec.values, x)
    assert rec.fs_hz == pytest.approx(FS, rel=1e-6)
    q = tmp_path / "eu-comma.csv"  # decimal commas and comma separators: ambiguous
    q.write_text("time_s,a\n" + "\n".join(f"{ti:.10f},{xi:.6f}".replace(".", ",")
                                          for ti, xi in zip(t, x, strict=True)))
    _one_line(millvib_main(["analyze", q, "--speed", SPEED]),
              "eu-comma.csv: line 2 holds 4 ','-separated fields but the header names 2 "
              "column(s) (decimal commas need columns separated by ';' or tabs)")


def test_time_in_milliseconds(tmp_path, millvib_main):
    x = _x()
    for header in ("time_ms", "time [ms]", "Time (ms)"):
        p = tmp_path / "ms.csv"
        p.write_text(f"{header},a\n" + "\n".join(_rows(x, time_scale=1e3)))
        rec = read_recording(p)
        assert rec.fs_hz == pytest.approx(FS, rel=1e-6), header
    p = tmp_path / "bare.csv"
    p.write_text("time,a\n" + "\n".join(_rows(x, time_scale=1e3)))
    line = _one_line(millvib_main(["analyze", p, "--speed", SPEED]),
                     "time column 'time': its steps give 25.6 Hz if they are seconds")
    assert "name the column 'time_ms' (25600 Hz)" in line and "too low" not in line


def test_comment_lines_before_the_header(tmp_path):
    x = _x(2000)
    p = tmp_path / "c.csv"
    p.write_text("# logger 7, channel 2\n# units: m/s^2\n\ntime_s,a\n" + "\n".join(_rows(x)))
    rec = read_recording(p)
    np.testing.assert_array_equal(rec.values, x)


def test_text_size_is_estimated_before_reading(tmp_path):
    p = tmp_path / "long.csv"
    p.write_text("time_s,a\n" + "\n".join(_rows(_x(20000))))
    with pytest.raises(MillvibError, match=r"estimated from its size\): about \d+ samples") as e:
        read_recording(p, max_samples=5000)
    estimate = int(str(e.value).split("about ")[1].split()[0])
    assert estimate == pytest.approx(20000, rel=0.05)  # the rows written


# ------------------------------------------------------------------------ dead channels

@pytest.mark.parametrize("value", [0.0, 3.2])
def test_dead_channel_is_no_signal(value, tmp_path, millvib_main):
    p = tmp_path / "dead.csv"
    p.write_text("time_s,a\n" + "\n".join(_rows(np.full(30720, value))))
    _one_line(millvib_main(["analyze", p, "--speed", SPEED]),
              f"dead.csv, column 'a': no signal: all 30720 samples are {value:g}")
    with pytest.raises(MillvibError, match="no signal"):
        millvib.analyze(np.full(30720, value), FS, SPEED)


# ------------------------------------------------------------------------ NetCDF, zarr

def _runup_layout(path):
    """The layout of a 'millvib runup --out' file (variables over time, the run-up marker),
    written by millvib's writer so that it carries the marker and checksum readers check."""
    n = 30720
    t = np.arange(n) / FS
    speed = 600.0 + 600.0 * t / t[-1]
    ds = xr.Dataset({"a2": ("time", _x(n), {"units": "m/s^2"}),
                     "speed_rpm": ("time", speed, {"units": "r/min"})},
                    coords={"time": ("time", t, {"units": "s"})},
                    attrs={"millvib_schema_version": SCHEMA_VERSION, "millvib_kind": "runup",
                           "profile_time_s": [0.0, t[-1]],
                           "profile_speed_rpm": [600.0, 1200.0],
                           "operation.speed_rpm": 100.0, "settle_s": 0.3})
    write_dataset(ds, path)
    return path, speed


def test_a_runup_file_is_not_a_steady_run(tmp_path, millvib_main):
    p, speed = _runup_layout(tmp_path / "ru.nc")
    line = _one_line(millvib_main(["analyze", p]), "ru.nc: a run-up ('millvib runup --out'; "
                                                   "speed 600-1200 r/min), not a steady run")
    assert "--speed-column speed_rpm" in line
    rec = read_recording(p, skip_columns=("speed_rpm",))
    assert rec.values.size == 30720 and rec.speed_rpm is None and rec.start_s == 0.0
    from millvib.diagnosis.signals import read_text_column

    np.testing.assert_array_equal(read_text_column(p, "speed_rpm", "--speed-column"), speed)


def _foreign(path, engine):
    x = _x(4096)
    ds = xr.Dataset({"acc": ("t", x, {"units": "m/s^2"}), "temp": ("k", np.ones(3))},
                    coords={"t": ("t", np.arange(x.size) / 10000.0, {"units": "s"})})
    if engine == "zarr":
        ds.to_zarr(path, mode="w", consolidated=False)
    else:
        ds.to_netcdf(path, engine=engine)
    return path, x


@pytest.mark.parametrize(("name", "engine", "what"), [
    ("f.nc", "h5netcdf", "a NetCDF-4 file"), ("f3.nc", "scipy", "a NetCDF-3 (classic) file"),
    ("f.zarr", "zarr", "a zarr store")])
def test_a_foreign_netcdf_or_zarr(name, engine, what, tmp_path, millvib_main):
    p, x = _foreign(tmp_path / name, engine)
    line = _one_line(millvib_main(["analyze", p, "--speed", SPEED]),
                     f"{name}: {what} that millvib did not write")
    assert "acc (t: 4096)" in line and "--column NAME" in line
    assert "schema version" not in line and "damaged" not in line
    rec = read_recording(p, column="acc")  # its coordinate t in s gives the rate
    np.testing.assert_array_equal(rec.values, x)
    assert rec.fs_hz == pytest.approx(10000.0) and rec.quantity == "acceleration"
    # the Python API names the argument by its key; the command line by its flag (above)
    with pytest.raises(ParameterError, match=r"^column = 'nope': no such variable .* acc \(t") \
            as err:
        read_recording(p, column="nope")
    assert err.value.key == "column" and "--" not in str(err.value)
    r = millvib_main(["plot", p, "--out", tmp_path / "f.png"])
    assert r.code == 2 and "schema version None" not in r.stderr
    assert "damaged" not in r.stderr
    expected = ("NetCDF-3 (classic) file, not a result file" if engine == "scipy"
                else "not a result file millvib wrote")
    assert expected in r.stderr, r.stderr


def test_foreign_without_time_coordinate_needs_fs(tmp_path):
    p = tmp_path / "plain.nc"
    xr.Dataset({"acc": ("n", _x(4096))}).to_netcdf(p, engine="h5netcdf")
    with pytest.raises(MillvibError, match=r"no time coordinate in s or ms; give the sampling "
                                           r"rate with fs HZ"):
        read_recording(p, column="acc")
    assert read_recording(p, column="acc", fs_hz=5000.0).fs_hz == 5000.0


def test_output_json_carries_the_reader_notes(tmp_path, millvib_main):
    counts = (3000 * _x(40000)).astype("<i2")
    p = write(tmp_path / "cut.wav", wav_bytes(counts.tobytes(), rate=int(FS),
                                              claimed=2 * 50000))
    r = millvib_main(["analyze", p, "--speed", SPEED, "--units", "mm/s", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["quantity"] == "velocity"
    assert any("claims 50000 samples" in n for n in d["notes"])


def test_a_runup_file_is_analysed_as_a_runup_with_its_speed(tmp_path, millvib_main):
    p, _ = _runup_layout(tmp_path / "ru.nc")
    r = millvib_main(["analyze", p, "--speed-column", "speed_rpm", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["speed_range_rpm"] == pytest.approx([600.0, 1200.0])
    assert d["revolutions"] == pytest.approx(0.5 * (10 + 20) * 1.2, rel=1e-3)  # mean 15 Hz


@pytest.mark.slow
def test_a_real_runup_file(tmp_path, millvib_main):
    p = tmp_path / "ru.nc"
    r = millvib_main(["runup", "--from-rpm", "600", "--to-rpm", "1200", "--ramp-s", "1",
                      "--hold-before", "0.1", "--out", p, "--json"])
    assert r.code == 0, r.stderr
    _one_line(millvib_main(["analyze", p]), "not a steady run")
    r = millvib_main(["analyze", p, "--speed-column", "speed_rpm", "--json"])
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["speed_range_rpm"] == pytest.approx([600.0, 1200.0])


def test_the_api_names_its_arguments(tmp_path):
    p = tmp_path / "rec.npy"
    np.save(p, _x())
    with pytest.raises(MillvibError, match=r"give fs HZ"):
        millvib.analyze(p, speed_rpm=SPEED)
    with pytest.raises(MillvibError, match=r"max_samples = 10: allowed a whole number"):
        read_recording(p, fs_hz=FS, max_samples=10, names={"max_samples": "max_samples"})


def test_a_column_number_may_be_a_number(tmp_path):
    p = tmp_path / "two.npy"
    np.save(p, np.column_stack([_x(), _x(seed=1)]))
    np.testing.assert_array_equal(read_recording(p, column=1, fs_hz=FS).values, _x(seed=1))
    with pytest.raises(MillvibError, match=r"column = 2.5: must be a name"):
        read_recording(p, column=2.5, fs_hz=FS, names={"column": "column"})  # type: ignore
