"""The shape of the source tree: no module longer than the limit CONTRIBUTING.md states.

Import cycles (also between the modules of one package) and the layer order are checked by
``lint-imports`` with the contracts in ``pyproject.toml``."""

from __future__ import annotations

from pathlib import Path

import millvib

#: Longest module, in lines (CONTRIBUTING.md: "one job a module").
MAX_MODULE_LINES = 450

SRC = Path(millvib.__file__).parent


def test_no_module_over_the_limit() -> None:
    long = {str(p.relative_to(SRC)): n for p in sorted(SRC.rglob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_the_check_sees_the_tree() -> None:
    """The test above reads the package's own modules (not an empty folder)."""
    modules = list(SRC.rglob("*.py"))
    assert len(modules) > 50
    assert (SRC / "simulate.py") in modules
