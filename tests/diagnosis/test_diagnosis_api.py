"""``millvib.analyze`` from Python: arguments, errors naming them, the result object, its
Dataset and its figure (labels that do not overlap)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from bearing_signals import bearing_signal
from matplotlib.figure import Figure

import millvib
from millvib.errors import MillvibError
from millvib.parameters import BearingGeometry
from millvib.plotting.diagnosis import LABEL_GID

FS, SPEED = 25600.0, 1200.0


@pytest.fixture(scope="module")
def inner():
    return millvib.analyze(bearing_signal("inner", seed=3), FS, SPEED)


def test_result_object(inner):
    assert inner.detected == ["BPFI"]
    assert inner.lines and all(ln.spectrum in ("direct", "envelope") for ln in inner.lines)
    text = repr(inner)
    assert "1200 r/min" in text and "BPFI" in text and len(text) < 200
    assert inner.duration_s == pytest.approx(1.2)
    assert inner.to_dict()["detected"] == ["BPFI"]


def test_to_xarray_round_trip(inner, tmp_path):
    import xarray as xr

    ds = inner.to_xarray()
    p = tmp_path / "a.nc"
    ds.to_netcdf(p, engine="h5netcdf")
    with xr.open_dataset(p, engine="h5netcdf") as back:
        np.testing.assert_array_equal(back["amplitude"].values, inner.spectrum[1])
        np.testing.assert_array_equal(back["envelope_amplitude"].values, inner.envelope[1])
        assert back.attrs["detected"] == "BPFI"
        assert list(back["line_name"].values[: len(inner.lines)]) == [
            ln.name for ln in inner.lines]


def test_figure_title_names_the_file_and_both_speeds_within_the_figure(inner):
    """A long folder does not push the verdict off the figure, and when the lines were
    searched at a speed found in the recording the title says so beside the stated one."""
    moved = dataclasses.replace(inner, source="/plant/archive/stand-F3/" * 6 + "chock.npy",
                                speed_source="shaft harmonics",
                                speed_rpm_estimated=1212.3)
    fig = moved.plot()
    fig.canvas.draw()
    title = fig._suptitle
    assert title is not None
    text = title.get_text()
    assert text.startswith("chock.npy: "), text
    assert f"{inner.speed_rpm:g} r/min stated, lines at 1212.3 r/min" in text, text
    box = title.get_window_extent(fig.canvas.get_renderer())
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (box, fig.bbox.width)


def test_figure_draws_an_excluded_envelope_harmonic_as_not_found(inner):
    """A harmonic that reaches its threshold but is explained by another line does not count
    for its component, and the envelope panel does not draw it as found."""
    env = [ln for ln in inner.lines if ln.spectrum == "envelope" and ln.name == "BPFI"
           and ln.detected and ln.harmonic > 1]
    assert env, "the inner-race signal shows a BPFI harmonic above 1 in the envelope"
    k = env[0].harmonic
    grades = [dataclasses.replace(g, excluded={**g.excluded, k: "shaft harmonic 99"})
              if g.line == "BPFI" else g for g in inner.grades]

    def weight(result):
        fig = result.plot()
        ax_env = fig.axes[2]
        return {t.get_text(): t.get_fontweight() for t in ax_env.texts
                if t.get_gid() == LABEL_GID}

    label = f"{k}xBPFI"
    assert weight(inner)[label] == "bold"
    assert weight(dataclasses.replace(inner, grades=grades))[label] == "normal"


def test_figure_labels_do_not_overlap(inner):
    fig = inner.plot()
    assert isinstance(fig, Figure)
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    for ax in fig.axes:
        labels = [t for t in ax.texts if t.get_gid() == LABEL_GID]
        boxes = [t.get_window_extent(renderer) for t in labels]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts if t.get_gid() == LABEL_GID]
    assert "BPFI" in texts and "2xBPFI" in texts


def test_the_user_bearing_moves_the_lines():
    """A bearing with 30 rollers: BPFO = Z*FTF moves with Z (hand formula)."""
    b = BearingGeometry(rollers=30)
    r = millvib.analyze(bearing_signal("healthy", seed=0), FS, SPEED, bearing=b)
    ftf = next(ln for ln in r.lines if ln.name == "FTF" and ln.harmonic == 1).expected_hz
    bpfo = next(ln for ln in r.lines if ln.name == "BPFO" and ln.harmonic == 1).expected_hz
    assert bpfo == pytest.approx(30 * ftf)


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"fs": None}, "fs = None"),
    ({"fs": 0.0}, "fs = 0.0"),
    ({"speed_rpm": -3.0}, "speed_rpm = -3.0"),
    ({"speed_rpm": None}, "speed_rpm: required"),
    ({"quantity": "jerk"}, "quantity = 'jerk'"),
    ({"band": (10.0, 1e6)}, "band = 10 1e+06"),
    ({"harmonics": 1}, "harmonics = 1"),
    ({"slip": 0.5}, "slip = 0.5"),
    ({"components": ["axle"]}, "components = 'axle'"),
])
def test_bad_arguments_name_the_argument(kwargs, needle):
    args = {"fs": FS, "speed_rpm": SPEED, **kwargs}
    with pytest.raises(MillvibError) as err:
        millvib.analyze(bearing_signal("healthy", seed=0), **args)
    assert needle in str(err.value)
    assert isinstance(err.value, ValueError)


def test_bad_samples_are_refused():
    x = bearing_signal("healthy", seed=0)
    x[7] = np.inf
    with pytest.raises(MillvibError, match="signal: 1 infinite"):
        millvib.analyze(x, FS, SPEED)
    with pytest.raises(MillvibError, match="one channel"):
        millvib.analyze(np.zeros((3, 1000)), FS, SPEED)


def test_components_subset_relaxes_the_length_rule():
    """Only the races asked: 10 BPFO periods and 5 revolutions suffice (0.25 s here),
    where the cage would need 10 FTF periods (1.06 s)."""
    x = bearing_signal("outer", seed=4, duration=0.3)
    with pytest.raises(MillvibError, match="too short"):
        millvib.analyze(x, FS, SPEED)
    r = millvib.analyze(x, FS, SPEED, components=["outer race", "inner race"])
    assert [v.component for v in r.verdicts] == ["outer race", "inner race"]
