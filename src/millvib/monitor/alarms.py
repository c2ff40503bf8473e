"""Alarm rules of the monitoring: limits from a baseline, each recording's own verdict, and
the confirmation that turns a sequence of verdicts into a position's state and its events.

**Features and limits.** The features judged are :data:`FEATURES` (RMS, peak, crest factor
and kurtosis of the signal, and the RMS velocity in 10-1000 Hz). A position's limits come
from its baseline recordings: for each feature the mean m and the standard deviation s
(ddof = 1) of its natural logarithm, s taken at least :data:`MIN_LOG_STD` (a baseline of a
few nearly equal recordings would otherwise put the limits at the noise of the
measurement); the ``watch`` limit is exp(m + :data:`K_WATCH` s), the ``alarm`` limit
exp(m + :data:`K_ALARM` s). Only rises are judged. The logarithm makes the spread a
relative one, and features such as RMS and kurtosis are closer to log-normal than normal.

**ISO 10816-3.** The RMS velocity is placed in the zones of :data:`ISO_ROW` (machines above
300 kW on rigid supports: a mill stand's drive is far larger; the zones are a guide for a
mill, outside the standard's scope): zone C raises ``watch``, zone D ``alarm``.

**Diagnosis grades.** A component graded ``probable`` raises ``watch``, ``clear`` raises
``alarm``.

**Confirmation.** A recording's verdict is the highest level any rule above gives it. A
position's state (and each component's grade) changes only when :data:`CONFIRM` consecutive
recordings, in time order, agree on the new value; the change is then dated by the first of
those recordings and stored as an event. The first recording of a position sets its state
and grades directly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from millvib.diagnosis.severity import ISO_10816_3_ZONES, zone

#: Features judged against the baseline's limits (column names of the recordings table).
FEATURES = ("rms", "peak", "crest", "kurtosis", "velocity_rms_mm_s")
#: Limits: exp(mean + k std) of the log feature over the baseline.
K_WATCH = 3.0
K_ALARM = 6.0
#: Smallest standard deviation of a log feature used for the limits (a 10 % spread).
MIN_LOG_STD = 0.1
#: Without an explicit baseline, the first this many recordings (in time) define normal.
DEFAULT_BASELINE = 5
#: An explicit baseline needs at least this many recordings.
MIN_BASELINE = 3
#: Consecutive recordings that must agree before a state or a grade changes.
CONFIRM = 2
#: The ISO 10816-3 row whose zones are used.
ISO_ROW = ("group 1 (> 300 kW)", "rigid")
#: Components and the recordings-table column of each one's grade.
COMPONENT_COLUMNS = {"outer race": "grade_outer", "inner race": "grade_inner",
                     "roller": "grade_roller", "cage": "grade_cage"}
STATES = ("ok", "watch", "alarm")
GRADE_LEVEL = {"clear": "alarm", "probable": "watch", "not found": "ok"}
ZONE_LEVEL = {"A": "ok", "B": "ok", "C": "watch", "D": "alarm"}


def level(name: str) -> int:
    return STATES.index(name)


def iso_zone(velocity_mm_s: float | None) -> str | None:
    """Zone letter of :data:`ISO_ROW` for an RMS velocity [mm/s] (None without one)."""
    if velocity_mm_s is None or not math.isfinite(velocity_mm_s):
        return None
    return zone(velocity_mm_s, ISO_10816_3_ZONES[ISO_ROW])


def limits_from(values: Mapping[str, Sequence[float | None]]) -> dict[str, dict[str, float]]:
    """Per feature: mean and std of the log values, and the watch and alarm limits."""
    out: dict[str, dict[str, float]] = {}
    for name in FEATURES:
        logs = [math.log(v) for v in values.get(name, ()) if v is not None
                and math.isfinite(v) and v > 0]
        if len(logs) < 2:
            continue
        m = sum(logs) / len(logs)
        s = math.sqrt(sum((x - m) ** 2 for x in logs) / (len(logs) - 1))
        s_used = max(s, MIN_LOG_STD)
        out[name] = {"log_mean": m, "log_std": s, "watch": math.exp(m + K_WATCH * s_used),
                     "alarm": math.exp(m + K_ALARM * s_used), "count": float(len(logs))}
    return out


def feature_level(value: float | None, lim: Mapping[str, float] | None) -> str | None:
    """"ok", "watch" or "alarm" of one value against its limits (None without limits)."""
    if lim is None or value is None or not math.isfinite(value):
        return None
    if value > lim["alarm"]:
        return "alarm"
    if value > lim["watch"]:
        return "watch"
    return "ok"


def verdict(features: Mapping[str, float | None], grades: Mapping[str, str | None],
            limits: Mapping[str, Mapping[str, float]] | None
            ) -> tuple[str, list[str]]:
    """One recording's own level and the reasons (the rules of the module docstring)."""
    found: list[tuple[int, str]] = []
    for comp, grade in grades.items():
        if grade in ("clear", "probable"):
            found.append((level(GRADE_LEVEL[grade]), f"{comp} {grade}"))
    z = iso_zone(features.get("velocity_rms_mm_s"))
    if z is not None and ZONE_LEVEL[z] != "ok":
        found.append((level(ZONE_LEVEL[z]), f"ISO 10816-3 zone {z}"))
    for name in FEATURES:
        lv = feature_level(features.get(name), (limits or {}).get(name))
        if lv is not None and lv != "ok":
            lim = (limits or {})[name][lv]
            found.append((level(lv), f"{name} {features[name]:.4g} above its {lv} limit "
                                      f"{lim:.4g}"))
    if not found:
        return "ok", []
    top = max(lv for lv, _ in found)
    return STATES[top], [why for lv, why in found if lv == top]


