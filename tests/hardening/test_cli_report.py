"""The reproduction report, written from a small made-up list of claims (no reproduction):
contents, summary line, a link from each claim to its figure, code spans as <code>, the
millvib version and the parameters."""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

import pytest

from millvib.reproduce.report import Claim, FigureEntry, write_report

CLAIMS = [
    Claim("c1", "Fig. 5", "largest line is `12*BPFO`", "395 Hz", "395 Hz", "agree"),
    Claim("c2", "Figs. 8-11", "lines grow with the inner pit area", "grow", "grow", "agree"),
    Claim("c3", "Sec. 4", "natural frequency f1", "122 Hz", "122.7 Hz", "partly"),
    Claim("c4", "Preload study", "verdicts hold for every preload", "-", "no", "differ",
          "the preloads are not in the paper; see `run.preload_y0_mm`"),
]
FIGURES = [
    FigureEntry("figures/fig05_de1_100rpm.png", "Fig. 5: de1 at 100 r/min"),
    FigureEntry("figures/fig08_waterfall_in1.png", "Fig. 8: waterfall in1"),
    FigureEntry("figures/fig09_waterfall_in2.png", "Fig. 9: waterfall in2"),
    FigureEntry("figures/preload_sensitivity.png", "Preload sensitivity"),
]
PARAMETERS = {"mill.m1": 75900.0, "bearing.rollers": 42, "run.dt_s": None,
              "settings.backend": "fast"}


class _Page(HTMLParser):
    """Ids, links, row links and text of an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.hrefs: list[str] = []
        self.nav_hrefs: list[str] = []
        self.row_links: dict[str, list[str]] = {}
        self.text: list[str] = []
        self._nav = 0
        self._row: str | None = None
        self.code: list[str] = []
        self._in_code = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "nav":
            self._nav += 1
        if tag == "tr" and (a.get("id") or "").startswith("claim-"):
            self._row = a["id"]
            self.row_links[self._row] = []
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
            if self._nav:
                self.nav_hrefs.append(a["href"])
            if self._row is not None:
                self.row_links[self._row].append(a["href"])
        if tag == "code":
            self._in_code = True

    def handle_endtag(self, tag):
        if tag == "nav":
            self._nav -= 1
        if tag == "tr":
            self._row = None
        if tag == "code":
            self._in_code = False

    def handle_data(self, data):
        self.text.append(data)
        if self._in_code:
            self.code.append(data)


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("report")
    return write_report(folder, "Report", "Made by `millvib reproduce` for a test.", CLAIMS,
                        FIGURES, version="9.8.7", parameters=PARAMETERS)


@pytest.fixture(scope="module")
def page(written) -> _Page:
    parser = _Page()
    parser.feed(written[1].read_text(encoding="utf-8"))
    return parser


def test_contents_link_to_every_section_and_figure(page):
    for target in ("#claims", "#parameters", "#figures"):
        assert target in page.nav_hrefs
    assert len([h for h in page.nav_hrefs if h not in ("#claims", "#parameters",
                                                       "#figures")]) == len(FIGURES)
    for href in page.hrefs:  # every internal link lands somewhere
        assert href.startswith("#") and href[1:] in page.ids, href


def test_summary_line_counts_the_verdicts(page, written):
    line = "Claims: 4; agree 2, partly 1, differ 1."
    assert line in "".join(page.text)
    assert line in written[0].read_text(encoding="utf-8")


def test_each_claim_links_to_its_figure(page):
    assert page.row_links["claim-1"] == ["#fig05_de1_100rpm"]
    assert page.row_links["claim-2"] == ["#fig08_waterfall_in1"]  # the first of Figs. 8-11
    assert page.row_links["claim-3"] == []  # Sec. 4 has no figure
    assert page.row_links["claim-4"] == ["#preload_sensitivity"]
    assert {"fig05_de1_100rpm", "fig08_waterfall_in1", "preload_sensitivity"} <= page.ids


def test_code_spans_are_code_not_backticks(page, written):
    html = written[1].read_text(encoding="utf-8")
    assert "`" not in html
    assert {"millvib reproduce", "12*BPFO", "run.preload_y0_mm"} <= set(page.code)


def test_version_and_parameters_are_recorded(page, written):
    text = " ".join(page.text)
    assert "millvib 9.8.7" in text
    for key in PARAMETERS:
        assert key in page.code
    assert "75900" in text and "not set" in text
    md = written[0].read_text(encoding="utf-8")
    assert "millvib 9.8.7" in md and "| `bearing.rollers` | 42 |" in md
