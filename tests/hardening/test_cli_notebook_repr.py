"""Results are pleasant in a notebook: a one-line repr (no array dump) and an HTML table."""

from __future__ import annotations

from html.parser import HTMLParser

import pytest

import millvib


@pytest.fixture(scope="module")
def result():
    params = millvib.Parameters(fault=millvib.CompoundFault.preset("de3")).with_speed(1000.0)
    return millvib.simulate(params, millvib.SolverSettings(duration_s=0.12, settle_s=0.02))


def test_repr_is_one_short_line(result):
    text = repr(result)
    assert "\n" not in text and len(text) < 200
    assert "array" not in text and "de3" in text and "1000 r/min" in text
    assert f"{result.plan.n_steps} steps" in text


def test_html_summary_is_a_table(result):
    cells: list[str] = []

    class Cells(HTMLParser):
        def handle_data(self, data):
            cells.append(data)

    page = result._repr_html_()
    assert page.startswith("<table>") and page.endswith("</table>")
    Cells().feed(page)
    p2p = result.displacement()["p2p_m"]
    assert any(f"{p2p:.4g}" in c for c in cells)
    assert "de3" in cells and "1000" in cells
