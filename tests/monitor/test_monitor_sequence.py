"""A history whose answer is known: eight healthy weeks at slightly varying speed, then an
outer-race fault that grows 3 dB a week (the diagnosis tests' phenomenological generator).
The position stays ``ok`` through the healthy weeks and reaches ``alarm`` within three
recordings of the first week in which the fault is detectable, with its events in order."""

from __future__ import annotations

import json

import pytest
from monitor_history import FS, NOMINAL_RPM, START, week_signal, write_week

import millvib

HEALTHY_WEEKS = 8
#: SNR of the fault part against the noise in the fault weeks [dB].
FAULT_SNR_DB = (-19.0, -16.0, -13.0, -10.0, -7.0, -4.0, -1.0, 2.0)
#: Week-to-week speed of the roll [r/min]: within +/- 1 % of the nominal.
SPEED_STEP = (0.0, 0.006, -0.004, 0.009, -0.008, 0.002, 0.0, -0.006)


def _weeks():
    out = []
    for w in range(HEALTHY_WEEKS + len(FAULT_SNR_DB)):
        snr = None if w < HEALTHY_WEEKS else FAULT_SNR_DB[w - HEALTHY_WEEKS]
        out.append((w, snr, NOMINAL_RPM * (1.0 + SPEED_STEP[w % len(SPEED_STEP)])))
    return out


def _first_detectable(weeks):
    """The first week whose recording, analysed alone, has BPFO graded clear."""
    for w, snr, rpm in weeks:
        if snr is None:
            continue
        r = millvib.analyze(week_signal(w, snr, rpm), FS, rpm)
        grade = next(v.grade for v in r.verdicts if v.component == "outer race")
        if grade == "clear":
            return w
    pytest.fail("the fault never became detectable in a single recording")


def test_healthy_weeks_ok_then_alarm_within_three_recordings(in_tmp, millvib_main):
    weeks = _weeks()
    folder = in_tmp / "rec"
    folder.mkdir()
    for w, snr, rpm in weeks:
        p = write_week(folder, w, snr, rpm)
        r = millvib_main(["monitor", "ingest", p, "--machine", "F3", "--position", "WR-top",
                          "--fs", FS, "--speed", rpm, "--json"])
        assert r.code == 0, r.stderr
        stored = json.loads(r.stdout)["stored"]
        assert len(stored) == 1
        if w < HEALTHY_WEEKS:
            assert stored[0]["state"] == "ok", f"week {w}"
    assert (in_tmp / "millvib-monitor.db").is_file()  # the default database
    detectable = _first_detectable(weeks)
    assert detectable >= HEALTHY_WEEKS

    t = millvib_main(["monitor", "trend", "--machine", "F3", "--position", "WR-top", "--json"])
    assert t.code == 0, t.stderr
    tr = json.loads(t.stdout)
    assert len(tr["recordings"]) == len(weeks)
    # The time defaulted to each file's modification time: that week's Monday.
    assert tr["recordings"][3]["time"] == START.replace(day=START.day + 21).isoformat()
    assert all(r["verdict"] == "ok" for r in tr["recordings"][:HEALTHY_WEEKS])
    state_events = [e for e in tr["events"] if e["subject"] == "state"]
    assert [(e["old"], e["new"]) for e in state_events[:1]] == [(None, "ok")]
    assert state_events[0]["time"] == START.isoformat()
    alarm = next(e for e in state_events if e["new"] == "alarm")
    week_of = {r["time"]: i for i, r in enumerate(tr["recordings"])}
    onset = week_of[alarm["time"]]
    confirmed = next(i for i, r in enumerate(tr["recordings"])
                     if r["id"] == alarm["recording_id"])
    print(f"detectable week {detectable}, alarm from week {onset}, confirmed week {confirmed}")
    # No alarm before the fault exists; the alarm stands by the third recording from the
    # first detectable one (that one included).
    assert HEALTHY_WEEKS <= onset <= confirmed
    assert confirmed - detectable <= 2
    assert all(r["verdict"] == "alarm" for r in tr["recordings"][confirmed:])
    times = [e["time"] for e in tr["events"]]
    assert times == sorted(times)
    outer = [e for e in tr["events"] if e["subject"] == "outer race"]
    assert [(e["old"], e["new"]) for e in outer] == [(None, "not found"),
                                                     ("not found", "clear")]

    s = millvib_main(["monitor", "status", "--json"])
    assert s.code == 0, s.stderr
    st = json.loads(s.stdout)
    assert list(st) == ["positions"]
    (pos,) = st["positions"]
    assert set(pos) == {"machine", "position", "recordings", "state", "since", "components",
                        "features", "latest"}
    assert pos["latest"] == {"time": tr["recordings"][-1]["time"],
                             "verdict": tr["recordings"][-1]["verdict"]}
    assert (pos["machine"], pos["position"], pos["recordings"]) == ("F3", "WR-top",
                                                                    len(weeks))
    assert pos["state"] == "alarm" and pos["since"] == alarm["time"]
    assert pos["components"]["outer race"]["grade"] == "clear"
    assert pos["components"]["inner race"]["grade"] == "not found"
