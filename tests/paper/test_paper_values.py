"""The table of the paper's claims: every row names a measurement that exists, a verdict
rule the claims code has, and the values its rule needs."""

from __future__ import annotations

import string

import pytest

from millvib.reproduce import measures
from millvib.reproduce.claims import RULES
from millvib.reproduce.paper_values import BY_KEY, PAPER_CLAIMS, PaperValue
from millvib.reproduce.verdicts import judge, paper_text


def test_keys_are_unique() -> None:
    keys = [row.key for row in PAPER_CLAIMS]
    assert len(set(keys)) == len(keys)
    assert set(BY_KEY) == set(keys)


@pytest.mark.parametrize("row", PAPER_CLAIMS, ids=lambda row: row.key)
def test_row_names_a_measurement_and_a_rule(row: PaperValue) -> None:
    assert callable(getattr(measures, row.measure, None)), row.measure
    assert row.rule in RULES, row.rule
    assert row.figure and row.statement and paper_text(row) and row.why


@pytest.mark.parametrize("row", [r for r in PAPER_CLAIMS if r.rule in ("ratio", "either")],
                         ids=lambda row: row.key)
def test_amplitude_rows_give_printed_amplitudes(row: PaperValue) -> None:
    assert row.unit == "m"
    assert row.value and all(1e-10 < v < 1e-5 for v in row.value)
    if row.rule == "either":  # one text per printed value, in the same order
        assert len(row.paper.split(" or ")) == len(row.value)


@pytest.mark.parametrize("row", PAPER_CLAIMS, ids=lambda row: row.key)
def test_statement_placeholders_are_the_ones_the_rules_fill(row: PaperValue) -> None:
    names = {f for _, f, _, _ in string.Formatter().parse(row.statement) if f}
    assert names <= {"speed_rpm", "angle_deg"}, names


def test_preload_rows_refer_to_indicator_rows() -> None:
    for row in PAPER_CLAIMS:
        if row.rule == "every_preload":
            assert BY_KEY[str(row.at("claim"))].figure == "Fig. 20"


def test_missing_on_entry_names_the_claim() -> None:
    with pytest.raises(KeyError, match=r"fig11-f1.*harmonic"):
        BY_KEY["fig11-f1"].at("harmonic")


@pytest.mark.parametrize(("paper", "ours", "verdict"), [
    (1.0, 1.25, "agree"), (1.0, 0.8, "agree"), (1.0, 1.26, "partly"), (1.0, 0.5, "partly"),
    (1.0, 2.0, "partly"), (1.0, 2.01, "differ"), (1.0, 0.49, "differ"),
    (1.0, float("nan"), "differ"), (1.0, 0.0, "differ"), (0.0, 1.0, "differ")])
def test_ratio_rule(paper: float, ours: float, verdict: str) -> None:
    # Hand-set edges of "agree within 25 %, partly within a factor of 2".
    assert judge(paper, ours) == verdict
