"""Shared pieces of the diagnosis tests: running ``millvib`` in this process."""

from __future__ import annotations

import contextlib
import io
import traceback
from collections.abc import Sequence
from dataclasses import dataclass

import pytest


@dataclass(frozen=True)
class Run:
    code: int
    stdout: str
    stderr: str


def run_main(args: Sequence[str]) -> Run:
    """``millvib ARGS`` through :func:`millvib.cli.main` in this process (a traceback that
    the console script would print lands in stderr)."""
    from millvib.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception:
            traceback.print_exc(file=err)
            code = 1
    return Run(code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def millvib_main():
    return run_main
