"""Bearing characteristic frequencies against hand calculations and published values.

The paper's bearing (Table 2) is worked out by hand from the defining formulas; a small
deep-groove ball bearing (9 balls of 7.94 mm on a 39.04 mm pitch circle, 0 deg) is checked
against its published textbook ratios BPFO/f_axis = 3.585 and BPFI/f_axis = 5.415.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from millvib.bearing.kinematics import (
    cage_angular_speed,
    characteristic_frequencies,
    roller_angles,
    shaft_angular_speed,
)
from millvib.cli import main
from millvib.parameters import PAPER_CONTACT_ANGLE_DEG, BearingGeometry

#: Relative tolerance for code against a hand formula evaluated in double precision: the
#: two differ only by floating-point rounding of a handful of operations.
RTOL_ROUNDING = 1e-12

# Table 2 of the paper.
DB_MM = 49.8
DM_MM = (900.0 + 710.0) / 2.0  # 805 mm, eq. (23)
Z = 42
ALPHA_RAD = math.radians(13.0 + 8.0 / 60.0 + 21.0 / 3600.0)  # 13 deg 8' 21"
SPEED_RPM = 1225.0

# The small ball bearing of the textbook example.
SMALL = {"rollers": 9, "roller_diameter_mm": 7.94, "pitch_diameter_mm": 39.04,
         "contact_angle_deg": 0.0}
SMALL_BPFO_RATIO = 3.585
SMALL_BPFI_RATIO = 5.415


def _hand_paper_bearing() -> dict[str, float]:
    """FTF = f/2 (1 - Db cos a / dm), BPFO = Z FTF, BPFI = Z (f - FTF),
    BSF = dm/(2 Db) f (1 - (Db cos a / dm)^2) for Table 2 at 1225 r/min."""
    f_axis = SPEED_RPM / 60.0  # 20.41667 Hz
    ratio = DB_MM * math.cos(ALPHA_RAD) / DM_MM  # 49.8 * 0.973821 / 805 = 0.0602438
    ftf = f_axis / 2.0 * (1.0 - ratio)  # 10.20833 * 0.939756 = 9.59334 Hz
    return {
        "f_axis": f_axis,
        "ftf": ftf,
        "bpfo": Z * ftf,  # 42 * 9.59334 = 402.920 Hz
        "bpfi": Z * (f_axis - ftf),  # 42 * 10.82332 = 454.580 Hz
        # 8.08233 * 20.41667 * 0.996371 = 164.415 Hz
        "bsf": DM_MM / (2.0 * DB_MM) * f_axis * (1.0 - ratio**2),
    }


def test_contact_angle_constant_is_13_deg_8_min_21_s():
    assert PAPER_CONTACT_ANGLE_DEG == pytest.approx(13.139166666666667, rel=RTOL_ROUNDING)


def test_hand_values_of_the_paper_bearing_are_the_quoted_ones():
    hand = _hand_paper_bearing()
    # Half a unit of the last quoted digit.
    assert hand["bpfo"] == pytest.approx(402.9, abs=0.05)
    assert hand["bpfi"] == pytest.approx(454.6, abs=0.05)
    # Model spec: BPFO ~= 0.3289 n and BPFI ~= 0.3711 n (half a unit of the 4th digit).
    assert hand["bpfo"] / SPEED_RPM == pytest.approx(0.3289, abs=5e-5)
    assert hand["bpfi"] / SPEED_RPM == pytest.approx(0.3711, abs=5e-5)


def test_code_matches_hand_values_for_the_paper_bearing():
    hand = _hand_paper_bearing()
    fr = characteristic_frequencies(BearingGeometry(), SPEED_RPM)
    assert fr.speed_rpm == SPEED_RPM
    for name, value in hand.items():
        assert getattr(fr, name) == pytest.approx(value, rel=RTOL_ROUNDING), name
    assert fr.as_dict() == {k: getattr(fr, k) for k in ("f_axis", "ftf", "bpfo", "bpfi", "bsf")}


def test_bpfo_plus_bpfi_is_z_times_shaft_frequency():
    # BPFO + BPFI = Z*FTF + Z*(f - FTF) = Z*f for any geometry.
    fr = characteristic_frequencies(BearingGeometry(), SPEED_RPM)
    assert fr.bpfo + fr.bpfi == pytest.approx(Z * SPEED_RPM / 60.0, rel=RTOL_ROUNDING)


def test_angular_speeds_eq5_and_eq23():
    omega_s = 2.0 * math.pi * SPEED_RPM / 60.0  # eq. (5)
    omega_c = math.pi * SPEED_RPM / 60.0 * (1.0 - DB_MM * math.cos(ALPHA_RAD) / DM_MM)  # (23)
    assert shaft_angular_speed(SPEED_RPM) == pytest.approx(omega_s, rel=RTOL_ROUNDING)
    assert cage_angular_speed(BearingGeometry(), SPEED_RPM) == pytest.approx(
        omega_c, rel=RTOL_ROUNDING
    )


def test_roller_angles_eq22():
    omega_c = 3.0
    phi = roller_angles([0.0, 0.5], 4, omega_c)
    assert phi.shape == (2, 4)
    expected_t0 = [0.0, math.pi / 2, math.pi, 3 * math.pi / 2]
    assert phi[0] == pytest.approx(expected_t0, abs=1e-15)
    assert phi[1] == pytest.approx([p + 1.5 for p in expected_t0], abs=1e-15)


def test_small_ball_bearing_textbook_ratios():
    bearing = BearingGeometry(outer_diameter_mm=52.0, bore_diameter_mm=25.0,
                              outer_race_diameter_mm=47.0, roller_length_mm=7.94, **SMALL)
    fr = characteristic_frequencies(bearing, 1800.0)
    # Hand: 9/2 * (1 - 7.94/39.04) = 4.5 * 0.796619 = 3.58478; 4.5 * 1.203381 = 5.41522.
    assert 4.5 * (1 - 7.94 / 39.04) == pytest.approx(SMALL_BPFO_RATIO, abs=5e-4)
    # The published ratios carry three decimals: half a unit of the last one.
    assert fr.bpfo / fr.f_axis == pytest.approx(SMALL_BPFO_RATIO, abs=5e-4)
    assert fr.bpfi / fr.f_axis == pytest.approx(SMALL_BPFI_RATIO, abs=5e-4)


def test_cli_frequencies_json_for_the_paper_bearing(capsys):
    code = main(["frequencies", "--speed", "1225", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    hand = _hand_paper_bearing()
    assert data["speed_rpm"] == SPEED_RPM
    for name, value in hand.items():
        assert data[f"{name}_hz"] == pytest.approx(value, rel=RTOL_ROUNDING), name
    assert len(data["natural_frequencies_hz"]) == 3


def _small_bearing_config(tmp_path: Path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(
        "[bearing]\n"
        "rollers = 9\n"
        "roller_diameter_mm = 7.94\n"
        "pitch_diameter_mm = 39.04\n"
        "contact_angle_deg = 0.0\n"
        "outer_diameter_mm = 52.0\n"
        "bore_diameter_mm = 25.0\n"
        "outer_race_diameter_mm = 47.0\n"
        "roller_length_mm = 7.94\n"
        "\n[fault]\n"
        "outer_width_mm = 0.5\n"
        "inner_axial_mm = 0.5\n"
        "inner_circumferential_mm = 0.5\n",
        encoding="utf-8",
    )
    return path


def test_cli_frequencies_json_for_the_small_ball_bearing_config(tmp_path, capsys):
    config = _small_bearing_config(tmp_path)
    code = main(["frequencies", "--config", str(config), "--speed", "1800", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    assert data["f_axis_hz"] == pytest.approx(30.0, rel=RTOL_ROUNDING)
    # Published ratios to three decimals: half a unit of the last one.
    assert data["bpfo_hz"] / data["f_axis_hz"] == pytest.approx(SMALL_BPFO_RATIO, abs=5e-4)
    assert data["bpfi_hz"] / data["f_axis_hz"] == pytest.approx(SMALL_BPFI_RATIO, abs=5e-4)
