"""Command-line interface: thin typer commands over the Python API."""

from millvib.cli import commands as _commands  # noqa: F401  (registers the commands)
from millvib.cli import reproduce as _reproduce  # noqa: F401  (registers reproduce)
from millvib.cli import runup as _runup  # noqa: F401  (registers runup)
from millvib.cli import sweeps as _sweeps  # noqa: F401  (registers the sweep commands)
from millvib.cli.app import app, main

__all__ = ["app", "main"]
