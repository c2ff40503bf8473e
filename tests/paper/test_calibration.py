"""The calibration stage: it recovers known unknowns from amplitudes the model gave at them,
keeps its candidates for a rerun, and its bad inputs end as one line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from millvib.cli import main
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce import calib_runs as cr
from millvib.reproduce.calib_space import (
    QUICK_CALIBRATION,
    CalibrationProfile,
    Unknown,
    with_unknowns,
)
from millvib.reproduce.calibrate import calibrate
from millvib.reproduce.pipeline import QUICK, Reproducer
from millvib.sweep import SweepSpec

#: A small profile: short windows, one speed per crossing, 8 design points and a polish.
TINY = CalibrationProfile("tiny", sobol_points=8, polish_evals=15, window_s=0.3, settle_s=0.2,
                          offsets=(0.0,))
#: The values the synthetic "paper" amplitudes are made at (defaults: z0 0.02 mm, a/b
#: 2.5/3.5); y0 stays at its default 0 (with a horizontal preload the amplitudes change by
#: factors within a few per cent of y0, too sharp a valley for a test-sized budget).
TRUTH = {"preload_z0_mm": 0.008, "inner_aspect": 0.5}
BOX = (Unknown("preload_z0_mm", 0.002, 0.05, log=True),
       Unknown("inner_aspect", 0.3, 0.82, log=True))


def _synthetic_targets(keys: tuple[str, ...], values: list[float]) -> dict[str, tuple[float]]:
    base, aspect = with_unknowns(Parameters(), keys, values)
    ctx = cr.evaluate([cr.Candidate(base, aspect)], SolverSettings(), TINY)[0]
    assert ctx is not None
    amplitudes = cr.model_values(ctx)
    assert np.all(np.isfinite(amplitudes))
    return {r.key: (float(a),) for r, a in zip(cr.CALIBRATED, amplitudes, strict=True)}


def test_recovers_a_known_preload_and_pit_aspect(tmp_path: Path) -> None:
    keys = tuple(TRUTH)
    targets = _synthetic_targets(keys, list(TRUTH.values()))
    store = tmp_path / "calibration_tiny.nc"
    res = calibrate(Parameters(), SolverSettings(), TINY, store=store, unknowns=BOX,
                    targets=targets, judge=False)
    best = dict(zip(keys, res.values[res.best], strict=True))
    # Within 5 % each (the box spans a factor 25 in z0 and 2.7 in a/b).
    for key, truth in TRUTH.items():
        assert math.isclose(best[key], truth, rel_tol=0.05), best
    assert res.misfit[res.best] < 0.05 < res.misfit[0]
    assert res.stages[0] == "default" and "polish" in res.stages
    # A rerun asks for the same candidates and takes them all from the store.
    again = calibrate(Parameters(), SolverSettings(), TINY, store=store, unknowns=BOX,
                      targets=targets, judge=False)
    assert again.reused == len(again.stages) == len(res.stages)
    np.testing.assert_array_equal(again.values, res.values)


def test_budget_splits_between_design_and_polish() -> None:
    p = QUICK_CALIBRATION.with_budget(20)
    assert (p.sobol_points, p.polish_evals, p.budget) == (8, 11, 20)
    assert QUICK_CALIBRATION.with_budget(2).budget == 2


def test_the_search_box_keeps_every_pit_on_the_roller() -> None:
    from millvib.parameters import CompoundFault
    from millvib.reproduce.calib_space import default_unknowns, fault

    aspect = next(u for u in default_unknowns(Parameters()) if u.key == "inner_aspect")
    # de6: a*b = 875 mm^2, 2a <= 53.64 mm: a/b <= 26.82^2/875 = 0.822
    assert aspect.hi == pytest.approx(26.82 ** 2 / 875, rel=1e-6)
    wide = fault("de6", aspect.hi)
    assert 2 * wide.inner_axial_mm <= Parameters().bearing.roller_length_mm
    assert wide.inner_area_mm2 == pytest.approx(CompoundFault.preset("de6").inner_area_mm2)


@pytest.mark.parametrize(("args", "named"), [
    (["--calibration-budget", "5"], "only with --calibrate"),
    (["--calibrate", "--calibration-budget", "1"], "allowed 2 to"),
    (["--calibrate", "--calibration-budget", "-3"], "allowed 2 to"),
])
def test_bad_calibration_flags_exit_2_with_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], named: str
) -> None:
    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), *args])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--calibration-budget" in lines[0] and named in lines[0], err
    assert not (tmp_path / "r").exists()


def test_rows_are_an_optional_integer_unknown() -> None:
    from millvib.reproduce.calib_space import default_unknowns

    box = default_unknowns(Parameters(), rows=True)
    rows = box[-1]
    assert rows.key == "rows" and rows.integer
    assert (rows.value(0.0), rows.value(1.0)) == (2.0, 16.0)
    assert rows.value(0.5) == 6.0  # log midpoint sqrt(2*16) = 5.66, rounded
    base, aspect = with_unknowns(Parameters(), ["rows", "inner_aspect"], [4.0, 0.5])
    assert base.bearing.rows == 4 and aspect == 0.5
    assert "rows" not in [u.key for u in default_unknowns(Parameters())]


def test_claims_table_shows_a_diverged_judging_run() -> None:
    """When the rerun at the best fit diverges (no claims), the section still builds, with
    the defaults' values beside "run diverged" rather than failing."""
    from millvib.reproduce.calib_report import _claim_rows
    from millvib.reproduce.report import Claim

    d = [Claim("k1", "Fig. 1", "first", "1e-8 m", "2e-8 m", "partly"),
         Claim("k2", "Fig. 2", "second", "3e-8 m", "3e-8 m", "agree")]
    rows = _claim_rows(d, [])
    assert rows == (("k1: first", "1e-8 m", "2e-8 m", "partly", "run diverged", "n/a"),
                    ("k2: second", "3e-8 m", "3e-8 m", "agree", "run diverged", "n/a"))
    assert _claim_rows([], d)[1] == ("k2: second", "3e-8 m", "run diverged", "n/a",
                                     "3e-8 m", "agree")



