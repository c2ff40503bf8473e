"""Smoke test of ``millvib reproduce --quick``: every figure and a row for every claim."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from millvib.cli import main
from millvib.reproduce.paper_values import PAPER_CLAIMS
from millvib.reproduce.report import claim_rows

FIGURES = ["fig02_release.png", "fig05_de1_100rpm.png", "fig06_in5_1225rpm.png",
           "fig07_in5_1470rpm.png", *(f"fig{8 + i:02d}_waterfall_in{i + 1}.png" for i in range(6)),
           *(f"fig{14 + i:02d}_waterfall_de{i + 1}.png" for i in range(6)),
           "fig20_indicators.png", "fig21_design.png", "preload_sensitivity.png"]

#: Claims the report must have a row for (by the words of its "where" and "claim" cells).
CLAIMS = [
    ("Sec. 4", "natural frequency f1"), ("Sec. 4", "natural frequency f2"),
    ("Fig. 2", "release over the outer pit"),
    ("Fig. 5", "12 x BPFO"),
    ("Fig. 6", "6 x f_axis"), ("Fig. 7", "5 x f_axis"),
    ("Fig. 12", "super-harmonic resonances at 1225 and 1470"),
    ("Fig. 13", "f2 super-harmonic resonances near 1275"),
    ("Fig. 13", "1x, 2x and 3x f_axis grow with speed"),
    ("Fig. 13", "3x f_axis amplitude is the largest"),
    ("Figs. 8-11", "grow with the inner pit area"),
    ("Figs. 14-19", "grow from de1 to de6"),
    ("Fig. 19", "de6: BPFO primary resonance at f1"),
    ("Fig. 14", "8.3e-9 m and, later, 8.2e-8 m"),
    ("Fig. 20", "peak acceleration"), ("Fig. 20", "rms acceleration"),
    ("Fig. 20", "crest factor"), ("Fig. 20", "kurtosis"),
    ("Fig. 21", "grows with the contact angle"),
    ("Fig. 21", "Z = 35"), ("Fig. 21", "Z = 37"), ("Fig. 21", "Z = 46"),
    ("Preload study", "for every preload"),
]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    return out


def test_every_figure_is_made(report: Path) -> None:
    for name in FIGURES:
        path = report / "figures" / name
        assert path.exists(), name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_has_a_row_for_every_claim(report: Path) -> None:
    rows = claim_rows((report / "report.md").read_text())
    for where, words in CLAIMS:
        assert any(f"| {where} |" in row and words in row for row in rows), (where, words)
    for row in rows:
        assert any(f"| {v} |" in row for v in ("agree", "partly", "differ")), row
    html = (report / "report.html").read_text()
    assert html.count('<tr id="claim-') == len(rows)


def test_report_rows_follow_the_table_of_claims(report: Path) -> None:
    # On the quick grids every row of the table gives a claim (none is skipped for want of a
    # roller count or a preload), in the table's order.
    rows = claim_rows((report / "report.md").read_text())
    assert len(rows) == len(PAPER_CLAIMS)
    for row, table in zip(rows, PAPER_CLAIMS, strict=True):
        assert row.split(" | ")[1] == table.figure, (row, table.key)


def test_rerun_reuses_finished_sweeps(report: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["reproduce", "--quick", "--out", str(report)]) == 0
    assert "waterfall_de6: reusing" in capsys.readouterr().err


def test_preload_study_settles_its_horizontal_preload(report: Path) -> None:
    """The (y0 = 0.01, z0 = 0.02) rows start their steady window after the static-load
    transient: 13.8 decay times of the slowest mode, from the modes' damping ratios
    (not from the settling function); the y0 = 0 rows keep the profile's settling time."""
    import math

    import xarray as xr

    from millvib.operating import operating_point
    from millvib.parameters import Operation, Parameters

    modal = operating_point(Parameters(operation=Operation(preload_y0_mm=0.01,
                                                           preload_z0_mm=0.02))).modal
    rate = min(z * 2 * math.pi * f for z, f in
               zip(modal.damping_ratios, modal.natural_frequencies_hz, strict=True))
    expected = math.log(1e6) / rate
    for name in ("preload_y0.01_z0.02_indicators", "preload_y0.01_z0.02_de3"):
        with xr.open_dataset(report / "data" / f"{name}.nc") as ds:
            assert ds.attrs["settings.settle_s"] == pytest.approx(expected, rel=1e-4), name
    with xr.open_dataset(report / "data" / "preload_y0_z0.04_de3.nc") as ds:
        assert ds.attrs["settings.settle_s"] == pytest.approx(0.2)


def test_calibrate_adds_its_section(report: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A budget of 3: the defaults, a Sobol design of 2^floor(log2(0.6 * 2)) = 1 point and 1
    # polish evaluation, fewer than the 3 free unknowns + 1 a polish needs, so none; besides
    # the budget, the 5-point z0 line through the defaults, whose midpoint is the defaults.
    capsys.readouterr()
    assert main(["reproduce", "--quick", "--out", str(report), "--calibrate",
                 "--calibration-budget", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    cal = summary["calibration"]
    assert cal["profile"] == "quick" and cal["candidates"] == 6
    assert cal["candidates_by_stage"] == {"default": 1, "sobol": 1, "z0-line": 4}
    assert set(cal["best"]) == {"preload_z0_mm", "preload_y0_mm", "inner_aspect"}
    # the defaults' amplitudes are several times the paper's (the claims table): a smaller
    # z0 on the line fits better, so the best fit is not the defaults
    assert cal["misfit_best"] < cal["misfit_default"]
    assert cal["best"]["preload_z0_mm"] < 0.02
    md = (report / "report.md").read_text()
    section = md.split("\n## Calibration\n")[1].split("\n## ")[0]
    for words in ("| z0 (axial initial deformation) | 0.02 mm |", "Misfit at the defaults",
                  "4 more for a 5-point line of z0 alone through the defaults",
                  "z0 from 0.002 to 0.2 mm",
                  "The defaults are kept unchanged", "| fig11-f1: S = 315 pi",
                  "Claims that no setting in the searched box reproduces",
                  "| fig11-f2 / fig11-f1 | 0.772 |", "Natural frequency ratio f2/f1"):
        assert words in section, words
    assert 'id="calibration"' in (report / "report.html").read_text()
    assert (report / "data" / "calibration_quick.nc").exists()
    # The claims table is the same as without the calibration.
    assert len(claim_rows(md)) == len(PAPER_CLAIMS)
