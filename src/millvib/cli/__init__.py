"""Command-line interface: thin typer commands over the Python API.

Modules: ``app`` (the typer application, global options, error handling, progress and
JSON helpers), ``commands`` (config, frequencies, simulate, plot), ``sweeps`` (waterfall,
indicators, design), ``reproduce`` (the paper's figures and report), ``analyze``
(diagnosis of a recording), ``runup`` (variable-speed runs) and ``identify`` (fault sizes
fitted to a recording).

Importing this package is cheap: the commands, and with them numpy, numba, xarray, dask and
matplotlib, load when :func:`main` runs (or :data:`app` is first used), so that an early
Ctrl-C is one line and exit status 130.
"""

from __future__ import annotations

import atexit
import gc
import sys
from collections.abc import Sequence
from typing import Any

__all__ = ["app", "main"]

#: Garbage-collector thresholds while a command runs (Python's are 700, 10, 10). Starting a
#: command makes some 180 000 long-lived objects (numba, xarray, pydantic, typer); with
#: Python's thresholds the collector scans them all again and again while they are made,
#: 0.1-0.2 s of every command. Young cycles are still collected every 5000 allocations.
GC_THRESHOLDS = (5000, 20, 100)
_frozen_at_exit: list[bool] = []


def _load_app() -> Any:
    """The typer application with every command registered."""
    from millvib.cli import analyze as _analyze  # noqa: F401  (registers analyze)
    from millvib.cli import commands as _commands  # noqa: F401  (registers the commands)
    from millvib.cli import identify as _identify  # noqa: F401  (registers identify)
    from millvib.cli import monitor as _monitor  # noqa: F401  (registers monitor)
    from millvib.cli import reproduce as _reproduce  # noqa: F401  (registers reproduce)
    from millvib.cli import runup as _runup  # noqa: F401  (registers runup)
    from millvib.cli import sweeps as _sweeps  # noqa: F401  (registers the sweep commands)
    from millvib.cli.app import app

    return app


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``millvib`` console script; returns the exit status."""
    previous = gc.get_threshold()
    gc.set_threshold(*GC_THRESHOLDS)
    if not _frozen_at_exit:
        # Last of the exit handlers: the interpreter's teardown then skips its full
        # collections over every object of the process (0.2-0.3 s, most of the teardown).
        # Every file millvib writes is closed before its command returns.
        atexit.register(gc.freeze)
        _frozen_at_exit.append(True)
    try:
        return _main(argv)
    finally:
        gc.set_threshold(*previous)


def _main(argv: Sequence[str] | None) -> int:
    try:
        _load_app()
        from millvib.cli.app import main as run
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted\n")
        return 130
    return run(argv)


def __getattr__(name: str) -> Any:
    if name == "app":
        return _load_app()
    raise AttributeError(f"module 'millvib.cli' has no attribute {name!r}")
