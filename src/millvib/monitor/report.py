"""The shift report: one self-contained HTML page with the state of every position, a trend
chart per feature (its limits and the state changes marked) and the latest envelope
spectrum with the bearing's fault lines. The charts are plotly figures with plotly.js
embedded once in the page, so the page works offline and zooms and hovers in any browser."""

from __future__ import annotations

import html
import json
import os
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy.engine import Engine

from millvib.monitor import alarms
from millvib.monitor.queries import latest_spectrum, status, trend

#: Feature -> axis title of its trend chart.
TITLES = {"rms": "RMS", "peak": "peak", "crest": "crest factor", "kurtosis": "kurtosis",
          "velocity_rms_mm_s": "RMS velocity 10-1000 Hz [mm/s]"}
#: Fault-line families drawn on the envelope spectrum, their harmonics and colours.
FAMILIES = {"BPFO": "#d62728", "BPFI": "#1f77b4", "2xBSF": "#2ca02c", "FTF": "#9467bd"}
HARMONICS = 5
STATE_COLOURS = {"ok": "#2ca02c", "watch": "#ff7f0e", "alarm": "#d62728", None: "#7f7f7f"}
PLOTLY_CONFIG = {"displaylogo": False, "responsive": True}

_STYLE = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; }
.state { color: white; font-weight: bold; }
.charts { display: grid; grid-template-columns: repeat(auto-fill, minmax(480px, 1fr));
          gap: 0.5em; }
.note { color: #555; font-size: 90%; }
"""


def _hover(r: dict[str, Any]) -> str:
    parts = [f"<b>{html.escape(r['time'])}</b>", html.escape(os.path.basename(r["path"])),
             f"verdict: {r['verdict']}"]
    for n in alarms.FEATURES:
        v = r.get(n)
        parts.append(f"{n}: {'-' if v is None else format(v, '.4g')}")
    graded = [f"{c}: {g}" for c, g in r["grades"].items() if g not in (None, "not found")]
    if graded:
        parts.append(", ".join(graded))
    if r.get("reasons"):
        parts.append(html.escape(r["reasons"]))
    return "<br>".join(parts)


def feature_figure(tr: dict[str, Any], feature: str) -> Any:
    """The trend of one feature: a point per recording (hover: its values), the watch and
    alarm limits, the baseline's points marked and a vertical line at each state change."""
    import plotly.graph_objects as go

    recs = tr["recordings"]
    times = [r["time"] for r in recs]
    fig = go.Figure()
    fig.add_trace(go.Scatter(
        x=times, y=[r[feature] for r in recs], mode="lines+markers", name="recordings",
        text=[_hover(r) for r in recs], hoverinfo="text",
        marker={"color": [STATE_COLOURS.get(r["verdict"], "#7f7f7f") for r in recs],
                "size": 9, "symbol": ["diamond" if r["baseline"] else "circle"
                                     for r in recs]},
        line={"color": "#999", "width": 1}))
    lim = tr["limits"].get(feature)
    if lim is not None and times:
        for name, dash in (("watch", "dash"), ("alarm", "solid")):
            fig.add_trace(go.Scatter(
                x=[times[0], times[-1]], y=[lim[name]] * 2, mode="lines",
                name=f"{name} limit", hoverinfo="name+y",
                line={"color": STATE_COLOURS[name], "dash": dash, "width": 1.5}))
    for e in tr["events"]:
        if e["subject"] != "state" or e["old"] is None:
            continue
        fig.add_vline(x=e["time"], line={"color": STATE_COLOURS.get(e["new"]), "width": 1.5,
                                         "dash": "dot"})
        fig.add_annotation(x=e["time"], y=1.0, yref="paper", showarrow=False,
                           text=f"{e['old']} -> {e['new']}", yanchor="bottom",
                           font={"color": STATE_COLOURS.get(e["new"])})
    fig.update_layout(title={"text": TITLES.get(feature, feature)}, height=330,
                      margin={"l": 60, "r": 20, "t": 50, "b": 40}, hovermode="closest",
                      legend={"orientation": "h", "y": -0.25}, xaxis={"title": "time"},
                      yaxis={"title": TITLES.get(feature, feature)})
    return fig


def spectrum_figure(spec: dict[str, Any]) -> Any:
    """The latest envelope spectrum with harmonics 1-5 of each fault line."""
    import plotly.graph_objects as go

    f, a = spec["frequency"], spec["amplitude"]
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=f, y=a, mode="lines", name="squared envelope spectrum",
                             line={"color": "#444", "width": 1},
                             hovertemplate="%{x:.2f} Hz<br>%{y:.3g}<extra></extra>"))
    top = float(a.max()) if a.size else 1.0
    grades = {c["line"]: c.get("grade") for c in spec["components"]}
    for name, colour in FAMILIES.items():
        base = spec["line_frequencies_hz"][name]
        xs: list[float | None] = []
        ys: list[float | None] = []
        for k in range(1, HARMONICS + 1):
            if f.size and k * base <= f[-1]:
                xs += [k * base, k * base, None]
                ys += [0.0, top, None]
        if xs:
            label = f"{name} ({base:.2f} Hz; {grades.get(name) or 'not searched'})"
            fig.add_trace(go.Scatter(x=xs, y=ys, mode="lines", name=label,
                                     line={"color": colour, "dash": "dot", "width": 1},
                                     hoverinfo="name"))
    fig.update_layout(title={"text": f"latest envelope spectrum: "
                                     f"{os.path.basename(spec['path'])} ({spec['time']})"},
                      height=380, margin={"l": 60, "r": 20, "t": 50, "b": 40},
                      xaxis={"title": "frequency [Hz]"},
                      yaxis={"title": f"amplitude [{spec['units']}]"},
                      legend={"orientation": "h", "y": -0.25})
    return fig


