"""Analysis benchmark: ``millvib.analyze`` of a 60 s recording at 51.2 kHz.

    python benchmarks/bench_analyze.py [--seconds 60] [--repeat 3]

The recording (3 072 000 samples) is an outer-race impulse train at BPFO of the paper's
bearing at 1200 r/min, ringing a 4 kHz resonance, in white noise at 0 dB. The baseline is
one ``scipy.signal.welch`` (nperseg 4096, Hann, half overlap) of the same samples in the same
process; the analysis is printed as a ratio to it and as wall time. Parts of the analysis
(the amplitude spectrum, the kurtogram, the envelope spectrum) are timed alone as well. The
load average at the start is printed because other work on the machine slows every figure.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.signal

FS = 51200.0
SPEED_RPM = 1200.0


def _timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def recording(seconds: float, seed: int = 0) -> np.ndarray:
    from millvib.bearing.kinematics import characteristic_frequencies
    from millvib.parameters import BearingGeometry

    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    bpfo = characteristic_frequencies(BearingGeometry(), SPEED_RPM).bpfo
    period = 1.0 / bpfo
    times = np.cumsum(period * (1 + 0.015 * rng.standard_normal(int(seconds * bpfo) + 2)))
    train = np.zeros(n)
    idx = np.round(times[times < seconds] * FS).astype(int).clip(0, n - 1)
    train[idx] = 1.0
    wn = 2 * math.pi * 4000.0
    t = np.arange(int(0.004 * FS)) / FS
    x = scipy.signal.fftconvolve(train, np.exp(-0.05 * wn * t) * np.sin(wn * t))[:n]
    x /= x.std()
    return np.asarray(x + rng.standard_normal(n), dtype=float)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    import millvib
    from millvib.analysis.envelope import envelope_spectrum
    from millvib.analysis.kurtogram import kurtogram
    from millvib.analysis.spectrum import amplitude_spectrum

    x = recording(args.seconds)
    print(f"load average at start: {os.getloadavg()[0]:.2f}; {x.size} samples "
          f"({args.seconds:g} s at {FS:g} Hz); best of {args.repeat}")
    millvib.analyze(x[: int(2 * FS)], FS, SPEED_RPM)  # warm imports and caches
    base, _ = _timed(lambda: scipy.signal.welch(x, FS, nperseg=4096), args.repeat)
    full, result = _timed(lambda: millvib.analyze(x, FS, SPEED_RPM), args.repeat)
    spec, _ = _timed(lambda: amplitude_spectrum(x, 1 / FS), args.repeat)
    kurt, _ = _timed(lambda: kurtogram(x, FS), args.repeat)
    env, _ = _timed(lambda: envelope_spectrum(x, FS, result.band_hz), args.repeat)
    print(f"  {'step':<34} {'wall [s]':>10} {'x welch':>10}")
    for name, t in (("scipy.signal.welch (baseline)", base), ("millvib.analyze (all)", full),
                    ("  amplitude spectrum", spec), ("  kurtogram", kurt),
                    ("  envelope spectrum", env)):
        print(f"  {name:<34} {t:10.3f} {t / base:10.1f}")
    print(f"detected: {', '.join(result.detected) or 'nothing'}; band "
          f"{result.band_hz[0]:.0f}-{result.band_hz[1]:.0f} Hz")


if __name__ == "__main__":
    main()
