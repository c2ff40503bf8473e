"""``millvib reproduce``: the paper's figures and claims from the model."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from millvib.cli.app import app, emit_json, one_line_warnings, out, progress_display
from millvib.errors import MillvibError

if TYPE_CHECKING:
    from millvib.reproduce.calibrate import CalibrationResult
    from millvib.sweep import SweepProgress

#: Bounds of --calibration-budget [candidates].
MIN_BUDGET, MAX_BUDGET = 2, 10_000


def calibration_summary(res: CalibrationResult) -> dict[str, object]:
    """The calibration part of the JSON summary (:meth:`CalibrationResult.to_dict`)."""
    return res.to_dict()


@app.command()
def reproduce(
    out_dir: Annotated[Path, typer.Option("--out", help="Folder for figures, data and report.")],
    quick: Annotated[bool, typer.Option(
        "--quick", help="Coarse grids (about 30 s) instead of the paper's.")] = False,
    backend: Annotated[str, typer.Option("--backend", help="fast or reference.")] = "fast",
    json: Annotated[bool, typer.Option(
        "--json", help="Print a machine-readable summary (files, verdict counts).")] = False,
    calibrate: Annotated[bool, typer.Option(
        "--calibrate", help="Also fit z0, y0 and the pit aspect a/b to the printed amplitudes "
        "(about 10 minutes; with --quick about 1) and add a Calibration section.")] = False,
    budget: Annotated[int | None, typer.Option(
        "--calibration-budget", help="Candidates the calibration evaluates in all (default: "
        "the profile's: 176, with --quick 96).")] = None,
    f2_study: Annotated[bool, typer.Option(
        "--f2-study", help="Also measure which single input or reading of Table 1, eqs. (9), "
        "(21), the time step or the plotted spectrum brings the f2/f1 resonance ratios of "
        "Figs. 11-19 to the paper's (about 1 minute with --quick) and add an f2 study "
        "section.")] = False,
) -> None:
    """Regenerate the paper's figures and report.

    Figures 2 and 5 to 21 of the paper and a report with one row per claim.
    """
    if backend not in ("fast", "reference"):
        raise MillvibError(f"--backend = {backend!r}: allowed fast or reference")
    if budget is not None and not calibrate:
        raise MillvibError(f"--calibration-budget = {budget}: only with --calibrate")
    if budget is not None and not MIN_BUDGET <= budget <= MAX_BUDGET:
        raise MillvibError(f"--calibration-budget = {budget}: allowed {MIN_BUDGET} to "
                           f"{MAX_BUDGET} candidates")
    if out_dir.exists() and not out_dir.is_dir():
        raise MillvibError(f"--out = {str(out_dir)!r}: exists and is not a folder")
    parent = out_dir.resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise MillvibError(f"--out = {str(out_dir)!r}: folder {str(parent)!r} is missing or "
                           "not writable")
    from millvib.reproduce.reproduction import reproduce as run_reproduction

    # Some thirty sweeps: in a log, one line per quarter of each is enough.
    with progress_display(step_percent=25) as display:

        def progress(name: str) -> Callable[[SweepProgress], None]:
            update = display.task(name)

            def on_sweep(p: SweepProgress) -> None:
                update(p.done_steps, p.total_steps, f"{p.done}/{p.total} runs")

            return on_sweep

        with one_line_warnings():
            rep, md, page = run_reproduction(out_dir, quick=quick, backend=backend,
                                             notify=display.note, progress=progress,
                                             calibrate=calibrate, calibration_budget=budget,
                                             f2=f2_study)
    if json:
        summary: dict[str, object] = {
            "report_md": str(md), "report_html": str(page), "figures": len(rep.figures),
            "elapsed_s": rep.timings["total"], "profile": "quick" if quick else "full",
            "backend": backend, "claims": len(rep.claims),
            "verdicts": {v: sum(c.verdict == v for c in rep.claims)
                         for v in ("agree", "partly", "differ")},
        }
        if rep.calibration is not None:
            summary["calibration"] = calibration_summary(rep.calibration)
        if rep.f2_study is not None:
            summary["f2_study"] = [
                {"change": r.name, "f1_hz": r.f1_hz, "f2_hz": r.f2_hz,
                 "ratios": dict(zip(("fig11", "fig16", "fig19"), r.ratios, strict=True)),
                 "agree": r.agree, "judged": r.judged, "full_agree": r.full_agree,
                 "full_claims": r.full_claims} for r in rep.f2_study.rows]
        emit_json(summary)
        return
    out.print(f"wrote {md} and {page} ({len(rep.figures)} figures) in "
              f"{rep.timings['total']:.0f} s", markup=False)
