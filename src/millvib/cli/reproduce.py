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
    from millvib.sweep import SweepProgress


@app.command()
def reproduce(
    out_dir: Annotated[Path, typer.Option("--out", help="Folder for figures, data and report.")],
    quick: Annotated[bool, typer.Option(
        "--quick", help="Coarse grids (about a minute) instead of the paper's.")] = False,
    backend: Annotated[str, typer.Option("--backend", help="fast or reference.")] = "fast",
    json: Annotated[bool, typer.Option(
        "--json", help="Print a machine-readable summary (files, verdict counts).")] = False,
) -> None:
    """Regenerate the paper's Figs. 2, 5-21 and a report with one row per claim."""
    if backend not in ("fast", "reference"):
        raise MillvibError(f"--backend = {backend!r}: allowed fast or reference")
    if out_dir.exists() and not out_dir.is_dir():
        raise MillvibError(f"--out = {str(out_dir)!r}: exists and is not a folder")
    parent = out_dir.resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise MillvibError(f"--out = {str(out_dir)!r}: folder {str(parent)!r} is missing or "
                           "not writable")
    from millvib.reproduce.pipeline import reproduce as run_reproduction

    # Some thirty sweeps: in a log, one line per quarter of each is enough.
    with progress_display(step_percent=25) as display:

        def progress(name: str) -> Callable[[SweepProgress], None]:
            update = display.task(name)

            def on_sweep(p: SweepProgress) -> None:
                update(p.done_steps, p.total_steps, f"{p.done}/{p.total} runs")

            return on_sweep

        with one_line_warnings():
            rep, md, page = run_reproduction(out_dir, quick=quick, backend=backend,
                                             notify=display.note, progress=progress)
    if json:
        summary: dict[str, object] = {
            "report_md": str(md), "report_html": str(page), "figures": len(rep.figures),
            "elapsed_s": rep.timings["total"], "profile": "quick" if quick else "full",
            "backend": backend, "claims": len(rep.claims),
            "verdicts": {v: sum(c.verdict == v for c in rep.claims)
                         for v in ("agree", "partly", "differ")},
        }
        emit_json(summary)
        return
    out.print(f"wrote {md} and {page} ({len(rep.figures)} figures) in "
              f"{rep.timings['total']:.0f} s", markup=False)
