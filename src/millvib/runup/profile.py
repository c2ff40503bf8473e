"""Speed profiles of a run-up: roll speed [r/min] against time [s], linear between points.

A profile holds its points (time_s, speed_rpm), from t = 0 to its end; after the last point
the speed stays at its last value. Speeds are positive (the order analysis needs a shaft angle
that grows).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.errors import MillvibError, is_real
from millvib.mill.model import SpeedSchedule
from millvib.parameters import BearingGeometry

Array = NDArray[np.float64]

#: Time columns a speed table may have, with their factor to seconds.
TIME_UNITS = {"time_s": 1.0, "time_ms": 1e-3}
#: Speed columns a speed table may have, with their factor to r/min.
SPEED_UNITS = {"speed_rpm": 1.0, "speed_hz": 60.0, "speed_rps": 60.0}
#: Fewest roll revolutions a speed table must give (as a recording to ``analyze``).
MIN_TABLE_REVOLUTIONS = 5.0


def _decode(p: Path) -> str:
    """The text of a table: UTF-16 by its byte-order mark, else UTF-8 (its mark dropped),
    else cp1252 or latin-1 (which read every byte)."""
    raw = p.read_bytes()
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError:
            raise MillvibError(f"speed table {str(p)!r}: a UTF-16 mark but not UTF-16 text"
                               ) from None
    if b"\x00" in raw:
        raise MillvibError(f"speed table {str(p)!r}: not a text file (it holds NUL bytes); "
                           "give a CSV table time_s,speed_rpm")
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(encoding)
        except UnicodeDecodeError:
            continue
    return raw.decode("latin-1")


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """Roll speed ``speed_rpm`` [r/min] at the times ``time_s`` [s] (t_0 = 0, strictly
    increasing), linear in between; at least two points. Validated on construction."""

    time_s: Array
    speed_rpm: Array

    def __post_init__(self) -> None:
        for name in ("time_s", "speed_rpm"):
            value = getattr(self, name)
            if isinstance(value, str | bytes) or (not isinstance(value, np.ndarray | Sequence)
                                                  and not is_real(value)):
                raise TypeError(f"speed profile: {name} expected numbers (an array or a list), "
                                f"got {type(value).__name__}")
        try:
            t = np.array(self.time_s, dtype=float, ndmin=1)
            n = np.array(self.speed_rpm, dtype=float, ndmin=1)
        except (TypeError, ValueError):
            raise MillvibError("speed profile: time_s and speed_rpm must be numbers") from None
        if t.ndim != 1 or n.shape != t.shape:
            raise MillvibError(f"speed profile: {t.size} times but {n.size} speeds; they must "
                               "pair up")
        if t.size < 2:
            raise MillvibError("speed profile: needs at least two (time_s, speed_rpm) points")
        if not np.all(np.isfinite(t)) or t[0] != 0.0:
            raise MillvibError(f"speed profile: time_s = {t[0]:g} at the first point; it must "
                               "start at 0 and be finite")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            raise MillvibError(f"speed profile: time_s = {t[bad[0] + 1]:g} after {t[bad[0]]:g};"
                               " times must increase strictly")
        wrong = np.flatnonzero(~np.isfinite(n) | (n <= 0.0))
        if wrong.size:
            raise MillvibError(f"speed profile: speed_rpm = {n[wrong[0]]:g} at time_s = "
                               f"{t[wrong[0]]:g}; allowed: positive finite speeds [r/min]")
        t.setflags(write=False)
        n.setflags(write=False)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_rpm", n)

    @classmethod
    def ramp(cls, from_rpm: float, to_rpm: float, ramp_s: float, hold_before_s: float = 0.0,
             hold_after_s: float = 0.0) -> SpeedProfile:
        """Constant ``from_rpm`` for ``hold_before_s``, linear to ``to_rpm`` over ``ramp_s``,
        then constant for ``hold_after_s`` [r/min, s]. A coast-down has to_rpm < from_rpm."""
        for name, value, positive in (("from_rpm", from_rpm, True), ("to_rpm", to_rpm, True),
                                      ("ramp_s", ramp_s, True),
                                      ("hold_before_s", hold_before_s, False),
                                      ("hold_after_s", hold_after_s, False)):
            if not is_real(value) or not math.isfinite(value) or (
                    value <= 0.0 if positive else value < 0.0):
                allowed = "positive" if positive else "zero or positive"
                raise MillvibError(f"{name} = {value!r}: allowed: {allowed} finite numbers")
        from_rpm, to_rpm, ramp_s = float(from_rpm), float(to_rpm), float(ramp_s)
        hold_before_s, hold_after_s = float(hold_before_s), float(hold_after_s)
        times = [0.0]
        speeds = [float(from_rpm)]
        if hold_before_s > 0.0:
            times.append(hold_before_s)
            speeds.append(float(from_rpm))
        times.append(hold_before_s + ramp_s)
        speeds.append(float(to_rpm))
        if hold_after_s > 0.0:
            times.append(hold_before_s + ramp_s + hold_after_s)
            speeds.append(float(to_rpm))
        return cls(np.array(times), np.array(speeds))

    @classmethod
    def constant(cls, speed_rpm: float, duration_s: float) -> SpeedProfile:
        """The same speed from 0 to ``duration_s`` (a run-up that is a steady run)."""
        return cls(np.array([0.0, duration_s]), np.array([speed_rpm, speed_rpm]))

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> SpeedProfile:
        """Read a table of times and roll speeds: a header line names a time column
        (``time_s`` [s] or ``time_ms`` [ms]) and a speed column (``speed_rpm`` [r/min], or
        ``speed_hz`` / ``speed_rps`` [rev/s]); comma, semicolon or tab separated; lines
        starting with # are comments. UTF-8 (with or without the byte-order mark
        spreadsheets write), UTF-16 with its mark, or latin-1/cp1252 text. A table whose
        speeds give fewer than :data:`MIN_TABLE_REVOLUTIONS` roll revolutions over its
        duration is refused (speeds in rev/s under a ``speed_rpm`` header give sixty times
        too few)."""
        p = Path(path)
        if not p.is_file():
            raise MillvibError(f"speed table {str(p)!r}: no such file")
        text = _decode(p)
        lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
        if not lines:
            raise MillvibError(f"speed table {str(p)!r}: empty; needs a header time_s,speed_rpm")
        sep = next((c for c in (",", ";", "\t") if c in lines[0]), ",")
        rows = list(csv.reader(lines, delimiter=sep))
        header = [h.strip().lower() for h in rows[0]]
        time_col = next((h for h in TIME_UNITS if h in header), None)
        speed_col = next((h for h in SPEED_UNITS if h in header), None)
        if time_col is None or speed_col is None:
            raise MillvibError(f"speed table {str(p)!r}: header {sep.join(rows[0])!r}; it must "
                               "name the columns time_s and speed_rpm (or time_ms [ms]; "
                               "speed_hz or speed_rps [rev/s])")
        it, isp = header.index(time_col), header.index(speed_col)
        times, speeds = [], []
        for line, row in enumerate(rows[1:], start=2):
            try:
                times.append(float(row[it]) * TIME_UNITS[time_col])
                speeds.append(float(row[isp]) * SPEED_UNITS[speed_col])
            except (ValueError, IndexError):
                raise MillvibError(f"speed table {str(p)!r}, row {line}: {sep.join(row)!r} is "
                                   f"not two numbers {time_col}, {speed_col}") from None
        try:
            prof = cls(np.array(times), np.array(speeds))
        except MillvibError as exc:
            raise MillvibError(f"speed table {str(p)!r}: {exc}") from None
        revs = prof.revolutions
        if revs < MIN_TABLE_REVOLUTIONS:
            hint = (" are the speeds in rev/s? then name the column speed_hz;"
                    if speed_col == "speed_rpm" else "")
            raise MillvibError(
                f"speed table {str(p)!r}: its speeds ({prof.min_rpm:g}-{prof.max_rpm:g} "
                f"r/min) turn the roll {revs:.3g} times in its {prof.duration_s:g} s;{hint} "
                f"allowed: at least {MIN_TABLE_REVOLUTIONS:g} revolutions (the run-up's order "
                "analysis needs them)")
        return prof

    @property
    def revolutions(self) -> float:
        """Roll revolutions over the profile (the integral of the speed, linear between
        points)."""
        return float(np.sum(np.diff(self.time_s) * 0.5 * (self.speed_rpm[1:]
                                                           + self.speed_rpm[:-1])) / 60.0)

    @property
    def duration_s(self) -> float:
        """Time of the last point [s]."""
        return float(self.time_s[-1])

    @property
    def max_rpm(self) -> float:
        return float(self.speed_rpm.max())

    @property
    def min_rpm(self) -> float:
        return float(self.speed_rpm.min())

    @property
    def is_constant(self) -> bool:
        return bool(np.all(self.speed_rpm == self.speed_rpm[0]))

    def speed_at(self, t: ArrayLike) -> Array:
        """Roll speed at times ``t`` [r/min] (linear between points, constant after)."""
        return np.interp(np.asarray(t, dtype=float), self.time_s, self.speed_rpm)

    def schedule(self, bearing: BearingGeometry) -> SpeedSchedule:
        """The model's speed schedule (roll and cage speeds by eqs. 5, 23 at each point)."""
        return SpeedSchedule.from_rpm(bearing, self.time_s, self.speed_rpm)

    def describe(self) -> str:
        if self.is_constant:
            return f"constant {self.speed_rpm[0]:g} r/min for {self.duration_s:g} s"
        return (f"{self.speed_rpm[0]:g} -> {self.speed_rpm[-1]:g} r/min over "
                f"{self.duration_s:g} s ({self.time_s.size} points)")
