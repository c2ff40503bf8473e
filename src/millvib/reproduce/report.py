"""The reproduction report: one row per claim of the paper, as Markdown and HTML.

Both forms carry a table of contents, the claims summary line (how many agree, partly agree,
differ), the claims table with a link from each claim to the figure it is about, the
millvib version and the parameters the reproduction ran with, and the figures. Text may use
Markdown code spans (`like this`); the HTML renders them as ``<code>``.
"""

from __future__ import annotations

import dataclasses
import html
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from millvib.io import write_text

Verdict = Literal["agree", "partly", "differ"]
VERDICTS: tuple[Verdict, ...] = ("agree", "partly", "differ")


@dataclass(frozen=True)
class Claim:
    """One numerical or qualitative statement of the paper and what millvib gives."""

    key: str  #: short identifier, e.g. "fig5-largest"
    figure: str  #: where the paper states it, e.g. "Fig. 5"
    statement: str  #: the claim in our words
    paper: str  #: the paper's value or finding
    ours: str  #: millvib's value or finding
    verdict: Verdict
    reason: str = ""  #: for a difference, the reason as far as we can tell


@dataclass(frozen=True)
class Table:
    """A table of a report section: a header row and rows of cells (Markdown text)."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Section:
    """A report section after the claims: a title (its anchor in lower case) and its blocks,
    each a paragraph or a :class:`Table`."""

    title: str
    blocks: tuple[str | Table, ...]

    @property
    def anchor(self) -> str:
        return re.sub(r"[^a-z0-9_-]", "-", self.title.lower())


@dataclass(frozen=True)
class FigureEntry:
    """A figure file of the report with its caption."""

    path: str  #: relative to the report folder
    caption: str


# --------------------------------------------------------------------------- shared parts


def summary_line(claims: Sequence[Claim]) -> str:
    """``Claims: N; agree a, partly b, differ c.``"""
    counts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    return (f"Claims: {len(claims)}; agree {counts['agree']}, partly {counts['partly']}, "
            f"differ {counts['differ']}.")


def figure_anchor(path: str) -> str:
    """The anchor of a figure in the report, from its file name (``fig05_de1.png`` ->
    ``fig05_de1``)."""
    stem = Path(path).stem
    return re.sub(r"[^A-Za-z0-9_-]", "-", stem)


def _numbers(where: str) -> list[int]:
    """Figure numbers a claim's "where" names: "Fig. 5" -> [5], "Figs. 8-11" -> 8..11."""
    m = re.match(r"^\s*Figs?\.\s*(\d+)(?:\s*[-,]\s*(\d+))?", where)
    if m is None:
        return []
    first = int(m.group(1))
    last = int(m.group(2)) if m.group(2) else first
    return list(range(first, max(first, last) + 1))


def claim_figure(claim: Claim, figures: Sequence[FigureEntry]) -> FigureEntry | None:
    """The figure a claim is about: the first figure file of the paper's figure number the
    claim names ("Fig. 12" -> ``fig12_...``), or a figure whose file or caption names the
    claim's place ("Preload study" -> ``preload_...``); None if there is none."""
    numbers = _numbers(claim.figure)
    for n in numbers:
        for f in figures:
            if re.match(rf"^fig0*{n}(?!\d)", Path(f.path).name):
                return f
    if numbers:
        return None
    word = claim.figure.split()[0].lower() if claim.figure.split() else ""
    for f in figures:
        if word and (word in Path(f.path).name.lower() or word in f.caption.lower()):
            return f
    return None


def flat_parameters(obj: Any, prefix: str = "") -> dict[str, Any]:
    """A parameter object (nested dataclasses) as ``{"section.key": value}``."""
    out: dict[str, Any] = {}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            key = f"{prefix}.{f.name}" if prefix else f.name
            out.update(flat_parameters(getattr(obj, f.name), key))
    else:
        out[prefix] = obj
    return out


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return "not set" if v is None else str(v)


# --------------------------------------------------------------------------- Markdown


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(title: str, intro: str, claims: Sequence[Claim],
                    figures: Sequence[FigureEntry], version: str = "",
                    parameters: Mapping[str, Any] | None = None,
                    sections: Sequence[Section] = ()) -> str:
    """The report as Markdown."""
    parameters = parameters or {}
    lines = [f"# {title}", ""]
    if version:
        lines += [f"millvib {version}.", ""]
    lines += [intro, "", summary_line(claims), "", "Contents: [claims](#claims)"
              + "".join(f", [{x.title.lower()}](#{x.anchor})" for x in sections)
              + (", [parameters](#parameters)" if parameters else "") + ", [figures](#figures)",
              "", "## Claims", "",
              "| # | where | claim | paper | millvib | verdict | reason |",
              "|---|---|---|---|---|---|---|"]
    for i, c in enumerate(claims, start=1):
        lines.append("| " + " | ".join(_md_cell(x) for x in (
            str(i), c.figure, c.statement, c.paper, c.ours, c.verdict, c.reason)) + " |")
    for x in sections:
        lines += ["", f"## {x.title}"]
        for block in x.blocks:
            if isinstance(block, Table):
                lines += ["", "| " + " | ".join(map(_md_cell, block.header)) + " |",
                          "|" + "---|" * len(block.header)]
                lines += ["| " + " | ".join(map(_md_cell, r)) + " |" for r in block.rows]
            else:
                lines += ["", block]
    if parameters:
        lines += ["", "## Parameters", "", "| key | value |", "|---|---|"]
        lines += [f"| `{k}` | {_md_cell(_value(v))} |" for k, v in parameters.items()]
    lines += ["", "## Figures", ""]
    for f in figures:
        lines += [f'<a id="{figure_anchor(f.path)}"></a>', "", f"### {f.caption}", "",
                  f"![{f.caption}]({f.path})", ""]
    return "\n".join(lines) + "\n"


