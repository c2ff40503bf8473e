"""The ``millvib`` command for the run-up tests, in a separate process."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

CLI = [sys.executable, "-c", "import sys; from millvib.cli import main; sys.exit(main())"]


@dataclass(frozen=True)
class Result:
    code: int
    stdout: str
    stderr: str


@pytest.fixture
def run_millvib(tmp_path: Path) -> Callable[[Sequence[str]], Result]:
    """Run ``millvib ARGS`` in ``tmp_path`` and return its status and output."""

    def run(args: Sequence[str]) -> Result:
        proc = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=300,
                              check=False, cwd=tmp_path)
        return Result(proc.returncode, proc.stdout, proc.stderr)

    return run
