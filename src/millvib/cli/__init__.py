"""Command-line interface: thin typer commands over the Python API."""

from millvib.cli import commands as _commands  # noqa: F401  (registers the commands)
from millvib.cli.app import app, main

__all__ = ["app", "main"]
