"""The reproduction report: one row per claim of the paper, as Markdown and HTML."""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

Verdict = Literal["agree", "partly", "differ"]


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
class FigureEntry:
    """A figure file of the report with its caption."""

    path: str  #: relative to the report folder
    caption: str


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(title: str, intro: str, claims: Sequence[Claim],
                    figures: Sequence[FigureEntry]) -> str:
    counts = {v: sum(c.verdict == v for c in claims) for v in ("agree", "partly", "differ")}
    lines = [f"# {title}", "", intro, "",
             f"Claims: {len(claims)}; agree {counts['agree']}, partly {counts['partly']}, "
             f"differ {counts['differ']}.", "", "## Claims", "",
             "| # | where | claim | paper | millvib | verdict | reason |",
             "|---|---|---|---|---|---|---|"]
    for i, c in enumerate(claims, start=1):
        lines.append("| " + " | ".join(_md_cell(x) for x in (
            str(i), c.figure, c.statement, c.paper, c.ours, c.verdict, c.reason)) + " |")
    lines += ["", "## Figures", ""]
    for f in figures:
        lines += [f"### {f.caption}", "", f"![{f.caption}]({f.path})", ""]
    return "\n".join(lines) + "\n"


def render_html(title: str, intro: str, claims: Sequence[Claim],
                figures: Sequence[FigureEntry]) -> str:
    e = html.escape
    colours = {"agree": "#d8f0d8", "partly": "#f6edc8", "differ": "#f4d3d3"}
    rows = "\n".join(
        f'<tr style="background:{colours[c.verdict]}"><td>{i}</td><td>{e(c.figure)}</td>'
        f"<td>{e(c.statement)}</td><td>{e(c.paper)}</td><td>{e(c.ours)}</td>"
        f"<td>{e(c.verdict)}</td><td>{e(c.reason)}</td></tr>"
        for i, c in enumerate(claims, start=1)
    )
    figs = "\n".join(
        f'<figure><img src="{e(f.path)}" alt="{e(f.caption)}" style="max-width:100%">'
        f"<figcaption>{e(f.caption)}</figcaption></figure>" for f in figures
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(title)}</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}}
table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:4px;vertical-align:top;
font-size:90%}}figure{{margin:2em 0}}</style></head><body>
<h1>{e(title)}</h1><p>{e(intro)}</p>
<h2>Claims</h2><table><tr><th>#</th><th>where</th><th>claim</th><th>paper</th>
<th>millvib</th><th>verdict</th><th>reason</th></tr>
{rows}
</table><h2>Figures</h2>
{figs}
</body></html>
"""


def write_report(out_dir: Path, title: str, intro: str, claims: Sequence[Claim],
                 figures: Sequence[FigureEntry]) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir`` (each atomically)."""
    from millvib.io import write_text

    md = write_text(out_dir / "report.md", render_markdown(title, intro, claims, figures))
    page = write_text(out_dir / "report.html", render_html(title, intro, claims, figures))
    return md, page
