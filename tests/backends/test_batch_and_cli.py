"""The batched fast path (runs of different dt, length, geometry and formulation in one batch,
any thread count), divergence reporting, the lazy numba import, and the ``millvib simulate``
command on both backends."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from millvib.errors import IntegrationError, MillvibError
from millvib.integrate import kernels
from millvib.mill import model
from millvib.parameters import (
    BearingGeometry,
    CompoundFault,
    Operation,
    Parameters,
    SolverSettings,
)
from millvib.simulate import RunPlan, integrate_reference, plan_run, summarise_window


def mixed_batch() -> tuple[list[model.ModelConstants], list[RunPlan]]:
    points = [
        Parameters(fault=CompoundFault.preset("de4"), operation=Operation(speed_rpm=1800.0)),
        Parameters(fault=CompoundFault.preset("de1"), bearing=BearingGeometry(rollers=34),
                   operation=Operation(speed_rpm=300.0, inner_fault_start_deg=250.0)),
        Parameters(fault=CompoundFault.preset("in3"), formulation="consistent",
                   operation=Operation(speed_rpm=900.0)),
        Parameters(fault=CompoundFault.preset("healthy"), bearing=BearingGeometry(rollers=46),
                   operation=Operation(speed_rpm=2300.0, preload_y0_mm=0.01)),
    ]
    plans = [plan_run(p, SolverSettings(duration_s=d, settle_s=d / 3))
             for p, d in zip(points, (0.05, 0.08, 0.03, 0.02), strict=True)]
    return [model.prepare(p) for p in points], plans


def test_batch_equals_single_runs_bitwise() -> None:
    constants, plans = mixed_batch()
    assert len({p.n_steps for p in plans}) == len(plans)  # different lengths
    serial = kernels.run_batch(constants, plans, threads=1)
    parallel = kernels.run_batch(constants, plans)
    for c, plan, (x2s, a2s), (x2p, a2p) in zip(constants, plans, serial, parallel, strict=True):
        states, force = kernels.integrate_one(c, plan)
        window = slice(plan.n_settle, plan.n_settle + plan.n_window)
        _, a2, _ = model.accelerations(states[window, :3].T, states[window, 3:].T,
                                       force[window], c)
        assert x2s.shape == (plan.n_window,)
        assert np.array_equal(x2s, states[window, 1]) and np.array_equal(x2p, x2s)
        assert np.array_equal(a2s, a2) and np.array_equal(a2p, a2s)


def test_map_batch_reduces_in_the_workers() -> None:
    constants, plans = mixed_batch()
    windows = kernels.run_batch(constants, plans)
    reduced = kernels.map_batch(constants, plans,
                                lambda i, x2, a2: (i, summarise_window(x2, a2, plans[i], 500.0)))
    for i, ((j, got), (x2, a2)) in enumerate(zip(reduced, windows, strict=True)):
        want = summarise_window(x2, a2, plans[i], 500.0)
        assert j == i and np.array_equal(got.amplitude, want.amplitude)
        assert got.x2_p2p_m == want.x2_p2p_m and got.indicators == want.indicators


def test_sample_force_is_the_first_stage_force() -> None:
    constants, plans = mixed_batch()
    c, plan = constants[0], plans[0].integration  # the integration's own samples
    assert plan is not None
    states, force = kernels.integrate_one(c, plan)
    t = np.arange(plan.n_steps + 1) * plan.dt_s
    assert np.array_equal(force, kernels.bearing_force(c, t, states[:, 1] - states[:, 2]))


def test_batch_arguments() -> None:
    constants, plans = mixed_batch()
    assert kernels.run_batch([], []) == []
    with pytest.raises(MillvibError, match="pair up"):
        kernels.run_batch(constants, plans[:2])
    assert kernels.default_threads() >= 1


def test_divergence_is_reported_like_the_reference() -> None:
    c = model.prepare(Parameters())
    plan = RunPlan(dt_s=2e-3, n_steps=200, n_settle=100, n_window=100, dt_rule_s=3e-5,
                   rule="highest natural period")  # far beyond the RK4 stability limit
    with pytest.raises(IntegrationError) as ref, np.errstate(over="ignore", invalid="ignore"):
        integrate_reference(c, plan)  # numpy overflows on the way to inf
    with pytest.raises(IntegrationError) as fast:
        kernels.integrate_one(c, plan)
    constants, plans = mixed_batch()
    with pytest.raises(IntegrationError) as batch:  # one bad run among good ones
        kernels.run_batch([constants[0], c, constants[1]], [plans[0], plan, plans[1]])
    where = str(ref.value).split(" (")[0]
    assert str(fast.value).split(" (")[0] == where
    assert str(batch.value).split(" (")[0] == where


def test_importing_millvib_does_not_import_numba() -> None:
    code = ("import sys, millvib, millvib.simulate, millvib.cli; "
            "assert 'numba' not in sys.modules, 'numba imported'")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr


def test_default_backend_is_fast() -> None:
    assert SolverSettings().backend == "fast"


from console_script import MILLVIB  # noqa: E402


def run_cli(*args: str) -> dict[str, object]:
    assert MILLVIB is not None
    proc = subprocess.run([MILLVIB, "simulate", *args, "--json"], capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    return dict(json.loads(proc.stdout))


def assert_same_numbers(fast: object, ref: object, path: str = "") -> None:
    if isinstance(ref, dict):
        assert isinstance(fast, dict) and fast.keys() == ref.keys(), path
        for key in ref:
            assert_same_numbers(fast[key], ref[key], f"{path}.{key}")
    elif isinstance(ref, list):
        assert isinstance(fast, list) and len(fast) == len(ref), path
        for i, (f, r) in enumerate(zip(fast, ref, strict=True)):
            assert_same_numbers(f, r, f"{path}[{i}]")
    elif isinstance(ref, float) and not isinstance(ref, bool):
        assert isinstance(fast, float) and math.isclose(fast, ref, rel_tol=1e-9), path
    else:
        assert fast == ref, path


@pytest.mark.skipif(MILLVIB is None, reason="the millvib console script is not installed")
def test_cli_simulate_same_numbers_on_both_backends() -> None:
    args = ("--speed", "100", "--severity", "de1", "--duration", "0.06", "--settle", "0.02")
    default = run_cli(*args)
    ref = run_cli(*args, "--backend", "reference")
    assert default["backend"] == "fast" and ref["backend"] == "reference"
    for summary in (default, ref):
        summary.pop("backend")
        summary.pop("elapsed_s")
    assert_same_numbers(default, ref)

