"""The f2 study: its rows are what the runs give, measured by hand here; a reading of x2
relative to x1 is an independent simulation's; the RK4 damping it reports is the scheme's;
and its report section renders the numbers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from millvib.errors import MillvibError
from millvib.mill.structure import modal_analysis
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce import calib_runs as cr
from millvib.reproduce import f2_report as fr
from millvib.reproduce import f2_study as fs
from millvib.reproduce.calib_space import CalibrationProfile, fault
from millvib.reproduce.measures import source_slopes
from millvib.reproduce.report import Claim, render_html, render_markdown
from millvib.simulate import natural_frequencies, simulate

#: The quick calibration profile's runs: a 0.5 s window, one speed per crossing.
TINY = CalibrationProfile("tiny", sobol_points=1, polish_evals=0, window_s=0.5, settle_s=0.2,
                          offsets=(0.0,))
BASE, SETTINGS = Parameters(), SolverSettings()
ASPECT = 2.5 / 3.5  # the presets' a/b


def _variants() -> list[fs.Variant]:
    return [fs.Variant("defaults", "-", BASE, SETTINGS),
            fs.Variant("fixed step 0.5 ms", "time step", BASE,
                       dataclasses.replace(SETTINGS, dt_s=5e-4)),
            fs.Variant("x2 relative to x1", "reading", BASE, SETTINGS, signal="x2-x1"),
            fs.Variant("line peak-to-peak 2A", "reading", BASE, SETTINGS, scale=2.0)]


@pytest.fixture(scope="module")
def measured() -> list[tuple[fs.StudyRow, object]]:
    return fs.measure_variants(_variants(), TINY)  # type: ignore[return-value]


def _hand_primary(amplitude: np.ndarray, speeds: np.ndarray, freq: np.ndarray,
                  mode_hz: float) -> float:
    """The stronger primary resonance (BPFO or BPFI) at ``mode_hz``: over the speeds where
    the 1x line lies within 3 % of the mode, the largest of the three bins around it."""
    best = 0.0
    for slope in (source_slopes(BASE.bearing)[s] for s in ("BPFO", "BPFI")):
        for k, n in enumerate(speeds):
            if abs(n * slope - mode_hz) <= 0.03 * mode_hz:
                i = int(np.argmin(np.abs(freq - n * slope)))
                best = max(best, float(amplitude[k, max(i - 1, 0):i + 2].max()))
    return best


def test_default_row_is_the_hand_measured_fig11_ratio(measured) -> None:  # type: ignore[no-untyped-def]
    row, ctx = measured[0]
    ds = ctx.rep.sweeps["waterfall_in4"]
    f1, f2, _ = natural_frequencies(BASE)
    amp, speeds, freq = (ds["amplitude"].values, ds["speed_rpm"].values,
                         ds["frequency"].values)
    ratio = _hand_primary(amp, speeds, freq, f2) / _hand_primary(amp, speeds, freq, f1)
    assert row.ratios[0] == pytest.approx(ratio, rel=1e-12)
    assert row.name == "defaults" and row.judged == 27  # 24 amplitudes, 3 qualitative claims
    # the value the calibration's evidence reports at the defaults (quick profile): 2.31
    assert row.ratios[0] == pytest.approx(2.31, abs=0.01)


def test_scaling_leaves_the_ratios_and_scales_the_misfit_terms(measured) -> None:  # type: ignore[no-untyped-def]
    (d, dctx), (s, sctx) = measured[0], measured[3]
    assert s.ratios == pytest.approx(d.ratios, rel=1e-12)
    # every line amplitude doubles; the Fig. 21 peak-to-peak of the time signal does not
    vd, vs = cr.model_values(dctx), cr.model_values(sctx)
    spectral = np.array([r.measure != "design_p2p" for r in cr.CALIBRATED])
    assert spectral.sum() == 21
    assert vs[spectral] == pytest.approx(2.0 * vd[spectral], rel=1e-12)
    assert vs[~spectral] == pytest.approx(vd[~spectral], rel=1e-12)


def test_x2_reading_of_the_whole_state_is_the_batched_sweep() -> None:
    spec = cr.candidate_specs(cr.Candidate(BASE, ASPECT), SETTINGS, TINY)["waterfall_in4"]
    batched = cr.run_specs([spec])[0]
    read = fs.signal_sweeps({"waterfall_in4": spec}, ["x2"])["x2"]["waterfall_in4"]
    np.testing.assert_allclose(read["amplitude"].values, batched["amplitude"].values,
                               rtol=1e-9, atol=1e-20)


def test_relative_reading_is_an_independent_simulation_of_x2_minus_x1(measured) -> None:  # type: ignore[no-untyped-def]
    _, ctx = measured[2]
    ds = ctx.rep.sweeps["waterfall_in4"]
    spec = cr.candidate_specs(cr.Candidate(BASE, ASPECT), SETTINGS, TINY)["waterfall_in4"]
    speed = float(ds["speed_rpm"].values[0])
    run = simulate(BASE.with_fault(fault("in4", ASPECT)).with_speed(speed), spec.settings)
    u = run.steady("x2") - run.steady("x1")
    n = u.size
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)  # periodic Hann, as the waterfalls
    amp = np.abs(np.fft.rfft((u - u.mean()) * w)) * 2 / w.sum()
    got = ds["amplitude"].sel(speed_rpm=speed).values
    np.testing.assert_allclose(got[1:], amp[1:got.size], rtol=1e-9, atol=1e-20)


def test_rk4_damping_ratio_is_the_schemes_decay() -> None:
    # One RK4 step of y'' = -w^2 y, iterated: the amplitude after N steps is |R|^N.
    w, dt, steps = 2 * np.pi * 388.0, 5e-4, 2000
    y = np.array([1.0, 0.0])
    a = np.array([[0.0, 1.0], [-w * w, 0.0]])
    for _ in range(steps):
        k1 = a @ y
        k2 = a @ (y + dt / 2 * k1)
        k3 = a @ (y + dt / 2 * k2)
        k4 = a @ (y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    amplitude = math.hypot(y[0], y[1] / w)
    zeta = -math.log(amplitude) / (steps * w * dt)
    assert fs.rk4_damping_ratio(w * dt) == pytest.approx(zeta, rel=1e-6)
    # small steps: -ln|R(i theta)| = theta^6/144 + O(theta^8), so zeta -> theta^5/144
    assert fs.rk4_damping_ratio(0.05) == pytest.approx(0.05**5 / 144, rel=1e-3)


def test_fixed_step_lowers_the_f2_resonance_by_the_added_damping(measured) -> None:  # type: ignore[no-untyped-def]
    d, s = measured[0][0], measured[1][0]
    modes = modal_analysis(BASE.mill)
    w1, w2 = (2 * np.pi * f for f in modes.natural_frequencies_hz[:2])
    z1, z2 = modes.damping_ratios[:2]
    dt = 5e-4
    # a resonance peak scales as 1/(damping ratio): the scheme's damping adds to each mode's
    expect = (z2 / (z2 + fs.rk4_damping_ratio(w2 * dt))
              * (z1 + fs.rk4_damping_ratio(w1 * dt)) / z1)
    # 15 %: RK4 also lowers the numerical f2 by about 1 % at this step, so the run at the
    # nominal crossing sits slightly off the damped peak; the estimate ignores that
    assert s.ratios[0] / d.ratios[0] == pytest.approx(expect, rel=0.15)
    assert s.ratios[0] < 0.5 * d.ratios[0]


def _row(name: str, group: str, ratios: tuple[float, float, float], **kw: object
         ) -> fs.StudyRow:
    return fs.StudyRow(name, group, 122.7, 388.2, ratios, agree=3, judged=27, misfit=1.5,
                       **kw)  # type: ignore[arg-type]


def test_section_renders_the_rows_and_names_the_change_that_reaches_the_paper() -> None:
    rows = (_row("defaults", "-", (2.31, 2.5, 2.25), full_agree=16, full_claims=54),
            _row("c2 x2", "damping", (1.23, 1.33, 1.2)),
            _row("fixed step 0.5 ms", "time step", (0.778, 0.823, 0.732), full_agree=15,
                 full_claims=54, gained=("fig19-f2",), lost=("fig14-inner", "fig20-rms")),
            _row("line peak-to-peak 2A", "reading", (2.31, 2.5, 2.25), full_agree=12,
                 full_claims=54))
    study = fs.F2Study(rows, wall_s=42.0, table_ratio=2.3)
    section = fr.f2_section(study)
    md = render_markdown("t", "i", [], [], sections=[section])
    assert "## f2 study" in md and "[f2 study](#f2-study)" in md
    assert "| fixed step 0.5 ms | 122.7, 388.2 | 0.778 | 0.823 | 0.732 | 1.5 | 3 of 27 | " \
           "15 of 54 |" in md
    assert "| c2 x2 |" in md and "not run |" in md
    text = fr.findings(study)
    assert text.startswith("Single changes that bring the Fig. 11 ratio within 25 % of the "
                           "paper's: fixed step 0.5 ms (Fig. 11 0.78")
    assert "15 of 54 of the report's claims agree; newly agree: fig19-f2; no longer agree: " \
           "fig14-inner, fig20-rms)" in text
    assert "c2 x2" not in text and "16 of 54 agree" in text
    assert "line peak-to-peak 2A: 12 of 54" in text
    page = render_html("t", "i", [], [], sections=[section])
    assert '<h2 id="f2-study">f2 study</h2>' in page and "<td>0.778</td>" in page
    none = fr.findings(fs.F2Study(rows[:2], wall_s=1.0))
    assert none.startswith("No single change or reading brings the Fig. 11 ratio within "
                           "25 % of the paper's; the nearest is c2 x2 (1.23).")


def test_table_ratio_reads_the_claims_table() -> None:
    claims = [Claim("fig11-f1", "Fig. 11", "", "", "4.00e-07 m (4.3 x the paper's)", "differ"),
              Claim("fig11-f2", "Fig. 11", "", "", "9.00e-07 m (13 x the paper's)", "differ")]
    assert fs.table_ratio(claims) == pytest.approx(2.25)
    assert math.isnan(fs.table_ratio(claims[:1]))


def test_bad_arguments_name_themselves() -> None:
    with pytest.raises(MillvibError, match="signals"):
        fs.signal_sweeps({}, ["x1"])
    variant = fs.Variant("x2 relative to x1", "reading", BASE, SETTINGS, signal="x2-x1")
    with pytest.raises(MillvibError, match="not reproduced in full"):
        fs.full_claims(variant, None, None)  # type: ignore[arg-type]


def test_default_variants_cover_the_inputs_the_issue_names() -> None:
    names = [v.name for v in fs.default_variants(BASE, SETTINGS)]
    for key in ("c1", "c2", "c3", "k1", "k2", "k3", "m1", "m2", "m3"):
        assert f"{key} x0.5" in names and f"{key} x2" in names
    assert {"contact coefficient x0.5", "2 rows", "16 rows", "fixed step 0.5 ms",
            "x2 relative to x1", "x2 relative to x3", "line peak-to-peak 2A",
            "fixed step 0.5 ms and z0 0.007 mm"} <= set(names)
    assert "8 rows" not in names and names[0] == "defaults"


def test_cli_flag_runs_the_study_and_summarises_it(tmp_path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """``reproduce --f2-study --json`` (the pipeline replaced by a stand-in)."""
    import json
    from types import SimpleNamespace

    import millvib.reproduce.reproduction as pipeline
    from millvib.cli import main

    study = fs.F2Study((_row("defaults", "-", (2.31, 2.5, float("nan")), full_agree=16,
                             full_claims=54),), wall_s=1.0)

    def fake(out_dir, quick, backend, notify, progress, calibrate=False,  # type: ignore[no-untyped-def]
             calibration_budget=None, f2=False):
        assert f2 is True
        return (SimpleNamespace(figures=[], timings={"total": 2.0}, claims=[],
                                calibration=None, f2_study=study),
                out_dir / "report.md", out_dir / "report.html")

    monkeypatch.setattr(pipeline, "reproduce", fake)
    assert main(["reproduce", "--quick", "--f2-study", "--out", str(tmp_path / "q"),
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["f2_study"]
    assert rows == [{"change": "defaults", "f1_hz": 122.7, "f2_hz": 388.2,
                     "ratios": {"fig11": 2.31, "fig16": 2.5, "fig19": None}, "agree": 3,
                     "judged": 27, "full_agree": 16, "full_claims": 54}]
