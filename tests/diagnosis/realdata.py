"""The labelled real recordings beside the repository (``../shared/realdata``): where they are,
how to read them, and the bearings of their data sets, built from the published geometry."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from millvib.parameters import BearingGeometry

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
G = 9.80665  #: standard gravity [m/s^2]; the records are stored in g
INCH_MM = 25.4

needs_realdata = pytest.mark.skipif(
    not (DATA / "manifest.json").is_file(),
    reason=f"the real recordings are not beside this clone ({DATA} is missing)")


def records() -> list[dict[str, Any]]:
    if not (DATA / "manifest.json").is_file():
        return []
    return list(json.loads((DATA / "manifest.json").read_text())["records"])


def record(name: str) -> dict[str, Any]:
    return next(r for r in records() if r["file"].startswith(name))


def samples(rec: dict[str, Any]) -> np.ndarray:
    """The record in m/s^2."""
    return np.load(DATA / rec["file"]).astype(float) * G


def bearing(rec: dict[str, Any]) -> BearingGeometry:
    """The data set's bearing from its rollers, roller and pitch diameters and contact angle
    (the only numbers the fault lines depend on); the rings are sized around them."""
    g = rec["bearing_geometry"]
    d = g["roller_diameter_in"] * INCH_MM
    dm = g["pitch_diameter_in"] * INCH_MM
    return BearingGeometry(outer_diameter_mm=dm + 2.0 * d, bore_diameter_mm=dm - 2.0 * d,
                           outer_race_diameter_mm=dm + d, pitch_diameter_mm=dm,
                           roller_diameter_mm=d, roller_length_mm=d, rollers=g["n_rollers"],
                           contact_angle_deg=g["contact_angle_deg"], rows=1)
