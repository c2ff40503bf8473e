"""``millvib reproduce``: the paper's figures and claims from the model."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

from millvib.cli.app import app, err_console, one_line_warnings, out
from millvib.errors import MillvibError

if TYPE_CHECKING:
    from millvib.sweep import SweepProgress


@app.command()
def reproduce(
    out_dir: Annotated[Path, typer.Option("--out", help="Folder for figures, data and report.")],
    quick: Annotated[bool, typer.Option(
        "--quick", help="Coarse grids (about 2 minutes) instead of the paper's.")] = False,
    backend: Annotated[str, typer.Option("--backend", help="fast or reference.")] = "fast",
) -> None:
    """Regenerate the paper's Figs. 2, 5-21 and a report with one row per claim."""
    from millvib.reproduce.pipeline import reproduce as run_reproduction

    if backend not in ("fast", "reference"):
        raise MillvibError(f"--backend = {backend!r}: allowed fast or reference")
    if out_dir.exists() and not out_dir.is_dir():
        raise MillvibError(f"--out = {str(out_dir)!r}: exists and is not a folder")
    parent = out_dir.resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise MillvibError(f"--out = {str(out_dir)!r}: folder {str(parent)!r} is missing or "
                           "not writable")
    with Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
                  TimeElapsedColumn(), console=err_console, transient=True) as bar:

        def notify(message: str) -> None:
            bar.console.print(message, markup=False)

        def progress(name: str) -> Callable[[SweepProgress], None]:
            task = bar.add_task(name, total=None)

            def update(p: SweepProgress) -> None:
                bar.update(task, total=p.total_steps, completed=p.done_steps)

            return update

        with one_line_warnings():
            rep, md, page = run_reproduction(out_dir, quick=quick, backend=backend,
                                             notify=notify, progress=progress)
    out.print(f"wrote {md} and {page} ({len(rep.figures)} figures) in "
              f"{rep.timings['total']:.0f} s", markup=False)
