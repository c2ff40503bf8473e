"""Run estimates and their limits (limits.py) and fault descriptions (parameters.py)."""

from __future__ import annotations

import pytest

from millvib.errors import MillvibError
from millvib.limits import check_run, estimate, format_bytes
from millvib.parameters import describe_fault, max_rollers


def test_estimate_counts_every_stored_sample() -> None:
    est = estimate(999)
    assert est.memory_bytes == 1000 * 11 * 8  # 1000 samples of 11 doubles
    assert est.memory_mb == pytest.approx(88_000 / 2**20)


def test_format_bytes_uses_binary_units() -> None:
    assert format_bytes(512) == "512 B"
    assert format_bytes(1.5 * 2**30) == "1.5 GiB"
    assert format_bytes(17.5 * 2**40) == "17.5 TiB"


def test_check_run_names_the_limit_it_exceeds() -> None:
    assert check_run(100, 1e-5, 1e-3, max_steps=100, max_memory_mb=1.0).n_steps == 100
    with pytest.raises(MillvibError, match=r"101 RK4 steps.*allowed: max_steps = 100"):
        check_run(101, 1e-5, 1e-3, max_steps=100, max_memory_mb=1.0)
    with pytest.raises(MillvibError, match=r"allowed: max_memory_mb = 0.001"):
        check_run(100, 1e-5, 1e-3, max_steps=100, max_memory_mb=0.001)


def test_descriptions_and_roller_count() -> None:
    assert describe_fault(2.0, 5.0, 7.0) == "de2"  # de2 and in2 share sizes; de comes first
    assert describe_fault(0.0, 0.0, 0.0) == "healthy"
    assert describe_fault(0.0, 0.0, 3.5) == "no pit"
    assert describe_fault(3.0, 1.0, 2.0) == "outer 3 mm + inner 1x2 mm"
    # pi*10/1 = 31.4: 31 fit; pi*10/(pi*10/32) = 32 exactly: Z*Db < pi*dm allows 31.
    assert max_rollers(1.0, 10.0) == 31
    assert max_rollers(3.141592653589793 * 10 / 32, 10.0) == 31
