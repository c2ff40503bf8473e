"""Range parsing of the sweep flags: what is accepted, and one-line refusals of the rest."""

from __future__ import annotations

import pytest

from millvib.cli.ranges import parse_range, parse_severities
from millvib.errors import MillvibError
from millvib.sweep import fault_label


def test_speed_range_includes_stop() -> None:
    speeds = parse_range("100:2300:10", "--speeds")
    assert len(speeds) == 221
    assert speeds[0] == 100.0 and speeds[-1] == 2300.0
    assert all(isinstance(v, float) for v in speeds)


def test_integer_range_default_step() -> None:
    assert parse_range("34:46", "--rollers", integer=True) == tuple(range(34, 47))


def test_fractional_step_is_exact() -> None:
    assert parse_range("10:14:0.5", "--angles") == tuple(10 + 0.5 * k for k in range(9))
    # Decimal arithmetic: no 0.30000000000000004 and the stop is not lost to rounding.
    assert parse_range("0.1:0.3:0.1") == (0.1, 0.2, 0.3)


def test_stop_off_the_step_grid_is_not_exceeded() -> None:
    assert parse_range("100:125:10") == (100.0, 110.0, 120.0)


def test_single_values_and_lists() -> None:
    assert parse_range("100") == (100.0,)
    assert parse_range("100, 200:400:100, 1000") == (100.0, 200.0, 300.0, 400.0, 1000.0)
    assert parse_range("42", integer=True) == (42,)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("2300:100:10", "stop 100 is below start 2300"),
        ("100:x:10", "'x' is not a number"),
        ("100:2300:0", "step 0 must be > 0"),
        ("100:2300:-10", "step -10 must be > 0"),
        ("", "empty"),
        ("   ", "empty"),
        ("100,,200", "empty item"),
        ("1:2:3:4", "more than two ':'"),
        ("100:inf", "not a finite number"),
        ("nan", "not a finite number"),
        ("100,100", "100 appears twice"),
        ("0:1e9:0.001", "more than"),
    ],
)
def test_malformed_ranges_are_refused(text: str, why: str) -> None:
    with pytest.raises(MillvibError) as info:
        parse_range(text, "--speeds")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"--speeds = {text!r}: ")
    assert why in msg
    assert "allowed:" in msg and "START:STOP" in msg


def test_integers_only_for_integer_flags() -> None:
    with pytest.raises(MillvibError, match=r"--rollers = '34:46:0.5': 34.5 is not an integer"):
        parse_range("34:46:0.5", "--rollers", integer=True)


def test_severity_ranges() -> None:
    labels = [fault_label(f) for f in parse_severities("de1:de6")]
    assert labels == [f"de{k}" for k in range(1, 7)]
    assert [fault_label(f) for f in parse_severities("in2:in6:2")] == ["in2", "in4", "in6"]
    mixed = parse_severities("healthy, de3, 2/2.5/3.5")
    assert [fault_label(f) for f in mixed] == ["healthy", "de3", "2/2.5/3.5"]
    custom = mixed[2]
    assert (custom.outer_width_mm, custom.inner_axial_mm,
            custom.inner_circumferential_mm) == (2.0, 2.5, 3.5)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("de1:in6", "mixes the de and in series"),
        ("de0", "unknown severity 'de0'"),
        ("de7", "unknown severity 'de7'"),
        ("de6:de1", "stop de1 is below start de6"),
        ("de1:de6:0", "must be an integer > 0"),
        ("de1:de6:x", "must be an integer > 0"),
        ("2/2.5", "three sizes"),
        ("2/a/3", "'a' is not a number"),
        ("de1,de1", "de1 appears twice"),
        ("", "empty"),
    ],
)
def test_malformed_severities_are_refused(text: str, why: str) -> None:
    with pytest.raises(MillvibError) as info:
        parse_severities(text, "--severities")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"--severities = {text!r}: ")
    assert why in msg and "allowed:" in msg
