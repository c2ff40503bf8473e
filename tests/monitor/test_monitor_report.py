"""The report page in a real headless Chromium (Debian's package, driven by Playwright
through its executable path; no browser is downloaded): it loads from the file with no
console error and no request outside it, shows one trend chart per feature with one point
per recording, and hovering a point shows that recording's values."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from monitor_history import write_week

from millvib.monitor import alarms

CHROMIUM = os.environ.get("MILLVIB_TEST_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
WEEKS = 7


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from monitor_history import run_main

    folder = tmp_path_factory.mktemp("report")
    dbfile = folder / "m.db"
    for w in range(WEEKS):
        snr = None if w < 5 else 0.0
        for position in ("A", "B") if w < 3 else ("A",):
            path = write_week(folder / position, w, snr if position == "A" else None,
                              1200.0, seed=ord(position))
            r = run_main(["monitor", "ingest", path, "--machine", "F2", "--position",
                          position, "--fs", 25600, "--speed", 1200, "--db", dbfile])
            assert r.code == 0, r.stderr
    out = folder / "shift.html"
    r = run_main(["monitor", "report", "--db", dbfile, "--out", out, "--json"])
    assert r.code == 0, r.stderr
    t = run_main(["monitor", "trend", "--machine", "F2", "--position", "A", "--db", dbfile,
                  "--json"])
    return out, json.loads(r.stdout), json.loads(t.stdout)


def test_the_page_is_one_file_with_plotly_embedded(report):
    out, d, _ = report
    text = out.read_text()
    assert d["positions"] == 2 and d["charts"] == 2 * (len(alarms.FEATURES) + 1)
    assert "<script src=" not in text.replace("<script src=\"data:", "")
    assert text.count("Plotly.newPlot") == d["charts"]


@pytest.fixture(scope="module")
def browser():
    exe = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    if exe is None:
        pytest.skip(f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium; "
                    "MILLVIB_TEST_CHROMIUM names another)")
    playwright = pytest.importorskip("playwright.sync_api",
                                     reason="the playwright package is not installed")
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, args=ARGS, headless=True)
        yield b
        b.close()


def test_the_report_in_chromium(report, browser):
    out, _, tr = report
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    problems: list[str] = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    outside: list[str] = []

    def route(r):
        if r.request.url.startswith("file://") or r.request.url.startswith("data:"):
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.goto(out.as_uri())
    page.wait_for_function("document.querySelectorAll('.chart .plot-container').length "
                           f"== {2 * (len(alarms.FEATURES) + 1)}")
    assert problems == [] and outside == []
    assert page.locator("#states tr").count() == 3
    for position, n in (("A", WEEKS), ("B", 3)):
        charts = page.locator(f".chart[data-kind=trend][data-position={position}]")
        assert charts.count() == len(alarms.FEATURES)
        features = [charts.nth(i).get_attribute("data-feature") for i in range(charts.count())]
        assert features == list(alarms.FEATURES)
        for i in range(charts.count()):
            div = charts.nth(i).locator(".js-plotly-plot")
            assert div.evaluate("gd => gd.data[0].x.length") == n
            assert div.locator(".scatterlayer .trace").first.locator(
                ".points path.point").count() == n
        spec = page.locator(f".chart[data-kind=spectrum][data-position={position}]")
        assert spec.count() == 1

    # Hover the sixth point of position A's kurtosis chart: its hover text is that week's.
    chart = page.locator(".chart[data-kind=trend][data-position=A][data-feature=kurtosis]")
    chart.scroll_into_view_if_needed()
    point = chart.locator(".scatterlayer .trace").first.locator(".points path.point").nth(5)
    box = point.bounding_box()
    assert box is not None
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    hover = chart.locator(".hoverlayer .hovertext")
    hover.wait_for()
    text = hover.evaluate("el => Array.from(el.querySelectorAll('tspan.line'))"
                          ".map(t => t.textContent).join('\\n') || el.textContent")
    week = tr["recordings"][5]
    assert week["time"] in text and "week05.npy" in text
    for name in alarms.FEATURES:
        assert f"{name}: {week[name]:.4g}" in text
    assert f"verdict: {week['verdict']}" in text
    assert problems == []
    page.close()
