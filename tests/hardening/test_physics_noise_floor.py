"""A run at round-off level has no peaks: below the stated noise floor ``peaks()`` is empty and
the summary says there is no vibration."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from millvib import CompoundFault, Parameters, SolverSettings, simulate
from millvib.cli import main
from millvib.mill.structure import stiffness_matrix
from millvib.simulate import NOISE_FLOOR_RELATIVE

RUN = SolverSettings(duration_s=0.9, settle_s=0.3)


def _hand_floor(params: Parameters) -> float:
    # Paper formulation, y0 = 0, u = 0: every roller has delta = z0*sin(alpha) [mm] and
    # Q = K_j*delta^(10/9) with K_j = 8.06e4 * Le^(8/9) / 2^(10/9) (eq. 12); the static
    # deflection scale is g * rows * Z * Q with g = e^T K^-1 e, e = (0, 1, -1).
    b, op = params.bearing, params.operation
    delta = op.preload_z0_mm * math.sin(math.radians(b.contact_angle_deg))
    k_j = b.stiffness_coefficient * b.roller_length_mm ** (8 / 9) / 2 ** (10 / 9)
    load = b.rows * b.rollers * k_j * delta ** (10 / 9)
    e = np.array([0.0, 1.0, -1.0])
    g = float(e @ np.linalg.solve(stiffness_matrix(params.mill), e))
    return NOISE_FLOOR_RELATIVE * g * load


def test_healthy_run_reports_no_vibration_and_no_peaks() -> None:
    params = Parameters(fault=CompoundFault.preset("healthy"))
    result = simulate(params, RUN)
    p2p = result.displacement()["p2p_m"]
    assert p2p < 1e-18  # round-off: the healthy bearing's roller forces cancel
    assert result.noise_floor_m == pytest.approx(_hand_floor(params), rel=1e-9)
    assert 1e-15 < result.noise_floor_m < 1e-12  # 3.2e-14 m for the paper's mill
    assert result.peaks() == []
    summary = result.summary()
    assert summary["vibration"] is False and summary["peaks"] == []


def test_faulty_run_vibrates_far_above_the_floor() -> None:
    result = simulate(Parameters(), RUN)
    assert result.displacement()["p2p_m"] > 1e5 * result.noise_floor_m
    assert result.vibration and result.peaks(3)
    assert result.summary()["vibration"] is True


def test_cli_json_says_no_vibration(capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    code = main(["simulate", "--severity", "healthy", "--duration", "0.9", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["vibration"] is False and data["peaks"] == []
