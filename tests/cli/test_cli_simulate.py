"""``millvib simulate``: JSON summary, NetCDF result file and figure; refused outputs."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from millvib.cli import main

#: The module (the package attribute ``millvib.simulate`` is the function of that name).
SIMULATE_MODULE = importlib.import_module("millvib.simulate")

#: A short run: de3 at 1000 r/min, 0.06 s of which the first 0.02 s are discarded.
RUN = ["simulate", "--speed", "1000", "--severity", "de3", "--duration", "0.06",
       "--settle", "0.02", "--json"]


def _must_not_run(*args, **kwargs):
    raise AssertionError("simulate() was called although the output cannot be written")


@pytest.fixture(scope="module")
def simulated(tmp_path_factory, millvib_cli):
    folder = tmp_path_factory.mktemp("run")
    nc, png = folder / "run.nc", folder / "run.png"
    result = millvib_cli([*RUN, "--out", str(nc), "--plot", str(png)])
    return result, nc, png


def test_simulate_exits_0_without_traceback(simulated):
    result, _, _ = simulated
    assert result.code == 0, result.stderr
    assert "Traceback" not in result.stderr


def test_simulate_json_summary(simulated):
    result, _, _ = simulated
    data = json.loads(result.stdout)
    for key in ("speed_rpm", "severity", "dt_s", "duration_s", "settle_s", "x2_p2p_m",
                "a2_rms_m_s2", "peaks"):
        assert key in data, key
    assert data["speed_rpm"] == 1000.0
    assert data["severity"] == "de3"
    dt = data["dt_s"]
    assert 0 < dt <= 0.06 / 100
    # The grid holds whole steps: duration and settle within one step of those asked for.
    assert data["duration_s"] == pytest.approx(0.06, abs=dt)
    assert data["settle_s"] == pytest.approx(0.02, abs=dt)
    assert {"x2_mean_m", "x2_p2p_m", "a2_peak_m_s2", "a2_rms_m_s2", "a2_crest",
            "a2_kurtosis"} <= set(data)
    assert "displacement" not in data and "acceleration" not in data  # one name each
    assert data["x2_p2p_m"] > 0
    assert data["a2_crest"] == pytest.approx(data["a2_peak_m_s2"] / data["a2_rms_m_s2"],
                                             rel=1e-12)
    assert data["peaks"], "no spectral peaks reported"
    for peak in data["peaks"]:
        assert set(peak) == {"frequency_hz", "amplitude_m", "label"}
        assert isinstance(peak["label"], str)
        assert peak["frequency_hz"] > 0 and peak["amplitude_m"] > 0
    amplitudes = [p["amplitude_m"] for p in data["peaks"]]
    assert amplitudes == sorted(amplitudes, reverse=True)


def test_simulate_netcdf_file(simulated):
    import xarray as xr

    result, nc, _ = simulated
    data = json.loads(result.stdout)
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        t = ds["time"].values
        assert t[0] == 0.0
        assert np.diff(t) == pytest.approx(np.full(t.size - 1, data["dt_s"]), rel=1e-9)
        assert t[-1] == pytest.approx(data["duration_s"], rel=1e-12)
        for name in ("x1", "x2", "x3", "a2", "bearing_force"):
            var = ds[name]
            assert var.dims == ("time",)
            assert var.attrs.get("units"), name
            assert var.attrs.get("long_name"), name
            assert np.all(np.isfinite(var.values)), name
        assert ds["x2"].attrs["units"] == "m"
        assert ds["bearing_force"].attrs["units"] == "N"
        # Starts from rest (the accelerometer's first sample: its filter reads the first
        # 0.45 ms of the run, so it is not exactly the zero state).
        x2 = ds["x2"].values
        assert abs(x2[0]) < 1e-6 * np.max(np.abs(x2))
        attrs = ds.attrs
        assert attrs["operation.speed_rpm"] == 1000.0
        assert attrs["fault.label"] == "de3"
        assert attrs["fault.outer_width_mm"] == 3.0
        assert attrs["bearing.rollers"] == 42
        assert attrs["mill.m1"] == 7.59e4
        assert attrs["formulation"] == "paper"
        params = json.loads(attrs["parameters_json"])
        assert params["operation"]["speed_rpm"] == 1000.0
        assert params["fault"]["inner_axial_mm"] == 10.0
        # The file's steady window gives the JSON's peak-to-peak.
        n_settle = round(data["settle_s"] / data["dt_s"])
        steady = ds["x2"].values[n_settle : t.size - 1]
        assert float(steady.max() - steady.min()) == pytest.approx(
            data["x2_p2p_m"], rel=1e-12)


def test_simulate_figure(simulated):
    _, _, png = simulated
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unwritable_out_fails_before_computing(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(SIMULATE_MODULE, "simulate", _must_not_run)
    target = tmp_path / "no_such_folder" / "run.nc"
    code = main([*RUN, "--out", str(target)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 1 and "--out" in lines[0]
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_unwritable_out_console_script(tmp_path, millvib_cli):
    target = tmp_path / "no_such_folder" / "run.nc"
    result = millvib_cli([*RUN, "--out", str(target)])
    assert result.code == 2
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and "--out" in lines[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("option", "name"),
    [("--out", "run.txt"), ("--plot", "missing/run.png")],
)
def test_other_refused_outputs(tmp_path, monkeypatch, capsys, option, name):
    monkeypatch.setattr(SIMULATE_MODULE, "simulate", _must_not_run)
    code = main([*RUN, option, str(tmp_path / name)])
    err = capsys.readouterr().err
    assert code == 2
    assert option in err
    assert list(tmp_path.iterdir()) == []


def test_settle_longer_than_duration_is_refused(capsys):
    code = main(["simulate", "--duration", "0.1", "--settle", "0.2"])
    err = capsys.readouterr().err
    assert code == 2
    assert "settle" in err
