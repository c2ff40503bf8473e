"""Order analysis of a run-up (the BPFO line keeps its order while its frequency doubles),
the analysis functions on signals with known answers, profiles and their validation, the
run-up file and figures, and the ``millvib runup`` command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from millvib.errors import MillvibError
from millvib.io import read_dataset, write_dataset
from millvib.parameters import BearingGeometry, CompoundFault, Parameters
from millvib.runup import SpeedProfile, analysis
from millvib.simulate import simulate

BEARING = BearingGeometry()


def bpfo_order_by_hand() -> float:
    """Z*FTF/f_r with FTF = f_r/2 (1 - D cos(alpha)/d_m)."""
    b = BEARING
    return b.rollers * 0.5 * (1 - b.roller_diameter_mm * math.cos(b.alpha_rad) / b.pitch_mm)


def peak_near(orders: np.ndarray, amp: np.ndarray, target: float, half: float = 0.5) -> float:
    sel = np.flatnonzero(np.abs(orders - target) <= half)
    return float(orders[sel[np.argmax(amp[sel])]])


@pytest.fixture(scope="module")
def ramp_result():
    # an outer pit alone (2 mm), 150 to 600 r/min in 4 s: BPFO = 19.73 f_axis
    fault = CompoundFault(outer_width_mm=2.0, inner_axial_mm=0.0, label="outer")
    return simulate(Parameters(fault=fault),
                    speed=SpeedProfile.ramp(150.0, 600.0, 4.0, hold_before_s=0.3))


def test_bpfo_order_is_the_same_in_both_halves(ramp_result) -> None:
    ds = ramp_result.to_xarray()
    orders = ds["order"].values
    target = bpfo_order_by_hand()
    assert ds.attrs["order_bpfo"] == pytest.approx(target, rel=1e-12)
    half_revs = 0.5 * ramp_result.roll_angle[-1] / (2 * np.pi)
    resolution = 1.0 / half_revs  # order resolution of one half (the bins are zero-padded)
    bin_width = orders[1] - orders[0]
    found = []
    for key in ("order_amplitude_first_half", "order_amplitude_second_half"):
        amp = ds[key].values
        at = peak_near(orders, amp, target)
        found.append(at)
        assert abs(at - target) <= resolution
        near = (np.abs(orders - target) > 1.5) & (np.abs(orders - target) < 3.0)
        assert amp[np.abs(orders - at) < 0.5 * bin_width].max() > 3 * np.median(amp[near])
    assert abs(found[0] - found[1]) <= 2 * resolution  # each within one cell of the target
    # ... while in the spectrogram the BPFO frequency moves with speed: by a factor ~4
    speeds = ds["stft_speed_rpm"].values
    assert speeds.max() / speeds.min() > 3.0


def test_order_spectrum_and_tracking_of_a_known_chirp() -> None:
    """x = A sin(O * theta(t)) + static offset on a hold-ramp profile: the order spectrum
    peaks at O with amplitude A, the tracked amplitude is A everywhere, the spectrogram
    reads A along the line O*f_axis(t)."""
    dt, o, amp = 1e-4, 7.5, 3e-8
    profile = SpeedProfile.ramp(300.0, 1200.0, 3.0, hold_before_s=0.2)
    sched = profile.schedule(BEARING)
    t = np.arange(round(3.2 / dt) + 1) * dt
    theta = sched.angles(t)[0]
    x = 1e-6 + amp * np.sin(o * theta)
    sig = analysis.resample_to_angle(x, t, theta, max_order=20.0)
    orders, spec = analysis.order_spectrum(sig, n_fft=4 * sig.x.size)
    assert peak_near(orders, spec, o) == pytest.approx(o, abs=orders[1])
    assert spec.max() == pytest.approx(amp, rel=0.01)
    tr = analysis.track_order(sig, o, (profile.time_s, profile.speed_rpm), revolutions=4.0)
    np.testing.assert_allclose(tr.amplitude, amp, rtol=0.01)
    sg = analysis.spectrogram(x, dt, profile.speed_at(t), window_s=0.2, zero_pad=8)
    line = o * sg.speed_rpm / 60.0
    read = [sg.amplitude[i, np.argmin(np.abs(sg.frequency_hz - f))] for i, f in enumerate(line)]
    # a chirp of up to 112 Hz/s smears a 0.2 s frame a little: within 10 %
    np.testing.assert_allclose(read, amp, rtol=0.1)


def test_profile_validation_and_csv(tmp_path: Path) -> None:
    with pytest.raises(MillvibError, match="to_rpm = -5"):
        SpeedProfile.ramp(100.0, -5.0, 1.0)
    with pytest.raises(MillvibError, match="ramp_s = 0"):
        SpeedProfile.ramp(100.0, 200.0, 0.0)
    with pytest.raises(MillvibError, match="increase strictly"):
        SpeedProfile(np.array([0.0, 1.0, 1.0]), np.array([100.0, 200.0, 300.0]))
    with pytest.raises(MillvibError, match="start at 0"):
        SpeedProfile(np.array([0.5, 1.0]), np.array([100.0, 200.0]))
    table = tmp_path / "speeds.csv"
    table.write_text("# a coast-down\ntime_s,speed_rpm\n0,900\n0.5,900\n2.5,200\n")
    prof = SpeedProfile.from_csv(table)
    assert prof.speed_at([0.25, 1.5, 9.0]).tolist() == [900.0, 550.0, 200.0]
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,speed_rpm\n0,900\n1,fast\n")
    with pytest.raises(MillvibError, match=r"row 3: '1,fast'"):
        SpeedProfile.from_csv(bad)
    bad.write_text("t,n\n0,1\n")
    with pytest.raises(MillvibError, match="time_s and speed_rpm"):
        SpeedProfile.from_csv(bad)
    bad.write_text("time_s,speed_rpm\n0,900\n1,0\n")
    with pytest.raises(MillvibError, match="speed_rpm = 0 at time_s = 1"):
        SpeedProfile.from_csv(bad)


def test_runup_file_round_trip_and_figure(ramp_result, tmp_path: Path) -> None:
    ds = ramp_result.to_xarray()
    path = write_dataset(ds, tmp_path / "ru.nc")
    back = read_dataset(path)
    try:
        assert back.attrs["millvib_kind"] == "runup"
        # the traces are stored in single precision (docs/file-format.md), the time exactly
        assert back["x2"].dtype == np.float32
        assert np.array_equal(back["x2"].values, ramp_result.signal("x2").astype(np.float32))
        assert np.array_equal(back["time"].values, ramp_result.time)
        x2 = ramp_result.signal("x2")
        assert np.max(np.abs(back["x2"].values - x2)) <= 2 ** -24 * np.max(np.abs(x2))
        assert back["speed_rpm"].dims == ("time",)
        assert back["spectrogram"].dims == ("stft_time", "frequency")
        assert "stft_speed_rpm" in back["spectrogram"].coords
        assert back["x2"].attrs["units"] == "m"
        from millvib.plotting.runup import plot_runup

        fig = plot_runup(back)
        assert len(fig.axes) == 5  # four panels and a colour bar
        # The speed-frequency map goes into a PDF as one image, not a path per cell (a 30 s
        # run-up's map is some 10^5 cells).
        meshes = [c for c in fig.axes[1].collections if c.__class__.__name__ == "QuadMesh"]
        assert meshes and all(m.get_rasterized() for m in meshes)
    finally:
        back.close()


def test_runup_command(run_millvib, tmp_path: Path) -> None:
    out, fig = tmp_path / "ru.nc", tmp_path / "ru.png"
    res = run_millvib(["runup", "--severity", "de2", "--from-rpm", "200", "--to-rpm", "260",
                       "--ramp-s", "1", "--out", str(out), "--plot", str(fig), "--json"])
    assert res.code == 0, res.stderr
    import json

    summary = json.loads(res.stdout)
    assert summary["severity"] == "de2" and summary["bpfi_peak"]["amplitude_m"] > 0
    assert out.exists() and fig.stat().st_size > 0
    again = tmp_path / "again.png"
    res = run_millvib(["plot", str(out), "--out", str(again)])
    assert res.code == 0, res.stderr
    assert again.exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--from-rpm", "200", "--to-rpm", "0", "--ramp-s", "1"], "--to-rpm = 0"),
    (["--from-rpm", "200", "--ramp-s", "1"], "--to-rpm: required"),
    (["--from-rpm", "200", "--to-rpm", "300", "--ramp-s", "1", "--hold-after", "-1"],
     "--hold-after = -1"),
    (["--speed-table", "missing.csv"], "missing.csv"),
    (["--from-rpm", "200", "--to-rpm", "300", "--ramp-s", "1", "--out", "x.txt"], "--out"),
    (["--from-rpm", "200", "--to-rpm", "300", "--ramp-s", "1", "--severity", "de9"], "de9"),
])
def test_runup_command_errors(run_millvib, tmp_path: Path, args: list[str], message: str
                              ) -> None:
    res = run_millvib(["runup", *args])
    assert res.code == 2
    assert message in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_runup_command_with_a_speed_table(run_millvib, tmp_path: Path) -> None:
    (tmp_path / "coast.csv").write_text("time_s,speed_rpm\n0,700\n0.3,700\n1.3,400\n")
    res = run_millvib(["runup", "--speed-table", "coast.csv", "--severity", "in2", "--json"])
    assert res.code == 0, res.stderr
    import json

    summary = json.loads(res.stdout)
    assert summary["profile"] == "700 -> 400 r/min over 1.3 s (3 points)"
    assert 400.0 <= summary["bpfo_peak"]["speed_rpm"] <= 700.0
    res = run_millvib(["runup", "--speed-table", "coast.csv", "--from-rpm", "100"])
    assert res.code == 2 and "not both" in res.stderr
