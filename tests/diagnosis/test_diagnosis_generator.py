"""The diagnosis on signals millvib did not make: the phenomenological bearing signal of
``bearing_signals.py`` at 0 dB SNR (fault part against white noise)."""

from __future__ import annotations

import pytest
from bearing_signals import bearing_signal, fault_frequencies

import millvib

FS, SPEED = 25600.0, 1200.0
SEEDS = (0, 1, 2)


@pytest.mark.parametrize("seed", SEEDS)
def test_outer_race_gives_bpfo_not_bpfi(seed):
    r = millvib.analyze(bearing_signal("outer", seed=seed), FS, SPEED)
    assert "BPFO" in r.detected
    assert "BPFI" not in r.detected


@pytest.mark.parametrize("seed", SEEDS)
def test_inner_race_gives_bpfi_with_shaft_sidebands_not_bpfo(seed):
    r = millvib.analyze(bearing_signal("inner", seed=seed), FS, SPEED)
    assert "BPFI" in r.detected
    assert "BPFO" not in r.detected
    fr = fault_frequencies(SPEED)["fr"]
    side = [s for s in r.sidebands if s.name == "BPFI" and s.spectrum == "envelope"
            and s.detected and abs(s.order) == 1]
    assert side, "no shaft sideband of BPFI in the envelope spectrum"
    # Each sideband sits one shaft frequency from the BPFI harmonic found.
    for s in side:
        carrier = next(ln for ln in r.lines if ln.name == "BPFI" and ln.harmonic == s.harmonic
                       and ln.spectrum == "envelope")
        assert abs(s.frequency_hz - carrier.frequency_hz - s.order * fr) <= 2.5 / 1.2


@pytest.mark.parametrize("seed", SEEDS)
def test_healthy_gives_neither(seed):
    r = millvib.analyze(bearing_signal("healthy", seed=seed), FS, SPEED)
    assert "BPFO" not in r.detected
    assert "BPFI" not in r.detected


def test_lines_sit_where_the_textbook_formulas_put_them():
    """The nominal line frequencies come from the bearing kinematics; the generator computes
    them from the textbook formulas independently (at the stated speed: no estimate)."""
    r = millvib.analyze(bearing_signal("outer", seed=0), FS, SPEED, speed_tolerance=0)
    ref = fault_frequencies(SPEED)
    for name in ("FTF", "BPFO", "BPFI", "BSF"):
        first = next(ln for ln in r.lines if ln.name == name and ln.harmonic == 1)
        assert first.expected_hz == pytest.approx(ref[name], rel=1e-12)
    two = next(ln for ln in r.lines if ln.name == "2xBSF" and ln.harmonic == 1)
    assert two.expected_hz == pytest.approx(2 * ref["BSF"], rel=1e-12)


def test_the_found_bpfo_follows_the_true_fault_frequency():
    """The generator's fault runs 0.4 % above the nominal BPFO (inside the +/- 1 % window):
    the envelope peak found is the true one, within a bin."""
    r = millvib.analyze(bearing_signal("outer", seed=1, frequency_error=0.004), FS, SPEED)
    first = next(ln for ln in r.lines if ln.name == "BPFO" and ln.harmonic == 1
                 and ln.spectrum == "envelope")
    assert first.frequency_hz == pytest.approx(1.004 * fault_frequencies(SPEED)["BPFO"],
                                               abs=1.0 / 1.2)


def test_a_fault_far_outside_the_slip_window_is_not_called_bpfo():
    """An impulse train 5 % off the nominal BPFO is not within +/- 1 %: BPFO not detected."""
    x = bearing_signal("outer", seed=0, frequency_error=0.05)
    assert "BPFO" not in millvib.analyze(x, FS, SPEED).detected
