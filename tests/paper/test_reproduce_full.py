"""The full reproduction (the paper's grids, several minutes): run with ``pytest -m slow``."""

from __future__ import annotations

from pathlib import Path

import pytest

from millvib.cli import main
from millvib.reproduce.report import claim_rows

#: Claims the model reproduces on the paper's grids (see the report for the others).
REPRODUCED = [
    "natural frequency f1", "natural frequency f2", "release over the outer pit",
    "the largest displacement component is 12 x BPFO", "the largest component is 6 x f_axis",
    "the largest component is 5 x f_axis", "the 6x resonance at 1225 r/min is stronger",
    "grow with the inner pit area",
    "the 3x f_axis amplitude is the largest", "the inner-race line (BPFI) drives",
    "grow from de1 to de6", "rms acceleration against severity turns at de4",
    "grows with the contact angle",
]


@pytest.mark.slow
def test_full_reproduction(tmp_path: Path) -> None:
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    rows = claim_rows((tmp_path / "report.md").read_text())
    for words in REPRODUCED:
        matching = [row for row in rows if words in row]
        assert matching, words
        assert all("| agree |" in row for row in matching), matching
