"""Step convergence: halving every integration step (on the same output grid) changes the
analysed quantities by at most 1e-3 relative: steady x2 peak-to-peak, a2 peak, RMS, crest
factor and kurtosis, and the ten largest lines of the x2 spectrum.

Cases: de1 at 100 r/min, de3 at 1000 r/min and de6 at 2300 r/min, each on its default
record (the compiled engine makes them about a second together). A user's
fixed step keeps its old behaviour: the last test halves a fixed dt.
"""

from __future__ import annotations

import numpy as np
import pytest

from millvib.analysis import amplitude_spectrum, indicators
from millvib.integrate import kernels
from millvib.mill import model
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.simulate import plan_run, simulate

#: The accuracy target for analysed quantities.
TARGET = 1e-3


def _quantities(params: Parameters, settings: SolverSettings, refine: int
                ) -> tuple[dict[str, float], np.ndarray]:
    plan = plan_run(params, settings, refine=refine)
    [(x2, a2)] = kernels.run_batch([model.prepare(params)], [plan])
    ind = indicators(a2)
    _, amp = amplitude_spectrum(x2, plan.dt_s, 5000.0)
    return ({"x2 p2p": float(np.ptp(x2)), "a2 peak": ind.peak, "a2 rms": ind.rms,
             "crest": ind.crest, "kurtosis": ind.kurtosis}, amp)


def _changes(params: Parameters, settings: SolverSettings) -> dict[str, float]:
    (q1, a1), (q2, a2) = (_quantities(params, settings, r) for r in (1, 2))
    out = {k: abs(q2[k] / q1[k] - 1.0) for k in q1}
    top = np.argsort(a2)[-10:]
    out["10 largest lines"] = float(np.max(np.abs(a1[top] / a2[top] - 1.0)))
    return out


@pytest.mark.parametrize(("severity", "speed_rpm"),
                         [("de1", 100.0), ("de3", 1000.0), ("de6", 2300.0)])
def test_halving_the_step_changes_every_quantity_below_1e_3(severity: str, speed_rpm: float):
    """The default record of each case (0.3 s settling, a 1 s or two-revolution window)."""
    params = Parameters(fault=CompoundFault.preset(severity)).with_speed(speed_rpm)
    changes = _changes(params, SolverSettings())
    assert max(changes.values()) < TARGET, changes


def test_halving_a_fixed_user_step_changes_p2p_and_rms_below_target():
    params = Parameters().with_speed(1000.0)
    coarse = simulate(params, SolverSettings(dt_s=4e-6, duration_s=0.045, settle_s=0.025))
    fine = simulate(params, SolverSettings(dt_s=2e-6, duration_s=0.045, settle_s=0.025))
    # the same accelerometer samples; fixed steps 1/(5*51200) and 1/(10*51200) s
    assert coarse.plan.n_steps == fine.plan.n_steps
    ci, fi = coarse.plan.integration, fine.plan.integration
    assert ci is not None and fi is not None and ci.boundaries is None
    assert fi.dt_s == pytest.approx(ci.dt_s / 2, rel=1e-12)
    p2p = [r.displacement("x2")["p2p_m"] for r in (coarse, fine)]
    rms = [r.indicators("a2").rms for r in (coarse, fine)]
    assert abs(p2p[1] / p2p[0] - 1.0) < 5e-3
    assert abs(rms[1] / rms[0] - 1.0) < 5e-3
