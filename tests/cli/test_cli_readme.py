"""The README's commands work as written: its shell blocks, in order, start with the two
install commands and activate the environment before the first bare ``millvib``; every
``millvib`` line parses (command, options, values) as the CLI would; every Python block
compiles and imports names that exist. (Running them all is the fresh-clone check, too long
for a test.)"""

from __future__ import annotations

import ast
import importlib
import re
import shlex
from pathlib import Path

import pytest
import typer.main

from millvib.cli import _load_app

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def _shell_lines() -> list[str]:
    return [ln.strip() for block in _blocks("bash") for ln in block.splitlines() if ln.strip()]


def _millvib_lines() -> list[list[str]]:
    commands = []
    for line in _shell_lines():
        words = shlex.split(line, comments=True)
        if words and words[0] == "millvib":
            for stop in (">", "|", "&&", ";"):
                if stop in words:
                    words = words[:words.index(stop)]
            commands.append(words[1:])
    return commands


def test_first_two_commands_install_and_run():
    lines = _shell_lines()
    assert lines[0].startswith("python3 -m venv .venv && .venv/bin/pip install -e . && "
                               ".venv/bin/millvib simulate")
    assert lines[1].startswith('python3 -m venv .venv && .venv/bin/pip install -e ".[test]" '
                               "&& .venv/bin/python -m pytest")


def test_environment_is_activated_before_the_tour():
    lines = _shell_lines()
    first_bare = next(i for i, ln in enumerate(lines) if ln.startswith("millvib "))
    assert "source .venv/bin/activate" in lines[:first_bare]


@pytest.mark.parametrize("args", _millvib_lines(), ids=lambda a: " ".join(a)[:60])
def test_millvib_line_parses(args):
    """Parse the line with the CLI's own parser (types, choices, required options), down to
    the sub-command, without running it."""
    command = typer.main.get_command(_load_app())
    try:
        ctx = command.make_context("millvib", list(args))
        rest = _remaining(ctx)
        while rest and hasattr(command, "get_command"):
            sub = command.get_command(ctx, rest[0])
            assert sub is not None, f"unknown command {rest[0]!r}"
            ctx = sub.make_context(rest[0], rest[1:], parent=ctx)
            command = sub
            rest = _remaining(ctx)
    except typer.Exit as exc:  # an eager option such as --version
        assert exc.exit_code == 0
        return
    assert rest == [], f"left over: {rest}"


def _remaining(ctx) -> list[str]:
    """The words a group left for its sub-command (the attribute moved between click
    versions)."""
    protected = getattr(ctx, "_protected_args", None)
    if protected is None:
        protected = getattr(ctx, "protected_args", [])
    return list(protected) + list(ctx.args)


@pytest.mark.parametrize("index", range(len(_blocks("python"))))
def test_python_block_imports_exist(index):
    source = _blocks("python")[index]
    tree = ast.parse(source)  # it compiles
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name), f"{node.module}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                importlib.import_module(alias.name)
