"""Units of recorded values: ``--units`` beside ``--scale``, counts that need one of them,
and the severity computed from the SI values only."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from wav_bytes import wav_bytes, write

import millvib
from millvib.diagnosis.signals import read_recording, resolve_units
from millvib.errors import MillvibError, ParameterError

FS, SPEED = 25600.0, 1200.0


@pytest.mark.parametrize(("unit", "quantity", "factor"), [
    ("g", "acceleration", 9.80665),          # standard gravity, exact by definition
    ("mg", "acceleration", 9.80665e-3),
    ("m/s2", "acceleration", 1.0), ("m/s^2", "acceleration", 1.0),
    ("mm/s", "velocity", 1e-3), ("in/s", "velocity", 0.0254), ("ips", "velocity", 0.0254),
    ("um", "displacement", 1e-6), ("µm", "displacement", 1e-6),
    ("mil", "displacement", 25.4e-6), ("in", "displacement", 0.0254),
    ("MM/S", "velocity", 1e-3),
])
def test_unit_table(unit, quantity, factor):
    q, f = resolve_units(unit)
    assert q == quantity
    assert f == pytest.approx(factor, rel=1e-15)


def test_unknown_unit_is_refused_with_the_list():
    with pytest.raises(ParameterError, match=r"^units = 'furlong': unknown unit; allowed: "
                                           r"acceleration g, mg, m/s2, .*"
                                           r"displacement m, mm, um, in, mil$"):
        resolve_units("furlong")


def _csv(path, x, header="time_s,v"):
    t = np.arange(x.size) / FS
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", header=header, comments="",
               fmt="%.12g")
    return path


def _sine(amplitude, f_hz=200.0, n=30720):
    return amplitude * np.sin(2 * np.pi * f_hz * np.arange(n) / FS)


def test_values_are_converted_to_si_and_the_unit_gives_the_quantity(tmp_path):
    x = _sine(0.5)
    p = _csv(tmp_path / "g.csv", x)
    rec = read_recording(p, units="g")
    assert rec.quantity == "acceleration"
    np.testing.assert_allclose(rec.values, 9.80665 * np.loadtxt(p, delimiter=",",
                                                                 skiprows=1)[:, 1], rtol=1e-15)
    rec = read_recording(p, units="mm/s", scale=2.0)  # value * scale in units
    assert rec.quantity == "velocity"
    np.testing.assert_allclose(rec.values, 2.0 * 1e-3 * np.loadtxt(p, delimiter=",",
                                                                   skiprows=1)[:, 1],
                               rtol=1e-15)


@pytest.mark.parametrize(("unit", "velocity_rms_mm_s"), [
    # a 200 Hz sine of amplitude 3 in the unit: RMS velocity by hand (Parseval, 240 periods)
    ("mm/s", 3.0 / math.sqrt(2)),
    ("in/s", 3.0 * 25.4 / math.sqrt(2)),
    ("g", 1e3 * 3.0 * 9.80665 / (2 * math.pi * 200.0) / math.sqrt(2)),
    ("um", 1e-3 * 3.0 * (2 * math.pi * 200.0) / math.sqrt(2)),
])
def test_severity_is_computed_from_the_si_values(unit, velocity_rms_mm_s, tmp_path):
    p = _csv(tmp_path / "rec.csv", _sine(3.0))
    result = millvib.analyze(p, speed_rpm=SPEED, units=unit)
    d = result.to_dict()
    assert d["quantity"] == resolve_units(unit)[0]
    assert d["severity"]["velocity_rms_mm_s"] == pytest.approx(velocity_rms_mm_s, rel=1e-6)


def test_a_contradicting_quantity_is_refused(tmp_path, millvib_main):
    p = _csv(tmp_path / "rec.csv", _sine(1.0))
    r = millvib_main(["analyze", p, "--speed", SPEED, "--units", "mm/s", "--quantity",
                      "acceleration"])
    assert r.code == 2
    assert r.stderr.count("\n") == 1, r.stderr
    assert "--quantity = 'acceleration': contradicts --units = 'mm/s', a unit of velocity" \
        in r.stderr
    with pytest.raises(MillvibError, match=r"quantity = 'displacement': contradicts units"):
        millvib.analyze(p, speed_rpm=SPEED, units="g", quantity="displacement")
    with pytest.raises(MillvibError, match=r"quantity = 'velocity': contradicts units"):
        millvib.analyze(_sine(1.0), FS, SPEED, units="g", quantity="velocity")


def _int16_wav(path, counts):
    return write(path, wav_bytes(np.asarray(counts, dtype="<i2").tobytes(), rate=int(FS)))


def test_wav_counts_without_units_or_scale_are_refused(tmp_path, millvib_main):
    counts = np.round(_sine(12000.0)).astype(np.int16)
    p = _int16_wav(tmp_path / "rec.wav", counts)
    r = millvib_main(["analyze", p, "--speed", SPEED])
    assert r.code == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip()
    assert line.count("\n") == 0
    assert "rec.wav: holds 16-bit integer counts" in line
    assert "--units" in line and "--scale" in line
    with pytest.raises(MillvibError, match=r"integer counts.*units.*scale"):
        millvib.analyze(p, speed_rpm=SPEED)
    with pytest.raises(MillvibError, match=r"integer counts"):
        millvib.analyze(counts, FS, SPEED)  # an array of counts, likewise


def test_wav_counts_with_scale_and_units(tmp_path, millvib_main):
    counts = np.round(_sine(12000.0)).astype(np.int16)
    p = _int16_wav(tmp_path / "rec.wav", counts)
    rec = read_recording(p, scale=1e-4, units="g")
    np.testing.assert_allclose(rec.values, counts.astype(float) * 1e-4 * 9.80665,
                               rtol=4e-16, atol=0)
    assert rec.quantity == "acceleration"
    rec = read_recording(p, units="mm/s")  # one count is one mm/s
    np.testing.assert_allclose(rec.values, counts.astype(float) * 1e-3, rtol=4e-16, atol=0)
    # --scale alone: counts x factor in the default unit (m/s^2)
    r = millvib_main(["analyze", p, "--speed", SPEED, "--scale", "1e-4", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    v = 1e3 * 1e-4 * np.max(np.abs(counts)) / (2 * math.pi * 200.0) / math.sqrt(2)
    assert d["severity"]["velocity_rms_mm_s"] == pytest.approx(v, rel=1e-4)


def test_float_wav_is_taken_as_it_is(tmp_path):
    x = _sine(0.25).astype("<f4")
    p = write(tmp_path / "f.wav", wav_bytes(x.tobytes(), rate=int(FS), bits=32, tag=3))
    rec = read_recording(p)
    np.testing.assert_array_equal(rec.values, x.astype(float))
    assert rec.quantity is None  # the default unit: acceleration unless --quantity says


def test_24_and_8_bit_counts_are_right_justified(tmp_path):
    """A 24-bit sample is a count of -2^23..2^23-1 (not that count times 256), an 8-bit
    one is centred on 128."""
    counts = np.array([-(2**23), -1, 0, 1, 2**23 - 1, 123456] * 20)
    raw = b"".join(int(c).to_bytes(3, "little", signed=True) for c in counts)
    p = write(tmp_path / "24.wav", wav_bytes(raw, bits=24))
    np.testing.assert_array_equal(read_recording(p, scale=1.0).values, counts)
    u8 = np.array([0, 127, 128, 129, 255] * 20, dtype=np.uint8)
    p = write(tmp_path / "8.wav", wav_bytes(u8.tobytes(), bits=8))
    np.testing.assert_array_equal(read_recording(p, scale=1.0).values,
                                  u8.astype(float) - 128)


def test_a_scale_that_overflows_is_refused(tmp_path, millvib_main):
    p = _csv(tmp_path / "rec.csv", _sine(1000.0))
    r = millvib_main(["analyze", p, "--speed", SPEED, "--scale", "1e307"])
    assert r.code == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "--scale = 1e+307: makes samples of" in r.stderr and "infinite" in r.stderr
    with pytest.raises(MillvibError, match="infinite"):
        read_recording(p, scale=1e306, units="g")  # 1000 x 1e306 x 9.8 overflows too
    with pytest.raises(MillvibError, match="scale"):
        read_recording(p, scale="2")  # type: ignore[arg-type]


def test_units_of_a_simulate_file_are_its_own(tmp_path):
    import xarray as xr

    from millvib.io import SCHEMA_VERSION, write_dataset

    x = _sine(1.0)
    ds = xr.Dataset({"a2": ("time", x, {"units": "m/s^2"})},
                    coords={"time": ("time", np.arange(x.size) / FS, {"units": "s"})},
                    attrs={"millvib_schema_version": SCHEMA_VERSION, "settle_s": 0.0,
                           "parameters_json": json.dumps({})})
    p = tmp_path / "run.nc"
    write_dataset(ds, p)
    with pytest.raises(MillvibError, match=r"units = 'g': .* carries its own units"):
        read_recording(p, units="g")
