"""False alarms where a machine's spectrum is full of discrete lines, not only white noise.

A detector whose reference is white noise calls a fault whenever a search window holds a shaft
harmonic, a mains line or a gear tone. Three tests measure that it does not:

- coloured noise (a band-pass resonance of 500-3000 Hz over a white floor) carrying 20 shaft
  harmonics, 50 Hz mains with 10 harmonics and 5 tones at random frequencies, each line 0.5-2
  times the noise RMS: 300 independent records, the claim p < 1 % per record (one-sided 95 %
  Clopper-Pearson bound below 1 % needs k = 0 of 300: 0.99 %);
- the real healthy CWRU record (../shared/realdata, skipped without it) analysed with 40
  bearings of random geometry (7-24 rollers, roller/pitch 0.12-0.3, contact 0-20 deg), so that
  their fault lines fall at 40 x 4 places of a real machine's spectrum: no component may be
  graded clear or probable;
- pure shaft harmonics with a bearing whose BPFO is 14.003 x the shaft speed: its harmonics
  coincide with shaft harmonics 14, 28, ... within the resolution and are reported as
  indistinguishable, never as a fault.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal
import scipy.stats
from realdata import needs_realdata, record, samples

import millvib
from millvib.bearing.kinematics import characteristic_frequencies
from millvib.parameters import BearingGeometry

FS, SPEED, N = 12800.0, 1800.0, 12800


def coloured_with_lines(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(N) / FS
    fr = SPEED / 60.0
    b, a = scipy.signal.butter(2, [500.0, 3000.0], "bandpass", fs=FS)
    x = 3.0 * scipy.signal.lfilter(b, a, rng.standard_normal(N)) + 0.3 * rng.standard_normal(N)
    x /= np.std(x)
    for k in range(1, 21):
        x += (2.0 / k) * np.cos(2 * math.pi * k * fr * t + rng.uniform(0, 2 * math.pi))
    for k in range(1, 11):
        x += (1.0 / k) * np.cos(2 * math.pi * 50.0 * k * t + rng.uniform(0, 2 * math.pi))
    for f in rng.uniform(100.0, 5000.0, 5):
        x += 0.5 * np.cos(2 * math.pi * f * t + rng.uniform(0, 2 * math.pi))
    return x


def test_coloured_noise_with_discrete_lines_false_alarm_rate_is_below_one_percent():
    n = 300
    false_alarms = sum(bool(millvib.analyze(coloured_with_lines(seed), FS, SPEED).detected)
                       for seed in range(n))
    upper = float(scipy.stats.beta.ppf(0.95, false_alarms + 1, n - false_alarms))
    assert upper < 0.01, false_alarms


def test_the_lines_do_reach_the_direct_spectrum():
    """The test above is not empty: the shaft and mains lines stand far above the floor of
    the direct spectrum, inside the search windows of the lines."""
    r = millvib.analyze(coloured_with_lines(0), FS, SPEED)
    f, a = r.spectrum
    df = f[1] - f[0]
    for hz in (SPEED / 60.0, 50.0, 150.0):
        i = round(hz / df)
        assert a[i] > 20 * np.median(a[max(i - 100, 1): i + 100])


@needs_realdata
def test_the_real_healthy_record_gives_nothing_for_bearings_of_any_geometry():
    rec = record("cwru_097")
    x = samples(rec)
    rng = np.random.default_rng(0)
    called = []
    for _ in range(40):
        z = int(rng.integers(7, 25))
        dm = 40.0
        d = min(float(rng.uniform(0.12, 0.3)) * dm, 0.9 * math.pi * dm / z)
        b = BearingGeometry(outer_diameter_mm=dm + 2 * d, bore_diameter_mm=dm - 2 * d,
                            outer_race_diameter_mm=dm + d, pitch_diameter_mm=dm,
                            roller_diameter_mm=d, roller_length_mm=d, rollers=z,
                            contact_angle_deg=float(rng.uniform(0.0, 20.0)), rows=1)
        r = millvib.analyze(x, rec["fs_hz"], rec["shaft_speed_rpm"], bearing=b)
        called += [(z, d, line) for line in r.detected + r.probable]
    assert called == []


def test_pure_shaft_harmonics_are_not_a_bearing_fault_even_on_its_lines():
    bearing = BearingGeometry(outer_diameter_mm=900.0, bore_diameter_mm=650.0,
                              outer_race_diameter_mm=800.0, pitch_diameter_mm=752.2,
                              roller_diameter_mm=50.0, roller_length_mm=50.0, rollers=30,
                              contact_angle_deg=0.0, rows=1)
    speed = 300.0
    fr = characteristic_frequencies(bearing, speed)
    assert fr.bpfo / fr.f_axis == pytest.approx(14.003, abs=1e-3)
    fs, n = 12800.0, 12800 * 5
    t = np.arange(n) / fs
    rng = np.random.default_rng(1)
    x = 0.05 * rng.standard_normal(n)
    for k in range(1, 81):  # looseness: many shaft harmonics
        x += (1.0 / math.sqrt(k)) * np.cos(2 * math.pi * k * fr.f_axis * t + rng.uniform(0, 6))
    r = millvib.analyze(x, fs, speed, bearing=bearing)
    assert r.detected == [] and r.probable == []
    bpfo = next(g for g in r.grades if g.line == "BPFO")
    assert bpfo.excluded[1] == "shaft harmonic 14"
    assert bpfo.excluded[2] == "shaft harmonic 28"
    assert "indistinguishable" in bpfo.reason
