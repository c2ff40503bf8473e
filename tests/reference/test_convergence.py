"""Time-step convergence of the reference run: halving dt must change the analysed
quantities (steady x2 peak-to-peak, a2 RMS) by less than 0.5 %.

The slow test is the default case (de1 at 100 r/min, default plan); the fast one runs de1 at
1000 r/min over a short record, where the step is set by the outer-pit passage rather than
by the highest natural period.
"""

from __future__ import annotations

import pytest

from millvib.parameters import Parameters, SolverSettings
from millvib.simulate import plan_run, simulate

#: The accuracy target the project sets for analysed quantities.
TARGET = 5e-3


def _relative_changes(params: Parameters, settings: SolverSettings) -> tuple[float, float]:
    plan = plan_run(params, settings)
    coarse = simulate(params, settings)
    fine = simulate(params, SolverSettings(dt_s=plan.dt_s / 2, duration_s=settings.duration_s,
                                           settle_s=settings.settle_s))
    assert fine.plan.dt_s == plan.dt_s / 2
    assert fine.plan.window_s == pytest.approx(coarse.plan.window_s, rel=1e-9)
    p2p = [r.displacement("x2")["p2p_m"] for r in (coarse, fine)]
    rms = [r.indicators("a2").rms for r in (coarse, fine)]
    return abs(p2p[1] / p2p[0] - 1.0), abs(rms[1] / rms[0] - 1.0)


def test_halving_dt_changes_results_below_target_at_1000_rpm():
    """de1 at 1000 r/min; 0.045 s from rest, the last 0.02 s (6.6 outer-pit passages)
    analysed. The record is short for the suite's sake; the window still holds the
    response to both faults, which is what the step has to resolve."""
    params = Parameters().with_speed(1000.0)
    settings = SolverSettings(duration_s=0.045, settle_s=0.025)
    assert plan_run(params, settings).rule == "outer pit passage"
    d_p2p, d_rms = _relative_changes(params, settings)
    assert d_p2p < TARGET
    assert d_rms < TARGET


@pytest.mark.slow
def test_halving_dt_changes_results_below_target_default_case():
    """The default run: de1 at 100 r/min, default duration and settling (about 40 s)."""
    params = Parameters()
    settings = SolverSettings()
    assert plan_run(params, settings).rule == "highest natural period"
    d_p2p, d_rms = _relative_changes(params, settings)
    print(f"\nde1 at 100 r/min, dt -> dt/2: x2 p2p changes {d_p2p:.3e}, a2 RMS {d_rms:.3e}")
    assert d_p2p < TARGET
    assert d_rms < TARGET
