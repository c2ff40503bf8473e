"""Run-up order search: shaft orders are not taken for bearing orders, windows stay within
half an order of their line at every harmonic, orders are reported under order keys, and
amplitudes are those of the lines whatever their position between bins.

The recordings are made here, by a model that shares nothing with millvib: the roll speed
ramps linearly from 600 to 1800 r/min over 10 s (200 revolutions); shaft harmonics are sines
of the shaft angle at integer orders 1..20; an outer-race defect strikes at every BPFO order
of the shaft angle, each strike ringing a 3 kHz resonance; white noise is added. Bearing
orders are computed by hand (textbook kinematics, fixed outer ring).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from millvib.diagnosis.runup import analyze_runup
from millvib.errors import MillvibError
from millvib.parameters import BearingGeometry
from millvib.plotting.runup import plot_runup

FS = 12_000.0
DURATION = 10.0
RPM0, RPM1 = 600.0, 1800.0
PITCH_MM = (900.0 + 710.0) / 2  # the paper's bearing (Table 2)
ALPHA = math.radians(13 + 8 / 60 + 21 / 3600)


def _orders(rollers: int, roller_mm: float = 49.8) -> dict[str, float]:
    """FTF, BPFO, BPFI and 2xBSF as orders of the shaft, by hand."""
    r = roller_mm * math.cos(ALPHA) / PITCH_MM
    return {"FTF": (1 - r) / 2, "BPFO": rollers / 2 * (1 - r),
            "BPFI": rollers / 2 * (1 + r), "2xBSF": PITCH_MM / roller_mm * (1 - r * r)}


def _ramp():
    n = round(FS * DURATION)
    t = np.arange(n) / FS
    rate = (RPM1 - RPM0) / DURATION
    return t, RPM0 + rate * t, (RPM0 * t + rate * t**2 / 2) / 60


def _shaft_harmonics(rev, rng, top: int = 20):
    return sum(np.sin(2 * np.pi * k * rev + rng.uniform(0, 2 * np.pi))
               for k in range(1, top + 1))


def _outer_race_strikes(t, rev, order: float):
    x = np.zeros(t.size)
    hits = np.arange(1, math.floor(rev[-1] * order)) / order  # [revolutions]
    k = np.arange(round(0.02 * FS)) / FS
    ring = 3.0 * np.exp(-0.03 * 2 * np.pi * 3000 * k) * np.sin(2 * np.pi * 3000 * k)
    for i in np.round(np.interp(hits, rev, t) * FS).astype(int):
        seg = x[i : i + ring.size]
        seg += ring[: seg.size]
    return x


@pytest.fixture(scope="module")
def shaft_only():
    t, rpm, rev = _ramp()
    rng = np.random.default_rng(7)
    return _shaft_harmonics(rev, rng) + 0.05 * rng.standard_normal(t.size), rpm


# 28 to 40 rollers put BPFO, BPFI or 2xBSF within 0.2 orders of a shaft order (BPFO 13.16,
# BPFI 14.84 at 28; BPFO 15.98, BPFI 18.02 at 34; BPFO 18.80 at 40; 2xBSF 16.11 always),
# where the leakage of a strong shaft line reaches the search windows; 10 rollers make
# harmonics 2..5 of BPFO and BPFI (9.4 .. 26.5) fall among the shaft orders.
@pytest.mark.parametrize("rollers", [10, 28, 34, 40])
def test_pure_shaft_harmonics_give_no_bearing_order(rollers, shaft_only):
    x, rpm = shaft_only
    r = analyze_runup(x, FS, rpm, bearing=BearingGeometry(rollers=rollers), harmonics=5)
    assert r.detected == []
    direct = [f for f in r.found if f.spectrum == "direct" and f.detected]
    assert direct == [], [(f.name, f.harmonic, f.frequency_hz) for f in direct]


def test_a_line_on_a_shaft_order_is_reported_as_that_shaft_order(shaft_only):
    """A bearing whose BPFO is 14.003 x the shaft speed (as on a finishing stand): on pure
    shaft harmonics its fundamental is the 14th shaft order, reported as such."""
    r_mm = PITCH_MM * (1 - 14.003 / 15) / math.cos(ALPHA)  # 30 rollers: BPFO = 15 (1 - r)
    assert _orders(30, r_mm)["BPFO"] == pytest.approx(14.003, abs=1e-9)
    x, rpm = shaft_only
    b = BearingGeometry(rollers=30, roller_diameter_mm=r_mm)
    r = analyze_runup(x, FS, rpm, bearing=b, harmonics=5)
    assert r.orders["BPFO"] == pytest.approx(14.003, abs=1e-6)
    assert r.detected == []
    d = r.to_dict()
    fund = [o for o in d["orders"] if o["name"] == "BPFO" and o["harmonic"] == 1
            and o["spectrum"] == "direct"]
    assert len(fund) == 1 and fund[0]["shaft_order"] == 14 and not fund[0]["detected"]
    assert abs(fund[0]["order"] - 14.0) <= 2 / 200  # the shaft line itself, found


def test_every_window_stays_within_half_an_order_of_its_line(shaft_only):
    """8 harmonics with 1 % slip: the 8th 2xBSF harmonic (128.8 orders) would be searched
    over +/- 1.29 orders; every peak found lies within half an order of its harmonic's."""
    x, rpm = shaft_only
    r = analyze_runup(x, FS, rpm, bearing=BearingGeometry(rollers=10), harmonics=8)
    assert max(f.expected_hz for f in r.found) > 100
    for f in r.found:
        assert abs(f.frequency_hz - f.expected_hz) < 0.5, (f.name, f.harmonic, f.spectrum)