def claim_rows(markdown: str) -> list[str]:
    """The claim rows of a Markdown report (the table under "## Claims", header left out)."""
    rows: list[str] = []
    inside = False
    for line in markdown.splitlines():
        if line.startswith("## "):
            inside = line == "## Claims"
        elif inside and line.startswith("| ") and not line.startswith("| #"):
            rows.append(line)
    return rows


# --------------------------------------------------------------------------- HTML


def inline_html(text: str) -> str:
    """Escape ``text`` for HTML and render its Markdown code spans as ``<code>``."""
    parts = re.split(r"`([^`]+)`", text)
    return "".join(f"<code>{html.escape(p)}</code>" if i % 2 else html.escape(p)
                   for i, p in enumerate(parts))


_COLOURS = {"agree": "#d8f0d8", "partly": "#f6edc8", "differ": "#f4d3d3"}


def render_html(title: str, intro: str, claims: Sequence[Claim],
                figures: Sequence[FigureEntry], version: str = "",
                parameters: Mapping[str, Any] | None = None,
                sections: Sequence[Section] = ()) -> str:
    """The report as one HTML page (figures linked, not embedded)."""
    e, t = html.escape, inline_html
    parameters = parameters or {}
    rows = []
    for i, c in enumerate(claims, start=1):
        fig = claim_figure(c, figures)
        where = (f'<a href="#{e(figure_anchor(fig.path))}">{t(c.figure)}</a>' if fig
                 else t(c.figure))
        rows.append(
            f'<tr id="claim-{i}" style="background:{_COLOURS[c.verdict]}"><td>{i}</td>'
            f"<td>{where}</td><td>{t(c.statement)}</td><td>{t(c.paper)}</td>"
            f"<td>{t(c.ours)}</td><td>{e(c.verdict)}</td><td>{t(c.reason)}</td></tr>")
    toc = ['<li><a href="#claims">Claims</a></li>']
    toc += [f'<li><a href="#{e(x.anchor)}">{e(x.title)}</a></li>' for x in sections]
    if parameters:
        toc.append('<li><a href="#parameters">Parameters</a></li>')
    toc.append('<li><a href="#figures">Figures</a><ul>' + "".join(
        f'<li><a href="#{e(figure_anchor(f.path))}">{t(f.caption)}</a></li>' for f in figures)
        + "</ul></li>")
    params = "\n".join(f"<tr><td><code>{e(k)}</code></td><td>{e(_value(v))}</td></tr>"
                       for k, v in parameters.items())
    figs = "\n".join(
        f'<figure id="{e(figure_anchor(f.path))}"><img src="{e(f.path)}" '
        f'alt="{e(f.caption)}" style="max-width:100%"><figcaption>{t(f.caption)}</figcaption>'
        "</figure>" for f in figures)
    version_line = f'<p class="version">millvib {e(version)}</p>' if version else ""
    params_section = ('<h2 id="parameters">Parameters</h2><table><tr><th>key</th>'
                      f"<th>value</th></tr>\n{params}\n</table>" if parameters else "")
    rows_html = "\n".join(rows)
    extra = "\n".join(_section_html(x) for x in sections)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(title)}</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}}
table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:4px;vertical-align:top;
font-size:90%}}figure{{margin:2em 0}}code{{background:#f2f2f2;padding:0 2px}}</style>
</head><body>
<h1>{e(title)}</h1>{version_line}<p>{t(intro)}</p>
<p class="summary"><strong>{e(summary_line(claims))}</strong></p>
<nav><h2>Contents</h2><ul>{"".join(toc)}</ul></nav>
<h2 id="claims">Claims</h2><table><tr><th>#</th><th>where</th><th>claim</th><th>paper</th>
<th>millvib</th><th>verdict</th><th>reason</th></tr>
{rows_html}
</table>
{extra}
{params_section}
<h2 id="figures">Figures</h2>
{figs}
</body></html>
"""


def _section_html(x: Section) -> str:
    t = inline_html
    parts = [f'<h2 id="{html.escape(x.anchor)}">{html.escape(x.title)}</h2>']
    for block in x.blocks:
        if isinstance(block, Table):
            head = "".join(f"<th>{t(h)}</th>" for h in block.header)
            body = "".join("<tr>" + "".join(f"<td>{t(c)}</td>" for c in r) + "</tr>\n"
                           for r in block.rows)
            parts.append(f"<table><tr>{head}</tr>\n{body}</table>")
        else:
            parts.append(f"<p>{t(block)}</p>")
    return "\n".join(parts)


def write_report(out_dir: Path, title: str, intro: str, claims: Sequence[Claim],
                 figures: Sequence[FigureEntry], version: str = "",
                 parameters: Mapping[str, Any] | None = None,
                 sections: Sequence[Section] = ()) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir`` (each atomically)."""
    md = write_text(out_dir / "report.md", render_markdown(title, intro, claims, figures,
                                                           version, parameters, sections))
    page = write_text(out_dir / "report.html", render_html(title, intro, claims, figures,
                                                           version, parameters, sections))
    return md, page
