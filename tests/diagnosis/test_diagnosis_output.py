"""What ``millvib analyze`` prints: whole tables when the output is not a terminal, the
resonance-risk speeds of the harmonics found listed first with a count of those left out,
and each harmonic near a natural frequency named once."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys

import numpy as np
import pytest
from bearing_signals import bearing_signal

FS, SPEED = 25600.0, 1200.0


def test_tables_are_whole_when_stdout_is_a_pipe(tmp_path):
    """A pipe, with COLUMNS=40 in the environment as a narrow CI log sets it: every column
    name is printed whole and no cell is cut ("amplitu...")."""
    path = tmp_path / "rec.npy"
    np.save(path, bearing_signal("outer", seed=3))
    env = {**os.environ, "COLUMNS": "40"}
    env.pop("FORCE_COLOR", None)
    env.pop("TTY_COMPATIBLE", None)
    code = ("import sys; from millvib.cli import main; "
            "sys.exit(main(sys.argv[1:]))")
    proc = subprocess.run([sys.executable, "-c", code, "analyze", str(path), "--fs", str(FS),
                           "--speed", str(SPEED)], capture_output=True, text=True, env=env,
                          timeout=300, check=False, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    for name in ("component", "expected Hz", "found Hz", "amplitude", "SNR dB",
                 "threshold dB", "machine group", "A/B, B/C, C/D [mm/s]"):
        assert name in proc.stdout, name
    assert "\u2026" not in proc.stdout  # rich's ellipsis of a cut cell


def _resonance(speed_rpm: float = 1225.0):
    """The resonance part of an analysis dict, written by hand: BPFO (402.92 Hz at
    1225 r/min) detected with harmonics 1 and 2 in both spectra, harmonic 2 at 805.8 Hz
    would be near a 790 Hz mode; natural frequencies 122.7, 388.2 and 790 Hz, speeds at
    which k x BPFO meets f1 or f2 for k = 1..20 within 100-2300 r/min, sorted by speed as
    the analysis gives them."""
    per_rpm = 402.92 / 1225.0
    speeds = []
    for m, fn in (("f1", 122.7), ("f2", 388.2)):
        for k in range(1, 21):
            n = fn / (k * per_rpm)
            if 100.0 <= n <= 2300.0:
                speeds.append({"speed_rpm": n, "source": "BPFO", "harmonic": k, "mode": m,
                               "frequency_hz": fn})
    speeds.sort(key=lambda x: x["speed_rpm"])
    lines = []
    for spectrum in ("direct", "envelope"):
        lines.append({"name": "BPFO", "harmonic": 1, "spectrum": spectrum,
                      "frequency_hz": 402.7, "mode": "f2", "mode_hz": 388.2,
                      "distance": 0.037, "near": False})
        lines.append({"name": "BPFO", "harmonic": 2, "spectrum": spectrum,
                      "frequency_hz": 805.8, "mode": "f3", "mode_hz": 790.0,
                      "distance": 0.02, "near": True})
    return {"natural_frequencies_hz": [122.7, 388.2, 790.0], "near_relative": 0.03,
            "lines": lines, "speeds": speeds}


def test_resonance_rows_put_the_harmonics_found_first_and_count_the_rest():
    from millvib.cli.analyze import RESONANCE_ROWS, resonance_rows

    r = _resonance()
    total = len(r["speeds"])
    # f1 at 1225 * 122.7 / 402.92 / k = 373.0 / k >= 100 r/min: k <= 3; f2: 1180.2 / k: k <= 11
    assert total == 14
    rows, more = resonance_rows(r, 1225.0)
    assert len(rows) == RESONANCE_ROWS == 12 and more == total - 12
    # harmonics 1 and 2 of BPFO meet f1 and f2 at 1225 * 122.7/402.92 = 373.0,
    # 1225 * 388.2/402.92 = 1180.2, and half those: 186.5, 590.1 r/min
    head = [(x["harmonic"], x["mode"], round(x["speed_rpm"], 1)) for x in rows[:4]]
    assert head == [(1, "f2", 1180.2), (2, "f2", 590.1), (1, "f1", 373.0), (2, "f1", 186.5)]
    assert all(x["found"] == ["direct", "envelope"] for x in rows[:4])
    assert not any(x["found"] for x in rows[4:])
    rest = [abs(x["speed_rpm"] - 1225.0) for x in rows[4:]]
    assert rest == sorted(rest)  # then the nearest to the running speed


def test_resonance_rows_keep_every_found_harmonic_beyond_the_limit():
    from millvib.cli.analyze import resonance_rows

    r = _resonance()
    rows, more = resonance_rows(r, 1225.0, limit=2)
    assert len(rows) == 4 and more == len(r["speeds"]) - 4


def test_printed_resonance_names_each_near_harmonic_once_and_says_how_many_more():
    from millvib.cli.analyze import _print_resonance

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        _print_resonance(_resonance(), 1225.0)
    text = buf.getvalue()
    assert text.count("2xBPFO (805.8 Hz, f3; direct, envelope)") == 1
    assert text.count("805.8 Hz") == 1
    assert "2 more such speeds" in text and "--json" in text
    rows = [ln for ln in text.splitlines() if "BPFO" in ln and "r/min" not in ln
            and "Hz," not in ln]
    assert len(rows) == 12
    assert "1180" in rows[0] and "1xBPFO" in rows[0] and "f2" in rows[0]


@pytest.mark.parametrize("step, words", [(2, "every 2nd sample"), (3, "every 3rd sample"),
                                         (11, "every 11th sample"), (22, "every 22nd sample"),
                                         (113, "every 113th sample")])
def test_ordinals(step, words):
    from millvib.plotting.labels import ordinal

    assert f"every {ordinal(step)} sample" == words
