"""millvib.identify on recordings of known faults (small budget: the full grid is in
test_identify_grid.py under the ``slow`` marker)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from identify_recordings import DAQ_HZ, recording
from matplotlib.figure import Figure

import millvib
from millvib.errors import MillvibError
from millvib.identify import FitWarning, IdentifyResult
from millvib.identify.features import noise_std
from millvib.identify.space import Space, make_space
from millvib.parameters import Parameters

OUTER, AREA, RPM = 3.0, 300.0, 300.0


@pytest.fixture(scope="module")
def fit() -> IdentifyResult:
    x = recording(OUTER, AREA, RPM, duration_s=2.4)
    return millvib.identify(x, DAQ_HZ, RPM, budget=64)


def test_sizes_within_tolerance_and_truth_in_range(fit: IdentifyResult) -> None:
    e = fit.estimate
    assert abs(e["outer_width_mm"]["value"] / OUTER - 1) < 0.15
    assert 1 / 1.5 < e["inner_area_mm2"]["value"] / AREA < 1.5
    assert e["outer_width_mm"]["low"] <= OUTER <= e["outer_width_mm"]["high"]
    assert e["inner_area_mm2"]["low"] <= AREA <= e["inner_area_mm2"]["high"]
    assert fit.identifiable == {"outer_width_mm": True, "inner_area_mm2": True}
    assert fit.evaluations <= 64
    assert fit.warnings == ()


def test_views(fit: IdentifyResult) -> None:
    d = fit.to_dict()
    assert set(d["estimate"]["outer_width_mm"]) == {"value", "low", "high"}
    assert d["evaluations"] == fit.evaluations and math.isfinite(d["misfit"])
    ds = fit.to_xarray()
    assert ds.sizes["candidate"] == fit.evaluations
    best = int(np.argmin(ds["misfit"].values))
    assert ds["outer_width_mm"].values[best] == pytest.approx(
        fit.estimate["outer_width_mm"]["value"])
    assert isinstance(fit.plot(), Figure)


def test_healthy_recording_gives_the_lower_bound() -> None:
    x = recording(0.0, 0.0, RPM, duration_s=2.4)
    with pytest.warns(FitWarning, match="not found where expected"):
        res = millvib.identify(x, DAQ_HZ, RPM, budget=16)
    for key in ("outer_width_mm", "inner_area_mm2"):
        assert res.estimate[key]["value"] == 0.0
        assert res.estimate[key]["low"] == 0.0
    # and the range excludes a fault of the smallest size the paper shows (de1)
    assert res.estimate["outer_width_mm"]["high"] < 1.0
    assert res.estimate["inner_area_mm2"]["high"] < 8.75 * math.pi


def test_wrong_speed_warns_that_lines_are_missing() -> None:
    x = recording(OUTER, AREA, RPM, duration_s=2.4)
    with pytest.warns(FitWarning) as rec:
        millvib.identify(x, DAQ_HZ, 0.8 * RPM, budget=12)
    texts = [str(w.message) for w in rec]
    found = [re.search(r"line up best at ([0-9.]+) r/min", t) for t in texts
             if "fault lines were not found where expected at 240 r/min" in t]
    speeds = [float(m.group(1)) for m in found if m]
    # the recording's true speed is RPM; the scan steps by 1 % of the given speed
    assert speeds and abs(speeds[0] - RPM) <= 0.03 * RPM, texts


def test_white_noise_level() -> None:
    x = 0.3 * np.random.default_rng(5).standard_normal(2 ** 16)
    assert noise_std(x) == pytest.approx(0.3, rel=0.03)


def test_space_maps_area_in_its_square_root() -> None:
    sp = Space(("outer_width_mm", "inner_area_mm2"), (1.0, 0.0), (5.0, 400.0))
    theta = sp.from_unit(np.array([[0.5, 0.5]]))
    assert theta[0].tolist() == pytest.approx([3.0, 100.0])  # (0 + 20 * 0.5)^2
    assert sp.to_unit(theta)[0].tolist() == pytest.approx([0.5, 0.5])


@pytest.mark.parametrize(("free", "bounds", "match"), [
    ("outer_width_mm,foo", None, r"free = 'outer_width_mm,foo': allowed"),
    (None, {"outer_width_mm": (0.0, 60.0)}, r"bounds outer_width_mm=0:60: allowed 0 <= LO "
                                            r"< HI < 49.8 mm"),
    (None, {"outer_width_mm": (3.0, 1.0)}, r"allowed 0 <= LO < HI"),
    (None, {"preload_z0_mm": (0.0, 0.1)}, r"bounds preload_z0_mm: not a free parameter"),
    ("preload_z0_mm", {"preload_z0_mm": (-2.0, 0.1)}, r"allowed -1 <= LO < HI <= 1 mm"),
])
def test_bad_free_or_bounds(free: str | None, bounds: dict[str, tuple[float, float]] | None,
                            match: str) -> None:
    with pytest.raises(MillvibError, match=match):
        make_space(Parameters(), free, bounds)


def test_bad_budget() -> None:
    with pytest.raises(MillvibError, match=r"budget = 3: allowed an integer 8\.\.100000"):
        millvib.identify(np.zeros(1000), DAQ_HZ, RPM, budget=3)
