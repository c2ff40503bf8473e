"""False detections on pure white noise, measured over many independent noise records.

Each record is 1 s of unit white Gaussian noise at 12.8 kHz analysed at 1800 r/min (30 shaft
revolutions, 13 cage periods: long enough for every line). A record counts as a false alarm
when any component (outer race, inner race, roller, cage) is detected. The claim is a false
alarm rate p < 1 %. With n = 500 independent records and k false alarms, the one-sided 95 %
Clopper-Pearson upper bound on p is below 1 % for k <= 1 (0.60 % for k = 0, 0.95 % for
k = 1), so the test asks that bound to be below 1 %: it fails for k >= 2, which a detector
with p = 1 % would produce with probability 96 % (binomial, n = 500) - a meaningful bound.
The rule is designed for about 3e-5 (verdict module docstring), so k = 0 is expected.

A second test checks the calibration of one harmonic: the fraction of all harmonic windows
that reach their threshold is near the design value PFA_PER_HARMONIC (1e-3).
"""

from __future__ import annotations

import numpy as np
import scipy.stats

import millvib

N_RECORDS = 500
FS, SPEED, SAMPLES = 12800.0, 1800.0, 12800


def _clopper_pearson_upper(k: int, n: int, confidence: float = 0.95) -> float:
    return float(scipy.stats.beta.ppf(confidence, k + 1, n - k)) if k < n else 1.0


def test_white_noise_false_alarm_rate_is_below_one_percent():
    false_alarms = 0
    harmonic_hits = harmonic_windows = 0
    for seed in range(N_RECORDS):
        x = np.random.default_rng(seed).standard_normal(SAMPLES)
        r = millvib.analyze(x, FS, SPEED)
        false_alarms += bool(r.detected)
        harmonic_windows += len(r.lines)
        harmonic_hits += sum(ln.detected for ln in r.lines)
    assert _clopper_pearson_upper(false_alarms, N_RECORDS) < 0.01, false_alarms
    # Per-harmonic calibration: 500 records x ~45 windows ~ 22500 windows; at the design
    # rate 1e-3 about 22 hits (Poisson sd ~5). The band 0.3e-3 .. 3e-3 catches a threshold
    # that is far too strict (never fires) or too loose (3x the design rate or more).
    rate = harmonic_hits / harmonic_windows
    assert 3e-4 < rate < 3e-3, rate


def test_the_bound_used_above_is_the_clopper_pearson_bound():
    """The bound itself, against the closed form for k = 0: 1 - 0.05^(1/n)."""
    assert abs(_clopper_pearson_upper(0, N_RECORDS) - (1 - 0.05 ** (1 / N_RECORDS))) < 1e-12
    assert _clopper_pearson_upper(1, N_RECORDS) < 0.01 < _clopper_pearson_upper(2, N_RECORDS)