class _StopError(Exception):
    pass


def _design_spec(rep: Reproducer) -> SweepSpec:
    """The spec of the reproduction's Fig. 21 design sweep (not run)."""
    seen: list[SweepSpec] = []

    def keep(key: str, spec: SweepSpec) -> None:
        seen.append(spec)
        raise _StopError

    rep._sweep = keep  # type: ignore[method-assign,assignment]
    with pytest.raises(_StopError):
        rep.design()
    return seen[0]


@pytest.mark.parametrize("y0", [0.0, 0.01])
def test_runs_settle_as_the_reproduction_settles(tmp_path: Path, y0: float) -> None:
    """A candidate's runs settle as the reproduction's sweeps of the same parameters: the
    profile's settling time without a horizontal preload (the quick one's 0.2 s, shorter
    than the 0.3 s of a single run), and 13.8 decay times of the slowest mode (from the
    modes' damping ratios) with one, for the waterfalls and the 100 r/min runs alike."""
    from millvib.operating import operating_point
    from millvib.parameters import CompoundFault

    assert QUICK_CALIBRATION.settle_s == QUICK.settle_s == 0.2
    base, aspect = with_unknowns(Parameters(), ["preload_y0_mm"], [y0])
    specs = cr.candidate_specs(cr.Candidate(base, aspect), SolverSettings(),
                               QUICK_CALIBRATION, indicators=True)
    if y0 == 0.0:
        waterfall, slow = 0.2, 0.3
    else:
        modal = operating_point(base).modal
        rate = min(z * 2 * math.pi * f for z, f in
                   zip(modal.damping_ratios, modal.natural_frequencies_hz, strict=True))
        waterfall = slow = math.log(1e6) / rate
        assert waterfall > 0.3
    assert set(specs) == {"waterfall_in4", "waterfall_in6", "waterfall_de1", "waterfall_de3",
                          "waterfall_de6", "design", "indicators"}
    for name, spec in specs.items():
        settle, window = ((waterfall, QUICK_CALIBRATION.window_s)
                          if name.startswith("waterfall_") else (slow, cr.SLOW_WINDOW_S))
        assert spec.settings.settle_s == pytest.approx(settle, rel=1e-4), name
        assert spec.settings.duration_s == pytest.approx(spec.settings.settle_s + window,
                                                        rel=1e-12), name
    # the reproduction's own sweeps on the same base settle alike
    rep = Reproducer(tmp_path / "r", QUICK, base=base)
    de3 = base.with_fault(CompoundFault.preset("de3"))
    assert (rep._spec(de3, {"speed_rpm": [1000.0]}, kind="waterfall").settings.settle_s
            == specs["waterfall_de3"].settings.settle_s)
    assert _design_spec(rep).settings.settle_s == specs["design"].settings.settle_s


def test_the_z0_line_keeps_all_its_points(monkeypatch: pytest.MonkeyPatch) -> None:
    """The z0 line of the default box runs through the defaults (its midpoint, unit 0.5, is
    the defaults' z0 0.02 mm): that candidate is taken from the defaults' run and still
    counts as one of the line's 5 points in the evidence. Here a stand-in model whose
    fig11-f2 / fig11-f1 ratio is least at the defaults' z0 (1, rising as ln(z0/0.02)^2)."""
    import millvib.reproduce.calibrate as cal
    from millvib.reproduce.calib_evidence import ratio_evidence

    keys = [r.key for r in cr.CALIBRATED]
    paper = np.array([r.value[0] for r in cr.CALIBRATED])

    def fake_evaluate(cands, *args, **kwargs):  # type: ignore[no-untyped-def]
        return list(cands)  # the candidate stands for its runs

    def fake_measure(self, c):  # type: ignore[no-untyped-def]
        z0 = c.base.operation.preload_z0_mm
        model = paper.copy()
        model[keys.index("fig11-f2")] *= (paper[keys.index("fig11-f1")]
                                           / paper[keys.index("fig11-f2")]
                                           * (1 + math.log(z0 / 0.02) ** 2))
        return model, np.array([122.7, 388.2])

    monkeypatch.setattr(cr, "evaluate", fake_evaluate)
    monkeypatch.setattr(cal.Calibrator, "_measure", fake_measure)
    res = calibrate(Parameters(), SolverSettings(), QUICK_CALIBRATION.with_budget(3),
                    judge=False)
    # budget 3: the defaults, 2^floor(log2(0.6 * 2)) = 1 Sobol point, 1 polish evaluation
    # (fewer than the 3 free unknowns + 1 a polish needs: none), and the line's 4 new points
    assert res.stage_counts() == {"default": 1, "sobol": 1, "z0-line": 4}
    assert len(res.line) == 5 and res.line[2] == 0
    z0 = [float(res.values[i][0]) for i in res.line]
    np.testing.assert_allclose(z0, [0.002, 0.002 * 10 ** 0.5, 0.02, 0.02 * 10 ** 0.5, 0.2],
                               rtol=1e-12)
    ratio = next(e for e in ratio_evidence(res) if (e.numerator, e.denominator)
                 == ("fig11-f2", "fig11-f1"))
    assert ratio.line_lo == pytest.approx(1.0, rel=1e-12)
    assert ratio.line_hi == pytest.approx(1 + math.log(10.0) ** 2, rel=1e-12)
