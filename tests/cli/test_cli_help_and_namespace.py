"""Help texts that read whole, a package namespace without helpers, and a .gitignore that
keeps what the README's commands write out of ``git status``."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _commands():
    import click
    import typer.main

    from millvib.cli import _load_app

    def walk(group, prefix=""):
        for name, cmd in group.commands.items():
            yield prefix + name, cmd
            if isinstance(cmd, click.Group):
                yield from walk(cmd, f"{prefix}{name} ")

    return list(walk(typer.main.get_command(_load_app())))


def test_every_short_help_is_the_whole_first_paragraph():
    """click shortens a command's help to its first sentence, ending at the first word that
    ends in a dot: a first paragraph such as "... the paper's Figs. 2, 5-21 ..." would be
    listed as "the paper's Figs."."""
    for name, cmd in _commands():
        first = " ".join((cmd.help or "").split("\n\n")[0].split())
        assert cmd.get_short_help_str(limit=10_000) == first, name


def test_no_option_shows_a_python_type_as_its_metavar():
    import click

    for name, cmd in _commands():
        ctx = click.Context(cmd)
        for p in cmd.params:
            if isinstance(p, click.Option):
                metavar = str(p.make_metavar(ctx))
                assert not re.search(r"list|tuple|dict|\[", metavar), (name, p.name, metavar)


def test_bounds_metavar_in_the_help(millvib_cli):
    r = millvib_cli(["identify", "--help"])
    assert r.code == 0
    assert "--bounds KEY=LO:HI" in r.stdout and "list[str]" not in r.stdout


def test_dir_of_the_package_lists_the_api_not_its_helpers():
    import millvib

    names = dir(millvib)
    assert set(millvib.__all__) <= set(names)
    for helper in ("sys", "types", "Any", "TYPE_CHECKING", "import_module", "annotations",
                   "_sys", "_types", "_typing", "_LAZY", "_Package", "_version"):
        assert helper not in names, helper
    assert [n for n in names if not n.startswith("__")] == sorted(
        n for n in names if not n.startswith("__"))


def _readme_outputs() -> set[str]:
    """Every path the README's shell and Python commands write: --out/--plot values,
    shell redirections and the files the Python lines save."""
    text = (ROOT / "README.md").read_text()
    paths: set[str] = set()
    for lang, block in re.findall(r"```(bash|python)\n(.*?)```", text, re.S):
        if lang == "bash":
            paths |= set(re.findall(r"--(?:out|plot) (\S+)", block))
            paths |= set(re.findall(r" > ([\w./-]+)", block))
        paths |= set(re.findall(r"\.(?:plot|to_csv|to_netcdf|savefig)\(['\"]([^'\"]+)['\"]",
                                block))
    return {p for p in paths if not p.startswith(("/", "$", "-"))}


def test_readme_outputs_are_ignored_and_nothing_tracked_is():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: .gitignore cannot be checked with git")
    outputs = _readme_outputs()
    # a few the README writes, checked by name, so that the parsing above cannot lose them
    assert {"run.png", "mill.toml", "paper/", "chock.csv", "runup.pdf", "de3.nc",
            "speeds.csv", "fit.png"} <= outputs
    probe = sorted(p.rstrip("/") + ("/report.md" if p.endswith("/") else "") for p in outputs)
    r = subprocess.run(["git", "check-ignore", "--no-index", "-v", *probe], cwd=ROOT,
                       capture_output=True, text=True, check=False)
    ignored = {line.split("\t")[-1] for line in r.stdout.splitlines()}
    assert set(probe) - ignored == set()
    tracked = subprocess.run(["git", "ls-files", "-ci", "--exclude-standard"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout
    assert tracked == ""
