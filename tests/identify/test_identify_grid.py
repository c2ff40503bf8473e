"""The full verification grid (``pytest -m slow``): outer widths 1.5-5 mm and inner areas
100-1500 mm^2 at three speeds, 5 % noise, 25.6 kHz, the default budget. The fit must put the
outer width within 15 % and the inner area within a factor 1.5 of the truth (or report the
area as not identifiable), with the truth inside the reported range; and the benchmark's
recording, whose inner area sits in a narrow basin of the misfit."""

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
    print(res)  # pytest -rP shows the estimates of every case
    e = res.estimate
    ow, s = e["outer_width_mm"], e["inner_area_mm2"]
    assert abs(ow["value"] / outer - 1) < 0.15, res
    # an area the fit itself reports as not identifiable (two basins of the misfit within
    # the noise: at 5 mm, 1500 mm^2, 200 r/min the misfit at 330 mm^2 and at 1500 mm^2 were
    # measured at 2.48 and 2.46 with noiseless candidates, 2.64 and 4.28 with the noise
    # draws) needs its range, not its point, to hold the truth
    assert 1 / 1.5 < s["value"] / area < 1.5 or not res.identifiable["inner_area_mm2"], res
    assert ow["low"] <= outer <= ow["high"], res
    assert s["low"] <= area <= s["high"], res


@pytest.mark.slow
def test_benchmark_case_finds_the_narrow_basin() -> None:
    # benchmarks/bench_identify.py's recording: the true inner area sits in a basin of the
    # misfit a few per cent of the range wide, beside wider ones at about 450 and 2600 mm^2
    x = recording(3.0, 300.0, 300.0, duration_s=3.0)
    res = millvib.identify(x, DAQ_HZ, 300.0)
    print(res)
    e = res.estimate
    assert abs(e["outer_width_mm"]["value"] / 3.0 - 1) < 0.15, res
    assert 1 / 1.5 < e["inner_area_mm2"]["value"] / 300.0 < 1.5, res
    assert e["outer_width_mm"]["low"] <= 3.0 <= e["outer_width_mm"]["high"], res
    assert e["inner_area_mm2"]["low"] <= 300.0 <= e["inner_area_mm2"]["high"], res
    assert res.warnings == (), res.warnings