def test_outer_race_order_family_is_still_found_among_shaft_harmonics():
    t, rpm, rev = _ramp()
    rng = np.random.default_rng(11)
    bpfo = _orders(42)["BPFO"]
    x = (0.3 * _shaft_harmonics(rev, rng) + _outer_race_strikes(t, rev, bpfo)
         + 0.5 * rng.standard_normal(t.size))
    r = analyze_runup(x, FS, rpm, harmonics=5)
    assert r.orders["BPFO"] == pytest.approx(bpfo, rel=1e-9)
    assert r.detected == ["BPFO"]
    env = [f for f in r.found if f.spectrum == "envelope" and f.name == "BPFO" and f.detected]
    assert {1, 2} <= {f.harmonic for f in env}
    for f in env:
        assert abs(f.frequency_hz - f.harmonic * bpfo) <= 2 / 200


def test_orders_are_reported_under_order_keys(shaft_only):
    x, rpm = shaft_only
    r = analyze_runup(x, FS, rpm, harmonics=3)
    d = json.loads(json.dumps(r.to_dict(), default=float))
    for o in d["orders"]:
        assert {"expected_order", "order", "shaft_order"} <= set(o)
        assert not [k for k in o if k.endswith("_hz")], o
    assert d["sidebands"]
    for s in d["sidebands"]:
        assert {"expected_order", "order", "sideband", "modulator"} <= set(s)
        assert s["sideband"] in (-2, -1, 1, 2) and not [k for k in s if k.endswith("_hz")]
    assert "between bins" in d["amplitude_method"]
    ds = r.to_xarray()
    stored = json.loads(ds.attrs["orders_json"])
    assert stored[0].keys() == d["orders"][0].keys()


@pytest.mark.parametrize("shift", [0.0, 0.2, 0.5, 0.7])
def test_amplitude_of_an_order_line_between_bins(shift):
    """Sines of amplitude 0.8 and 0.3 at the first two BPFO orders, moved off the paper's
    bearing order by ``shift`` order-spectrum bins of the whole run: both read within 1 %."""
    t, rpm, rev = _ramp()
    rng = np.random.default_rng(3)
    noise = 0.01 * rng.standard_normal(t.size)
    probe = analyze_runup(noise, FS, rpm, harmonics=2)
    bin_orders = float(probe.order_axis[1] - probe.order_axis[0])
    order = _orders(42)["BPFO"] + shift * bin_orders
    x = (0.8 * np.sin(2 * np.pi * order * rev) + 0.3 * np.sin(2 * np.pi * 2 * order * rev + 1)
         + noise)
    r = analyze_runup(x, FS, rpm, bearing=BearingGeometry(), harmonics=2)
    got = {f.harmonic: f.amplitude for f in r.found
           if f.spectrum == "direct" and f.name == "BPFO"}
    assert got[1] == pytest.approx(0.8, rel=0.01)
    assert got[2] == pytest.approx(0.3, rel=0.01)


