"""Property-based: every valid parameter set simulates to finite numbers."""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from millvib import (
    BearingGeometry,
    CompoundFault,
    Operation,
    Parameters,
    SolverSettings,
    simulate,
)
from millvib.errors import NoMotionWarning

SHORT = SolverSettings(duration_s=0.02, settle_s=0.005, backend="fast")


@st.composite
def valid_parameters(draw: st.DrawFn) -> Parameters:
    bearing = BearingGeometry(
        rollers=draw(st.integers(min_value=3, max_value=50)),  # 50 fill the pitch circle
        contact_angle_deg=draw(st.floats(min_value=0.0, max_value=44.9)),
        roller_length_mm=draw(st.floats(min_value=10.0, max_value=100.0)),
    )
    fault = CompoundFault(
        outer_width_mm=draw(st.one_of(st.just(0.0), st.floats(min_value=0.2, max_value=20.0))),
        inner_axial_mm=draw(st.floats(min_value=0.0, max_value=bearing.roller_length_mm / 2)),
        inner_circumferential_mm=draw(st.one_of(st.just(0.0),
                                                st.floats(min_value=0.2, max_value=40.0))),
        label=None,
    )
    operation = Operation(
        speed_rpm=draw(st.floats(min_value=1.0, max_value=3000.0)),
        preload_y0_mm=draw(st.floats(min_value=-0.05, max_value=0.05)),
        preload_z0_mm=draw(st.floats(min_value=0.0, max_value=0.1)),
        inner_fault_start_deg=draw(st.floats(min_value=-360.0, max_value=360.0)),
    )
    return Parameters(bearing=bearing, fault=fault, operation=operation,
                      formulation=draw(st.sampled_from(["paper", "consistent"])))


@settings(max_examples=40, deadline=None)
@given(params=valid_parameters())
def test_valid_parameters_simulate_to_finite_numbers(params: Parameters) -> None:
    with warnings.catch_warnings():
        # zero preload is a valid input; its warning is checked in test_physics_run_warnings
        warnings.simplefilter("ignore", NoMotionWarning)
        result = simulate(params, SHORT)
    assert np.all(np.isfinite(result.states))
    assert np.all(np.isfinite(result.bearing_force))
    ind = result.indicators()
    assert math.isfinite(ind.peak) and math.isfinite(ind.rms)
    _, amp = result.spectrum("x2", 1000.0)
    assert np.all(np.isfinite(amp))