@dataclass
class Tracker:
    """One confirmed value (a state or a grade) fed recording by recording."""

    subject: str
    confirm: int = CONFIRM
    value: str | None = None
    since: datetime | None = None
    _run_value: str | None = None
    _run: list[tuple[datetime, int]] = field(default_factory=list)

    def feed(self, value: str, time: datetime, recording_id: int, reason: str
             ) -> dict[str, Any] | None:
        """Take one recording's value; returns the event when the confirmed value changes."""
        if self.value is None:
            self.value, self.since = value, time
            self._run_value, self._run = None, []
            return {"subject": self.subject, "old": None, "new": value, "time": time,
                    "recording_id": recording_id, "reason": reason}
        if value == self.value:
            self._run_value, self._run = None, []
            return None
        if value != self._run_value:
            self._run_value, self._run = value, []
        self._run.append((time, recording_id))
        if len(self._run) < self.confirm:
            return None
        old, start = self.value, self._run[0]
        self.value, self.since = value, start[0]
        self._run_value, self._run = None, []
        return {"subject": self.subject, "old": old, "new": value, "time": start[0],
                "recording_id": recording_id,
                "reason": f"{reason} ({self.confirm} consecutive recordings)"}


    def to_json(self) -> dict[str, Any]:
        """The tracker's whole state, for the position's summary row."""
        return {"value": self.value, "since": _iso(self.since), "run_value": self._run_value,
                "run": [[t.isoformat(), i] for t, i in self._run]}

    @classmethod
    def from_json(cls, subject: str, d: Mapping[str, Any], confirm: int = CONFIRM
                  ) -> Tracker:
        t = cls(subject, confirm, d["value"],
                None if d["since"] is None else datetime.fromisoformat(d["since"]))
        t._run_value = d["run_value"]
        t._run = [(datetime.fromisoformat(a), int(b)) for a, b in d["run"]]
        return t


def _iso(t: datetime | None) -> str | None:
    return None if t is None else t.isoformat()


@dataclass
class Judge:
    """A position's confirmed state and grades, fed one recording at a time in time order."""

    state: Tracker
    components: dict[str, Tracker]

    @classmethod
    def new(cls, confirm: int = CONFIRM) -> Judge:
        return cls(Tracker("state", confirm), {c: Tracker(c, confirm) for c in COMPONENT_COLUMNS})

    def feed(self, row: Mapping[str, Any], limits: Mapping[str, Mapping[str, float]] | None
             ) -> tuple[str, list[str], list[dict[str, Any]]]:
        """One recording (its "id", "time", features and grade columns): its verdict, the
        reasons, and the events it confirms."""
        grades = {c: row[col] for c, col in COMPONENT_COLUMNS.items()}
        v, reasons = verdict({f: row[f] for f in FEATURES}, grades, limits)
        events = []
        for c, tracker in self.components.items():
            g = grades[c]
            if g is None:
                continue
            ev = tracker.feed(g, row["time"], row["id"], f"graded {g}")
            if ev is not None:
                events.append(ev)
        ev = self.state.feed(v, row["time"], row["id"], "; ".join(reasons) or "nothing raised")
        if ev is not None:
            events.append(ev)
        return v, reasons, events

    def to_json(self) -> dict[str, Any]:
        return {"state": self.state.to_json(),
                "components": {c: t.to_json() for c, t in self.components.items()}}

    @classmethod
    def from_json(cls, d: Mapping[str, Any], confirm: int = CONFIRM) -> Judge:
        return cls(Tracker.from_json("state", d["state"], confirm),
                   {c: Tracker.from_json(c, d["components"][c], confirm)
                    for c in COMPONENT_COLUMNS})


@dataclass(frozen=True)
class Replay:
    """A position's history judged in time order."""

    verdicts: list[tuple[str, list[str]]]
    judge: Judge
    events: list[dict[str, Any]]

    @property
    def state(self) -> Tracker:
        return self.judge.state

    @property
    def components(self) -> dict[str, Tracker]:
        return self.judge.components


def replay(rows: Sequence[Mapping[str, Any]],
           limits: Mapping[str, Mapping[str, float]] | None,
           confirm: int = CONFIRM) -> Replay:
    """Judge ``rows`` (each with "id", "time", the :data:`FEATURES` and the grade columns,
    sorted by time) against ``limits``: every recording's verdict, the confirmed state and
    grades, and the events in order."""
    judge = Judge.new(confirm)
    verdicts: list[tuple[str, list[str]]] = []
    events: list[dict[str, Any]] = []
    for row in rows:
        v, reasons, evs = judge.feed(row, limits)
        verdicts.append((v, reasons))
        events.extend(evs)
    return Replay(verdicts, judge, events)
