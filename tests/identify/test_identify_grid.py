"""The full verification grid (``pytest -m slow``): outer widths 1.5-5 mm and inner areas
100-1500 mm^2 at three speeds, 5 % noise, 25.6 kHz, the default budget. The fit must put the
outer width within 15 % and the inner area within a factor 1.5 of the truth, with the truth
inside the reported range."""

from __future__ import annotations

import pytest
from identify_recordings import DAQ_HZ, recording

import millvib

#: A Latin square over (outer width [mm], inner area [mm^2]) x speed [r/min].
CASES = [
    (1.5, 100.0, 200.0), (3.0, 600.0, 200.0), (5.0, 1500.0, 200.0),
    (1.5, 600.0, 300.0), (3.0, 1500.0, 300.0), (5.0, 100.0, 300.0),
    (1.5, 1500.0, 400.0), (3.0, 100.0, 400.0), (5.0, 600.0, 400.0),
]


@pytest.mark.slow
@pytest.mark.parametrize(("outer", "area", "rpm"), CASES)
def test_grid(outer: float, area: float, rpm: float) -> None:
    duration = 2.5 * 1.2 * 5 * 60.0 / rpm  # 2.5 fit windows of 6 revolutions
    x = recording(outer, area, rpm, duration_s=duration, seed=int(rpm + 10 * outer))
    res = millvib.identify(x, DAQ_HZ, rpm)
    e = res.estimate
    ow, s = e["outer_width_mm"], e["inner_area_mm2"]
    assert abs(ow["value"] / outer - 1) < 0.15, res
    assert 1 / 1.5 < s["value"] / area < 1.5, res
    assert ow["low"] <= outer <= ow["high"], res
    assert s["low"] <= area <= s["high"], res
