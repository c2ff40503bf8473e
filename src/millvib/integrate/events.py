"""Closed-form event times of the bearing force at constant speed, and the step boundaries
that follow them.

At constant speed every angle is linear in time: roller j is at phi_j = 2*pi*j/Z + omega_c*t
(eq. 22) and the inner pit centre at start + omega_s*t (eq. 4). The force jumps or kinks when

* the inner pit centre enters or leaves the load zone (eq. 6: a jump when a roller is over it);
* a roller reaches an edge of the inner pit (the square-root edge of eq. 8), or the point
  inside it where the contact length L_e - y of eq. (6) reaches zero (only when 2a > L_e);
* a roller reaches an edge of the outer pit or its centre (eqs. 15-17: p = phi_do/2 -
  |theta - centre| has a kink there),

and each of these is a time t = (angle - offset + 2*pi*m)/speed. :func:`event_boundaries`
makes them step boundaries, uses fine steps while a roller is over a pit, and one step per
output interval elsewhere. The contact switch max(delta, 0) of eq. (24) depends on the
state, not on the angles alone, and has no closed-form time; it is resolved by the fine steps
while a roller is over a pit, where the release of eqs. (15)-(20) moves it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import faults, kinematics
from millvib.parameters import Parameters

Array = NDArray[np.float64]
TWO_PI = 2.0 * math.pi


def _times(base: Array, speed: float, t_end: float, pad: int = 1) -> Array:
    """All t = (base + 2*pi*m)/speed for integer m with t in [-period*pad, t_end +
    period*pad] (period = 2*pi/speed), for every entry of ``base`` [rad]; speed > 0."""
    period = TWO_PI / speed
    m0 = math.floor(-float(np.max(base)) / TWO_PI) - pad
    m1 = math.ceil((speed * t_end - float(np.min(base))) / TWO_PI) + pad
    m = np.arange(m0, m1 + 1, dtype=np.float64)
    t = (np.asarray(base, dtype=np.float64)[..., None] + TWO_PI * m) / speed
    t = t.ravel()
    return t[(t >= -period * pad) & (t <= t_end + period * pad)]


def _covered(x: Array, starts: Array, length: float) -> NDArray[np.bool_]:
    """Whether each x (sorted) lies in one of the intervals [s, s + length) [s]: +1 where an
    interval begins and -1 where it ends, summed along x."""
    mark = np.zeros(x.size + 1, dtype=np.int64)
    np.add.at(mark, np.searchsorted(x, starts, "left"), 1)
    np.add.at(mark, np.searchsorted(x, starts + length, "left"), -1)
    return np.cumsum(mark[:-1]) > 0


def pit_events(params: Parameters, t_end: float) -> tuple[Array, list[tuple[Array, float, str]]]:
    """Event times in (0, t_end) [s] (sorted) and the over-pit intervals as (starts [s],
    length [s], which pit) at constant speed; an inner interval counts only while the pit is
    in the load zone (see :func:`over_pit`)."""
    b, f = params.bearing, params.fault
    n = params.operation.speed_rpm
    omega_s = kinematics.shaft_angular_speed(n)
    omega_c = kinematics.cage_angular_speed(b, n)
    z = b.rollers
    offsets = TWO_PI * np.arange(z) / z
    events: list[Array] = []
    spans: list[tuple[Array, float, str]] = []
    if f.has_outer:
        half = 0.5 * faults.outer_fault_angular_width(f.outer_width_mm,
                                                      0.5 * b.outer_race_diameter_mm)
        centre = faults.OUTER_FAULT_CENTRE
        for a in (centre - half, centre, centre + half):
            events.append(_times(a - offsets, omega_c, t_end))
        spans.append((_times(centre - half - offsets, omega_c, t_end), 2 * half / omega_c,
                      "outer"))
    if f.has_inner:
        start = math.radians(params.operation.inner_fault_start_deg)
        lo, hi = faults.LOAD_ZONE
        zone = _times(np.array([lo - start]), omega_s, t_end)
        zone_len = (hi - lo) / omega_s
        events.append(zone)
        events.append(zone + zone_len)
        half = 0.5 * faults.inner_fault_angular_width(f.inner_circumferential_mm,
                                                      b.outer_race_diameter_mm)
        w = omega_s - omega_c  # rel_j = offset_j - start - w*t = a at (offset-start-a+2 pi m)/w
        marks = [half, -half]
        length, axial = b.roller_length_mm, f.inner_axial_mm
        if 2.0 * axial > length:
            d_k = half * math.sqrt(1.0 - (length / (2.0 * axial)) ** 2)
            marks += [d_k, -d_k]
        geo: list[Array] = [_times(offsets - start - a, w, t_end) for a in marks]
        inner = np.sort(np.concatenate(geo))
        events.append(inner[_covered(inner, zone, zone_len)])
        spans.append((_times(offsets - start - half, w, t_end), 2 * half / w, "inner"))
        spans.append((zone, zone_len, "zone"))
    ev = np.concatenate(events) if events else np.empty(0)
    ev = np.sort(ev[(ev > 0.0) & (ev < t_end)])
    return ev, spans


def over_pit(x: Array, spans: list[tuple[Array, float, str]]) -> tuple[NDArray[np.bool_],
                                                                       NDArray[np.bool_]]:
    """Whether a roller is over the outer pit, and over the inner pit while it is in the load
    zone, at each time x [s] (sorted; intervals of :func:`pit_events`)."""
    cover = {name: _covered(x, s, length) for s, length, name in spans}
    no = np.zeros(x.shape, dtype=bool)
    outer = cover.get("outer", no)
    inner = cover["inner"] & cover["zone"] if "inner" in cover else no
    return outer, inner


def event_boundaries(params: Parameters, dt: float, n_steps: int, steps: dict[str, float],
                     refine: int = 1, max_steps: int | None = None
                     ) -> tuple[Array, NDArray[np.int64]] | int:
    """Step boundaries [s] and their kinds (sample index k >= 0 at t = k*dt, -1 an event,
    -2 a plain substep) for a run of n_steps output intervals of dt [s].

    ``steps`` gives the largest step [s] while a roller is over the outer pit ("outer pit
    passage") or the inner pit ("inner pit passage") and elsewhere ("coarse"); events (of
    :func:`pit_events`, only with the pit steps given) split the intervals, and every
    piece is cut into equal steps no longer than its limit, each then into ``refine``.
    With more than ``max_steps`` steps, returns their number instead (nothing is built)."""
    t_end = n_steps * dt
    samples = np.arange(n_steps + 1, dtype=np.float64) * dt
    has_events = "outer pit passage" in steps or "inner pit passage" in steps
    if has_events:
        ev, spans = pit_events(params, t_end)
        near = np.abs(ev / dt - np.round(ev / dt)) < 1e-6  # on a sample: the sample serves
        ev = ev[~near]
        if ev.size > 1:
            ev = ev[np.concatenate(([True], np.diff(ev) > 1e-6 * dt))]
    else:
        ev, spans = np.empty(0), []
    times = np.concatenate((samples, ev))
    kind = np.concatenate((np.arange(n_steps + 1, dtype=np.int64),
                           np.full(ev.size, -1, dtype=np.int64)))
    order = np.argsort(times, kind="stable")
    times, kind = times[order], kind[order]
    starts, lens = times[:-1], np.diff(times)
    limit = np.full(starts.size, steps["coarse"])
    if has_events:
        outer, inner = over_pit(starts + 0.5 * lens, spans)
        if "outer pit passage" in steps:
            limit[outer] = np.minimum(limit[outer], steps["outer pit passage"])
        if "inner pit passage" in steps:
            limit[inner] = np.minimum(limit[inner], steps["inner pit passage"])
    counts = np.maximum(1, np.ceil(lens / limit * (1 - 1e-9))).astype(np.int64) * refine
    total = int(np.sum(counts))
    if max_steps is not None and total > max_steps:
        return total
    seg = np.repeat(np.arange(starts.size), counts)
    first = np.cumsum(counts) - counts
    local = np.arange(seg.size) - first[seg]
    bounds = np.empty(seg.size + 1)
    bounds[:-1] = starts[seg] + local * (lens[seg] / counts[seg])
    bounds[-1] = t_end
    kinds = np.full(seg.size + 1, -2, dtype=np.int64)
    kinds[first] = kind[:-1]
    kinds[-1] = n_steps
    return bounds, kinds


__all__ = ["event_boundaries", "over_pit", "pit_events"]
