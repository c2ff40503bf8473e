"""The project's documents stand on their own: README, CONTRIBUTING, docs/ and the source
docstrings cite nothing outside the repository.

Rules, for every scanned file:
- a Markdown link or image with a relative target points at a file or folder of the
  repository (no ``..`` out of it);
- no path leaves the repository (``../x``) or names a place on some machine (``/work/...``,
  ``~/...``);
- every document named (``*.md``, ``*.txt``) is a file of the repository, except
  the report that ``millvib reproduce`` writes (``report.md``).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: Document names that are outputs of millvib, not files of the repository.
OUTPUT_DOCUMENTS = {"report.md", "report.txt"}

_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
_UP = re.compile(r"(?<![\w.])\.\./[\w.-]")
_ABSOLUTE = re.compile(r"(?<![\w.:/<>\[-])(?:/(?:work|home|tmp|opt|mnt|srv|data|root|Users|"
                       r"var|usr)/[\w.-]+|~/[\w.-]+)")
_DOCUMENT = re.compile(r"(?<![\w./-])((?:[\w-]+/)*[\w-]+\.(?:md|txt))\b")


def _scanned() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").rglob("*.md"))]
    files += sorted(p for p in (ROOT / "src").rglob("*.py") if "egg-info" not in str(p))
    files += sorted((ROOT / "benchmarks").rglob("*.py"))
    return [p for p in files if p.is_file()]


def _exists(name: str, where: Path) -> bool:
    return any((base / name).exists() for base in (where.parent, ROOT, ROOT / "src" / "millvib",
                                                   ROOT / "docs"))


def problems(path: Path) -> list[str]:
    """What in ``path`` refers outside the repository (empty when nothing does)."""
    text = path.read_text(encoding="utf-8")
    found = []
    for target in _LINK.findall(text):
        if re.match(r"^(https?:|mailto:|#)", target) or "{" in target:  # "{": a template
            continue
        resolved = (path.parent / target.split("#")[0]).resolve()
        if not resolved.is_relative_to(ROOT) or not resolved.exists():
            found.append(f"link to {target}")
    found += [f"path {m.group(0)!r}" for m in _UP.finditer(text)]
    found += [f"path {m.group(0)!r}" for m in _ABSOLUTE.finditer(text)]
    for m in _DOCUMENT.finditer(text):
        name = m.group(1)
        if Path(name).name not in OUTPUT_DOCUMENTS and not _exists(name, path):
            found.append(f"document {name!r}")
    return found


@pytest.mark.parametrize("path", _scanned(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_reference_outside_the_repository(path):
    assert problems(path) == []


@pytest.mark.parametrize("text", [
    "The specification (`shared/model-spec.md`) fixes it.",
    "See ../shared/model-spec.md for the reading.",
    "Read /work/shared/paper/hou-2022.txt first.",
    "[the spec](../outside.md)",
    "[notes](docs/missing.md)",
])
def test_the_scan_finds_outside_references(tmp_path, text):
    page = tmp_path / "page.md"
    page.write_text(text, encoding="utf-8")
    assert problems(page)


def test_the_scan_accepts_references_inside(tmp_path):
    sample = tmp_path / "page.md"
    sample.write_text("`docs/parameters.md`, paper/report.md, `mill/model.py`, [units](#units),"
                      " [site](https://example.org), `de3.nc`", encoding="utf-8")
    assert problems(sample) == []
