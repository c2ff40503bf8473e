"""Running the ``millvib`` command: the installed console script in a subprocess, or, where
the script is not on PATH, :func:`millvib.cli.main` in this process."""

from __future__ import annotations

import contextlib
import io
import subprocess
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import pytest


@dataclass(frozen=True)
class CliResult:
    code: int
    stdout: str
    stderr: str


CliRunner = Callable[[Sequence[str]], CliResult]

#: The console script, if installed.
from console_script import MILLVIB  # noqa: E402


def _run_subprocess(args: Sequence[str]) -> CliResult:
    assert MILLVIB is not None
    proc = subprocess.run([MILLVIB, *args], capture_output=True, text=True, timeout=300,
                          check=False)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def _run_in_process(args: Sequence[str]) -> CliResult:
    from millvib.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # what the console script would turn into a status
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception:
            traceback.print_exc(file=err)  # the console script would print a traceback
            code = 1
    return CliResult(code, out.getvalue(), err.getvalue())


def run_millvib(args: Sequence[str]) -> CliResult:
    """Run ``millvib ARGS`` and return its exit status, stdout and stderr."""
    if MILLVIB is not None:
        return _run_subprocess(args)
    return _run_in_process(args)


@pytest.fixture(scope="session")
def millvib_cli() -> CliRunner:
    return run_millvib


@pytest.fixture(scope="session")
def runs_in_subprocess() -> bool:
    """Whether :func:`run_millvib` uses a subprocess (so several may run at once)."""
    return MILLVIB is not None
