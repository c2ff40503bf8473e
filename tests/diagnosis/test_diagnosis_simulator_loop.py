"""Closing the loop: a run of ``millvib simulate`` analysed by ``millvib analyze``.

The result file's time coordinate gives the sampling rate (the integration rate), its
attributes the speed, bearing and mill, and only the steady window is analysed. 1000 r/min,
1.6 s simulated with the first 0.3 s discarded: 1.3 s, 21 revolutions and 10.2 cage
periods, the shortest record the analysis accepts with every component searched.

What the noise-free simulation shows (kept here as tests): the compound run gives both races
straight from the file. The outer-only run gives BPFO, but the model also produces steady,
very faint lines (64-98 dB below the largest line, unchanged when the time step is halved,
so they are the model's and not the integrator's: combinations of BPFO harmonics with a
sustained oscillation near f1 = 122 Hz) and some of them fall in the BPFI and 2xBSF search
windows. A noise-free file has no noise floor for the threshold to refer to, so depending on
the record length these faint lines can pass it. With a sensor noise floor 20 dB below the
signal (white noise of 10 % of the steady a2 RMS added to the file) only the outer race is
detected. In the compound run with that noise floor the outer race is still clear; the
model's inner-race lines then lie in the low-frequency forced response of the mill (below
2.5 kHz, shown by the direct spectrum) rather than in a band that the pit impacts ring, so
the squared envelope spectrum of the kurtogram's band, which alone decides a race, does not
show them: the direct spectrum supports a call and never makes one alone.

A simulation file is analysed without cepstral prewhitening (``--separation auto``): the
model's rollers do not slip, so its fault lines are strictly periodic and prewhitening would
take them out with the shaft's.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from millvib.analysis.spectrum import amplitude_spectrum
from millvib.io import write_dataset

#: Sampled at 80 kHz (a fixed --dt), as a sensor would be: the default output grid (27.5 kHz,
#: set by the highest natural period) folds the outer-pit impact harmonics near 28 kHz back to
#: about 47 dB below BPFO, into the BPFI search windows.
RUN = ["--speed", "1000", "--duration", "1.6", "--settle", "0.3", "--dt", "1.25e-5"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory, millvib_main):
    folder = tmp_path_factory.mktemp("loop")
    files = {"compound": folder / "de3.nc", "outer": folder / "outer.nc"}
    for args, path in ((["--severity", "de3"], files["compound"]),
                       (["--outer-width", "3", "--inner-axes", "0", "0"], files["outer"])):
        r = millvib_main(["simulate", *RUN, *args, "--out", path])
        assert r.code == 0, r.stderr
    return files


def _analyze(millvib_main, path):
    r = millvib_main(["analyze", path, "--json"])
    assert r.code == 0, r.stderr
    return json.loads(r.stdout)


def test_compound_fault_shows_both_races(runs, millvib_main):
    d = _analyze(millvib_main, runs["compound"])
    assert "BPFO" in d["detected"] and "BPFI" in d["detected"]
    assert d["speed_rpm"] == 1000.0
    assert d["duration_s"] == pytest.approx(1.3, abs=1e-3)
    # The inner pit turns with the roll through the load zone: shaft sidebands of BPFI.
    assert any(s["detected"] for s in d["sidebands"] if s["name"] == "BPFI")


def test_outer_only_fault_shows_the_outer_race_far_above_anything_else(runs, millvib_main):
    d = _analyze(millvib_main, runs["outer"])
    assert "BPFO" in d["detected"]
    direct = [ln for ln in d["lines"] if ln["spectrum"] == "direct"]
    bpfo = next(ln for ln in direct if ln["name"] == "BPFO" and ln["harmonic"] == 1)
    for ln in direct:
        if ln["name"] in ("BPFI", "2xBSF") and ln["amplitude"] > 0:
            assert 20 * np.log10(bpfo["amplitude"] / ln["amplitude"]) > 50, ln


def _with_sensor_noise(path, folder, seed):
    """The run with white noise of 10 % of the steady a2 RMS added to a2 (a sensor floor
    20 dB below the signal), written beside it in the same layout."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    a = ds["a2"].values
    rms = float(np.std(a[ds["time"].values >= float(ds.attrs["settle_s"]) - 1e-12]))
    noisy = a + 0.1 * rms * np.random.default_rng(seed).standard_normal(a.size)
    ds["a2"] = ("time", noisy, ds["a2"].attrs)
    out = folder / f"noisy-{path.stem}-{seed}.nc"
    write_dataset(ds, out)  # a new checksum for the changed data
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_with_a_sensor_noise_floor_outer_only_gives_only_the_outer_race(
        runs, millvib_main, tmp_path, seed):
    assert _analyze(millvib_main, _with_sensor_noise(runs["outer"], tmp_path, seed))[
        "detected"] == ["BPFO"]
    both = _analyze(millvib_main, _with_sensor_noise(runs["compound"], tmp_path, seed))
    assert both["detected"] == ["BPFO"]
    bpfi = next(c for c in both["components"] if c["line"] == "BPFI")
    assert bpfi["direct_harmonics"][:2] == [1, 2]  # the support the direct spectrum gives


def test_a_simulation_file_is_analysed_without_prewhitening(runs, millvib_main, tmp_path):
    """Prewhitened, the strictly periodic model fault (with the sensor noise floor) is gone
    with the shaft's lines; the automatic choice leaves it in."""
    noisy = _with_sensor_noise(runs["outer"], tmp_path, 0)
    assert _analyze(millvib_main, noisy)["separation"] == "none"
    r = millvib_main(["analyze", noisy, "--json", "--separation", "cepstral"])
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["detected"] == []


def test_simulate_keeps_the_acceleration_spectrum(runs):
    with xr.open_dataset(runs["outer"], engine="h5netcdf") as ds:
        assert ds["a2_amplitude"].attrs["units"] == "m/s^2"
        assert ds["a2_amplitude"].dims == ("frequency",)
        t = ds["time"].values
        steady = ds["a2"].values[t >= float(ds.attrs["settle_s"]) - 1e-12]
        _f, a = amplitude_spectrum(steady[: int(ds.attrs["window_s"] / ds.attrs["dt_s"] + 0.5)],
                                  float(ds.attrs["dt_s"]), float(ds["frequency"].values[-1]))
        np.testing.assert_allclose(ds["a2_amplitude"].values, a, rtol=1e-9, atol=1e-12)


def test_displacement_column_of_a_run(runs, millvib_main):
    """``--column x2`` analyses the work-roll displacement; its unit (m) says the quantity."""
    r = millvib_main(["analyze", runs["outer"], "--column", "x2", "--json"])
    assert r.code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["quantity"] == "displacement" and "BPFO" in d["detected"]
    bad = millvib_main(["analyze", runs["outer"], "--column", "x2", "--quantity",
                        "acceleration"])
    assert bad.code == 2 and "--quantity = 'acceleration'" in bad.stderr
    assert "holds displacement" in bad.stderr
