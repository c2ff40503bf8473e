"""Command-line interface: thin typer commands over the Python API."""

from millvib.cli import analyze as _analyze  # noqa: F401  (registers analyze)
from millvib.cli import commands as _commands  # noqa: F401  (registers the commands)
from millvib.cli import identify as _identify  # noqa: F401  (registers identify)
from millvib.cli import reproduce as _reproduce  # noqa: F401  (registers reproduce)
from millvib.cli import sweeps as _sweeps  # noqa: F401  (registers the sweep commands)
from millvib.cli.app import app, main

__all__ = ["app", "main"]
