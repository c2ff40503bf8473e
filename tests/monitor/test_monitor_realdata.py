"""Real recordings (``../shared/realdata``: CWRU drive-end excerpts with their labels) ingested
as two positions give the states the labels imply: position A holds the normal bearing and
then two outer-race fault records (ok, then alarm with the outer race clear); position B two
inner-race fault records (alarm with the inner race clear). Skipped when the folder is
absent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

REAL = Path(__file__).resolve().parents[2] / ".." / "shared" / "realdata"
BEARING = Path(__file__).with_name("data") / "cwru-drive-end.toml"
POSITIONS = {"A": ["cwru_097_normal.npy", "cwru_130_outer.npy", "cwru_234_outer.npy"],
             "B": ["cwru_105_inner.npy", "cwru_209_inner.npy"]}

pytestmark = pytest.mark.skipif(not (REAL / "manifest.json").exists(),
                                reason=f"no labelled real recordings at {REAL}")


def test_real_recordings_give_the_states_their_labels_imply(tmp_path, millvib_main):
    manifest = {r["file"]: r for r in json.loads((REAL / "manifest.json").read_text())
                ["records"]}
    dbfile = tmp_path / "m.db"
    for position, files in POSITIONS.items():
        for day, name in enumerate(files):
            rec = manifest[name]
            r = millvib_main(["monitor", "ingest", REAL / name, "--machine", "CWRU",
                              "--position", position, "--fs", rec["fs_hz"], "--speed",
                              rec["shaft_speed_rpm"], "--units", "g", "--config", BEARING,
                              "--time", f"2026-02-0{day + 1}T08:00:00", "--db", dbfile])
            assert r.code == 0, r.stderr
    trends = {}
    for position in POSITIONS:
        t = millvib_main(["monitor", "trend", "--machine", "CWRU", "--position", position,
                          "--db", dbfile, "--json"])
        assert t.code == 0, t.stderr
        trends[position] = json.loads(t.stdout)
    a = trends["A"]
    assert a["recordings"][0]["verdict"] == "ok", a["recordings"][0]["reasons"]
    states = [(e["old"], e["new"]) for e in a["events"] if e["subject"] == "state"]
    assert states == [(None, "ok"), ("ok", "alarm")]
    st = {p["position"]: p for p in json.loads(millvib_main(
        ["monitor", "status", "--db", dbfile, "--json"]).stdout)["positions"]}
    assert st["A"]["state"] == "alarm"
    assert st["A"]["components"]["outer race"]["grade"] == "clear"
    assert st["A"]["components"]["inner race"]["grade"] != "clear"
    assert st["B"]["state"] == "alarm"
    assert st["B"]["components"]["inner race"]["grade"] == "clear"
    assert st["B"]["components"]["outer race"]["grade"] != "clear"
