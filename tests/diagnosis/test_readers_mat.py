"""MATLAB files: the CWRU originals as users download them, and files written here with
scipy.io.savemat (v5) and h5py (v7.3, HDF5 with MATLAB's 512-byte header)."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io

from millvib.diagnosis.signals import read_recording
from millvib.errors import MillvibError, ParameterError

REAL = Path(__file__).resolve().parents[2] / ".." / "shared" / "realdata"
ORIGINALS = [("105", "cwru_105_inner.npy", 1797.0), ("130", "cwru_130_outer.npy", 1796.0)]


@pytest.mark.parametrize(("record", "npy", "rpm"), ORIGINALS)
def test_cwru_originals(record, npy, rpm):
    mat = REAL / "mat" / f"{record}.mat"
    if not mat.exists() or not (REAL / npy).exists():
        pytest.skip(f"{mat} and {REAL / npy} absent (the real recordings are not in this "
                    "clone)")
    rec = read_recording(mat, fs_hz=12000.0, units="g")
    assert rec.column == f"X{record}_DE_time"  # the drive-end channel by default
    assert rec.speed_rpm == rpm  # from the variable X<record>RPM
    assert rec.quantity == "acceleration" and rec.fs_hz == 12000.0
    # The data set's own float32 copy of the first 120000 drive-end samples (in g).
    ref = np.load(REAL / npy).astype(float)
    np.testing.assert_allclose(rec.values[: ref.size] / 9.80665, ref, rtol=1e-7, atol=1e-7)
    fan = read_recording(mat, column=f"X{record}_FE_time", fs_hz=12000.0, units="g")
    assert fan.values.size == rec.values.size and not np.array_equal(fan.values, rec.values)


def test_cwru_original_through_the_command(millvib_main):
    mat = REAL / "mat" / "105.mat"
    if not mat.exists():
        pytest.skip(f"{mat} absent (the real recordings are not in this clone)")
    r = millvib_main(["analyze", mat, "--fs", "12000", "--units", "g", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["speed_rpm"] == 1797.0 and d["quantity"] == "acceleration"
    assert any("X105RPM" in n for n in d["notes"])
    r = millvib_main(["analyze", mat, "--units", "g"])
    assert r.code == 2 and "give --fs HZ" in r.stderr and r.stderr.count("\n") == 1


def _signal(n=4096, seed=0):
    return np.random.default_rng(seed).normal(size=n)


def test_v5_one_vector_with_fs_and_speed(tmp_path):
    x = _signal()
    p = tmp_path / "rec.mat"
    scipy.io.savemat(p, {"acc": x[:, None], "Fs": 20000.0, "shaftRPM": 1450.0,
                         "label": "test"})
    rec = read_recording(p)
    np.testing.assert_array_equal(rec.values, x)
    assert rec.fs_hz == 20000.0 and rec.speed_rpm == 1450.0 and rec.column == "acc"
    with pytest.raises(ParameterError, match=r"^fs = 10000: contradicts variable 'Fs'") as err:
        read_recording(p, fs_hz=10000.0)
    assert err.value.key == "fs"


def test_v5_several_candidates_are_named(tmp_path):
    p = tmp_path / "two.mat"
    scipy.io.savemat(p, {"a": _signal(), "b": _signal(seed=1), "n": 3.0})
    with pytest.raises(MillvibError, match=r"several signals: a \(1x4096 double\), b "
                                           r"\(1x4096 double\); pick one with column"):
        read_recording(p, fs_hz=1000.0)
    rec = read_recording(p, column="b", fs_hz=1000.0)
    np.testing.assert_array_equal(rec.values, _signal(seed=1))
    with pytest.raises(ParameterError, match=r"^column = 'n': n \(1x1 double\) is not a "
                                             r"numeric vector"):
        read_recording(p, column="n", fs_hz=1000.0)
    with pytest.raises(ParameterError, match=r"^column = 'c': no such variable") as err:
        read_recording(p, column="c", fs_hz=1000.0)
    assert err.value.key == "column"


def test_v5_refusals(tmp_path):
    p = tmp_path / "none.mat"
    scipy.io.savemat(p, {"m": np.ones((30, 30)), "s": "text"})
    with pytest.raises(MillvibError, match="holds no numeric vector"):
        read_recording(p, fs_hz=1000.0)
    p = tmp_path / "counts.mat"
    scipy.io.savemat(p, {"raw": (1000 * _signal()).astype(np.int16)})
    with pytest.raises(MillvibError, match="integer counts"):
        read_recording(p, fs_hz=1000.0)
    assert read_recording(p, fs_hz=1000.0, scale=0.01).values.size == 4096
    p = tmp_path / "complex.mat"
    scipy.io.savemat(p, {"z": _signal() + 1j * _signal(seed=2)})
    with pytest.raises(MillvibError, match="complex"):
        read_recording(p, fs_hz=1000.0)
    p = tmp_path / "nofs.mat"
    scipy.io.savemat(p, {"x": _signal()})
    with pytest.raises(MillvibError, match=r"nofs.mat: a MAT file carries no sampling rate"):
        read_recording(p)


def _v73(path: Path, variables: dict[str, np.ndarray], userblock: bool = True) -> Path:
    """A MATLAB v7.3 file: HDF5 after a 512-byte header, arrays stored transposed
    (MATLAB is column-major), each with its MATLAB_class attribute."""
    with h5py.File(path, "w", userblock_size=512 if userblock else 0) as f:
        for name, value in variables.items():
            arr = np.atleast_2d(np.asarray(value))
            ds = f.create_dataset(name, data=arr.T)
            cls = {"f8": "double", "f4": "single", "i2": "int16"}[arr.dtype.str[1:]]
            ds.attrs["MATLAB_class"] = np.bytes_(cls)
    if userblock:
        header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 ."
        with path.open("r+b") as fh:
            fh.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02" + b"IM")
    return path


@pytest.mark.parametrize("userblock", [True, False])
def test_v73_hdf5(userblock, tmp_path):
    x = _signal(seed=3)
    p = _v73(tmp_path / "rec.mat", {"X001_DE_time": x[:, None], "X001_FE_time": -x[:, None],
                                    "X001RPM": np.array([[1772.0]])}, userblock)
    assert h5py.is_hdf5(p)
    rec = read_recording(p, fs_hz=12000.0)
    assert rec.column == "X001_DE_time" and rec.speed_rpm == 1772.0
    np.testing.assert_array_equal(rec.values, x)
    rec = read_recording(p, column="X001_FE_time", fs_hz=12000.0)
    np.testing.assert_array_equal(rec.values, -x)


def test_v73_size_is_checked_before_reading(tmp_path):
    p = _v73(tmp_path / "big.mat", {"x": _signal(5000)[:, None]})
    with pytest.raises(MillvibError, match=r"about 5000 samples, more than the limit"):
        read_recording(p, fs_hz=1000.0, max_samples=1000)
