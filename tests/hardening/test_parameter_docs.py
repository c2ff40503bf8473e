"""docs/parameters.md lists every config key with its valid range."""

from __future__ import annotations

from pathlib import Path

from millvib.config import KEY_DOCS, ranges_markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"


def test_parameter_doc_is_current() -> None:
    # Regenerate with: millvib config ranges > docs/parameters.md
    assert DOC.read_text(encoding="utf-8") == ranges_markdown()


def test_every_key_has_a_range() -> None:
    text = ranges_markdown()
    for section, keys in KEY_DOCS.items():
        for key in keys:
            assert f"`{section}.{key}`" in text
