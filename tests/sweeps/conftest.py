"""Shared pieces of the sweep tests: tiny settings that make a run take well under a second
on the reference backend, and a way to start the ``millvib`` CLI as a separate process."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from millvib.parameters import SolverSettings

#: Coarse resolution rule (stable: RK4 needs > 2.2 steps per period) so that a 0.2 s run at
#: 100-300 r/min is 1-3 thousand steps. The physics is not converged; the tests compare
#: sweeps with sweeps, never with the paper.
TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)

TINY_TOML = """\
[run]
backend = "reference"
steps_per_period = 8
steps_per_event = 4
"""

#: Starts the CLI without the console script (and without a main script file that spawned
#: worker processes would import again).
CLI = [sys.executable, "-c", "import sys; from millvib.cli import main; sys.exit(main())"]


@pytest.fixture(scope="session")
def tiny() -> SolverSettings:
    return TINY


@pytest.fixture
def tiny_config(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_TOML, encoding="utf-8")
    return path


class Cli:
    """The ``millvib`` command in a subprocess."""

    def start(self, args: Sequence[str], cwd: Path) -> subprocess.Popen[str]:
        """Start ``millvib ARGS`` (stdout and stderr captured)."""
        return subprocess.Popen([*CLI, *args], cwd=cwd, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)

    def run(self, args: Sequence[str], cwd: Path, timeout: float = 120
            ) -> subprocess.CompletedProcess[str]:
        """Run ``millvib ARGS`` to completion."""
        return subprocess.run([*CLI, *args], cwd=cwd, capture_output=True, text=True,
                              timeout=timeout, check=False)


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli()