def test_cli_table_marks_harmonics_on_shaft_orders(shaft_only, tmp_path, millvib_main):
    """34 rollers: BPFO 15.976 and 2xBSF 16.106 beside shaft order 16, BPFI 18.024 beside
    18 (by hand); the table says so, and says how amplitudes were read."""
    o = _orders(34)
    assert round(o["BPFO"]) == 16 and round(o["2xBSF"]) == 16 and round(o["BPFI"]) == 18
    x, rpm = shaft_only
    t = np.arange(x.size) / FS
    rec, cfg = tmp_path / "shaft.csv", tmp_path / "mill.toml"
    np.savetxt(rec, np.column_stack([t, x, rpm]), delimiter=",", comments="",
               header="time_s,acceleration,speed", fmt="%.9g")
    cfg.write_text("[bearing]\nrollers = 34\n")
    r = millvib_main(["analyze", rec, "--speed-column", "speed", "--config", cfg])
    assert r.code == 0, r.stderr
    assert "detected: none" in r.stdout
    rows = [ln for ln in r.stdout.splitlines() if "= shaft order" in ln]
    assert any("BPFO" in ln and "direct" in ln and "= shaft order 16" in ln for ln in rows)
    assert "not counted, indistinguishable from a shaft order:" in r.stdout
    assert "amplitude: Hann window" in r.stdout and "between bins" in r.stdout
    j = millvib_main(["analyze", rec, "--speed-column", "speed", "--config", cfg, "--json"])
    d = json.loads(j.stdout)
    fund = {(o["name"], o["spectrum"]): o["shaft_order"] for o in d["orders"]
            if o["harmonic"] == 1}
    assert fund[("BPFO", "direct")] == 16 and fund[("BPFI", "direct")] == 18


def test_resampling_refuses_unequal_time_steps():
    from millvib.analysis.orders import resample_to_angle
    from millvib.errors import MillvibError

    t = np.cumsum(np.r_[0.0, np.full(99, 1e-3), np.full(100, 2e-3)])
    with pytest.raises(MillvibError, match="equally spaced"):
        resample_to_angle(np.sin(t), t, 2 * np.pi * 10 * t, 5.0)


def test_the_order_panel_names_the_orders_once_and_marks_the_harmonics_found():
    """Panel (c) of the run-up figure: the characteristic orders in its legend (no labels
    drawn over each other), its range over their first harmonics, a marker on every
    harmonic the analysis detected in the envelope order spectrum."""
    t, rpm, rev = _ramp()
    rng = np.random.default_rng(11)
    x = (0.3 * _shaft_harmonics(rev, rng) + _outer_race_strikes(t, rev, _orders(42)["BPFO"])
         + 0.5 * rng.standard_normal(t.size))
    r = analyze_runup(x, FS, rpm, harmonics=5)
    ax = plot_runup(r.to_xarray()).axes[2]
    names = [text.get_text() for text in ax.get_legend().get_texts()]
    for line in ("BPFO", "BPFI", "FTF", "2BSF"):
        assert sum(n.startswith(line + " ") for n in names) == 1, names
    assert not ax.texts
    found = [o for o in r.to_dict()["orders"] if o["detected"] and o["spectrum"] == "envelope"
             and o["order"] <= ax.get_xlim()[1]]
    marks = next(ln for ln in ax.get_lines() if ln.get_label() == "detected harmonics")
    np.testing.assert_allclose(marks.get_xdata(), [o["order"] for o in found])
    assert ax.get_xlim()[1] <= 3.5 * max(_orders(42).values()) + 1e-9


def test_a_glitch_in_the_speed_channel_is_refused_naming_its_row():
    t, rpm, _ = _ramp()
    speed = rpm.copy()
    speed[1234] = 60.0 * speed[1234]
    with pytest.raises(MillvibError, match=r"row 1235 stands apart.*glitch"):
        analyze_runup(np.sin(t), FS, speed, harmonics=2)


def test_a_speed_in_hz_is_refused_with_the_hint():
    t, rpm, _ = _ramp()
    with pytest.raises(MillvibError, match=r"revolutions.*Hz or rev/s\? give r/min"):
        analyze_runup(np.sin(t), FS, rpm / 60.0, harmonics=2)