def size_figure(tr: dict[str, Any]) -> Any | None:
    """The size estimates (value with its range) over time, when any recording has one."""
    import plotly.graph_objects as go

    sized = [r for r in tr["recordings"] if r.get("size")]
    if not sized:
        return None
    fig = go.Figure()
    for key in sized[-1]["size"]:
        pts = [r for r in sized if key in r["size"]]
        v = [r["size"][key]["value"] for r in pts]
        fig.add_trace(go.Scatter(
            x=[r["time"] for r in pts], y=v, mode="markers", name=key,
            error_y={"type": "data", "symmetric": False,
                     "array": [r["size"][key]["high"] - x for r, x in zip(pts, v, strict=True)],
                     "arrayminus": [x - r["size"][key]["low"]
                                    for r, x in zip(pts, v, strict=True)]}))
    fig.update_layout(title={"text": "fault size estimate (identify) with its range"},
                      height=330, margin={"l": 60, "r": 20, "t": 50, "b": 40})
    return fig


def write_report(engine: Engine, path: str | os.PathLike[str], machine: str | None = None
                 ) -> dict[str, Any]:
    """Write the page; returns what it holds ({"positions", "charts", "path"})."""
    import plotly.io as pio

    st = status(engine, machine)
    body: list[str] = []
    charts = 0
    first = [True]

    def chart(fig: Any, div_id: str, kind: str, **attrs: str) -> str:
        nonlocal charts
        charts += 1
        inner = pio.to_html(fig, include_plotlyjs=first[0], full_html=False, div_id=div_id,
                            config=PLOTLY_CONFIG)
        first[0] = False
        data = " ".join(f'data-{k}="{html.escape(v)}"' for k, v in attrs.items())
        return f'<div class="chart" data-kind="{kind}" {data}>{inner}</div>'

    rows = []
    for p in st["positions"]:
        graded = ", ".join(f"{c}: {v['grade']} since {v['since']}"
                           for c, v in p["components"].items()
                           if v["grade"] not in (None, "not found")) or "none probable or clear"
        over = ", ".join(f"{k} {v['value']:.4g} > {v['state']} limit"
                         for k, v in p["features"].items()
                         if v.get("state") in ("watch", "alarm")) or "-"
        colour = STATE_COLOURS.get(p["state"], "#7f7f7f")
        rows.append(
            f"<tr><td>{html.escape(p['machine'])}</td><td>{html.escape(p['position'])}</td>"
            f"<td>{p['recordings']}</td><td class='state' style='background:{colour}'>"
            f"{html.escape(str(p['state']))}</td><td>{html.escape(str(p['since']))}</td>"
            f"<td>{html.escape(graded)}</td><td>{html.escape(over)}</td></tr>")
    body.append("<table id='states'><tr><th>machine</th><th>position</th><th>recordings</th>"
                "<th>state</th><th>since</th><th>components</th><th>features over a limit"
                "</th></tr>" + "".join(rows) + "</table>")
    for i, p in enumerate(st["positions"]):
        m, q = p["machine"], p["position"]
        tr = trend(engine, m, q)
        body.append(f"<section class='position' data-machine='{html.escape(m)}' "
                    f"data-position='{html.escape(q)}'><h2>{html.escape(m)} / "
                    f"{html.escape(q)}: {html.escape(str(p['state']))}</h2>")
        evs = [e for e in tr["events"] if e["old"] is not None]
        if evs:
            body.append("<table class='events'><tr><th>time</th><th>what</th><th>change</th>"
                        "<th>why</th></tr>" + "".join(
                            f"<tr><td>{html.escape(e['time'])}</td><td>"
                            f"{html.escape(e['subject'])}</td><td>{html.escape(str(e['old']))}"
                            f" -> {html.escape(e['new'])}</td><td>{html.escape(e['reason'])}"
                            "</td></tr>" for e in evs) + "</table>")
        body.append("<div class='charts'>")
        for n in alarms.FEATURES:
            body.append(chart(feature_figure(tr, n), f"trend-{i}-{n}", "trend",
                              feature=n, machine=m, position=q))
        sfig = size_figure(tr)
        if sfig is not None:
            body.append(chart(sfig, f"size-{i}", "size", machine=m, position=q))
        spec = latest_spectrum(engine, m, q)
        if spec is not None:
            body.append(chart(spectrum_figure(spec), f"spectrum-{i}", "spectrum",
                              machine=m, position=q))
        body.append("</div></section>")
    if not st["positions"]:
        body.append("<p>No positions stored.</p>")
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    rule = (f"Limits: exp(mean + {alarms.K_WATCH:g} std) (watch) and exp(mean + "
            f"{alarms.K_ALARM:g} std) (alarm) of the log feature over the baseline (std at "
            f"least {alarms.MIN_LOG_STD:g}); ISO 10816-3 zones of {', '.join(alarms.ISO_ROW)} "
            f"(C watch, D alarm; a guide only); a component graded probable raises watch, "
            f"clear raises alarm; a state changes after {alarms.CONFIRM} consecutive "
            "recordings agree. Diamonds: baseline recordings.")
    page = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<title>millvib monitoring report</title>"
            f"<style>{_STYLE}</style></head><body><h1>Condition monitoring report</h1>"
            f"<p class='note'>Written {now} by millvib. {html.escape(rule)}</p>"
            + "\n".join(body) + "</body></html>\n")
    target = Path(path)
    tmp = target.with_name(target.name + ".part")
    tmp.write_text(page, encoding="utf-8")
    os.replace(tmp, target)
    return {"path": str(target), "positions": len(st["positions"]), "charts": charts,
            "bytes": len(page.encode()), "summary": json.loads(json.dumps(st))}
