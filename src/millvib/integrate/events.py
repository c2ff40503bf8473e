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
makes them step boundaries, uses fine steps while a roller is over a pit, and two steps per
three output intervals elsewhere (the samples between boundaries come from dense output).
Next to a point where the inner pit's stiffness has an unbounded slope (an edge of eq. 8:
K_j - K ~ sqrt(distance); the zero of L_e - y: K_j ~ distance^(8/9)) the steps grow from
1/8 of the pit step (:data:`GRADE`), so that RK4 does not lose its order there. The
contact switch max(delta, 0) of eq. (24) depends on the state, not on the angles alone, and
has no closed-form time.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import faults, kinematics
from millvib.parameters import Parameters

#: Kinds of a step boundary in :attr:`RunPlan.kinds`: >= 0 the index of the output sample
#: there; EVENT a closed-form event time (a jump or kink of the force); SUBSTEP neither.
EVENT, SUBSTEP = -1, -2
#: Events closer than this fraction of the output interval to a sample or to each other are
#: merged into it [-].
EVENT_MERGE = 1e-6

Array = NDArray[np.float64]
TWO_PI = 2.0 * math.pi
#: Boundaries next to a singular point of the inner pit's stiffness, as fractions of the pit
#: step h from the point: steps h/8, h/8, h/4, h/2, then h [-].
GRADE = (0.125, 0.25, 0.5)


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


def _near_sample(x: Array, dt: float, tol: float) -> tuple[NDArray[np.bool_], Array]:
    """Whether each time x [s] is within tol*dt of a sample k*dt, and the nearest k (as
    floats)."""
    pos = x / dt
    k = np.round(pos)
    return np.abs(pos - k) < tol, k


def _merged(x: Array, gap: float) -> Array:
    """The sorted times x [s] without those within ``gap`` [s] of the one before."""
    if x.size > 1:
        x = x[np.concatenate(([True], np.diff(x) > gap))]
    return x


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
    ev, spans, _ = _pit_events(params, t_end)
    return ev, spans


def singular_points(params: Parameters, t_end: float) -> tuple[Array, Array]:
    """Times in (0, t_end) [s] at which the inner pit's stiffness has an unbounded slope, while
    the pit is in the load zone: where a roller enters the pit (singular after it) and where
    it leaves (singular before it); the zero of the contact length counts as both."""
    _, _, (after, before) = _pit_events(params, t_end)
    return after, before


def _pit_events(params: Parameters, t_end: float
                ) -> tuple[Array, list[tuple[Array, float, str]], tuple[Array, Array]]:
    b, f = params.bearing, params.fault
    n = params.operation.speed_rpm
    omega_s = kinematics.shaft_angular_speed(n)
    omega_c = kinematics.cage_angular_speed(b, n)
    z = b.rollers
    offsets = TWO_PI * np.arange(z) / z
    events: list[Array] = []
    spans: list[tuple[Array, float, str]] = []
    singular = (np.empty(0), np.empty(0))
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
        in_zone = [g[_covered(g, zone, zone_len)] for g in (np.sort(x) for x in geo)]
        events.append(np.concatenate(in_zone))  # (all events are sorted together below)
        # rel decreases with t: +half is the entry, -half the exit; the zero of L_e - y
        # (when there is one) is singular on both sides
        after = np.concatenate([in_zone[0], *in_zone[2:]])
        before = np.concatenate([in_zone[1], *in_zone[2:]])
        singular = (np.sort(after[(after > 0.0) & (after < t_end)]),
                    np.sort(before[(before > 0.0) & (before < t_end)]))
        spans.append((_times(offsets - start - half, w, t_end), 2 * half / w, "inner"))
        spans.append((zone, zone_len, "zone"))
    ev = np.concatenate(events) if events else np.empty(0)
    ev = np.sort(ev[(ev > 0.0) & (ev < t_end)])
    return ev, spans, singular


def over_pit(x: Array, spans: list[tuple[Array, float, str]]) -> tuple[NDArray[np.bool_],
                                                                       NDArray[np.bool_]]:
    """Whether a roller is over the outer pit, and over the inner pit while it is in the load
    zone, at each time x [s] (sorted; intervals of :func:`pit_events`)."""
    cover = {name: _covered(x, s, length) for s, length, name in spans}
    no = np.zeros(x.shape, dtype=bool)
    outer = cover.get("outer", no)
    inner = cover["inner"] & cover["zone"] if "inner" in cover else no
    return outer, inner


class Grid(NamedTuple):
    """Step boundaries of a run and where its output samples are (see
    :class:`millvib.integrate.plan.RunPlan`)."""

    boundaries: Array  #: increasing times [s], from 0 to the end of the run
    kinds: NDArray[np.int64]  #: per boundary: the sample index k >= 0, EVENT or SUBSTEP
    nudge: NDArray[np.bool_]  #: per boundary: a jump or kink of the force is there
    dense_steps: NDArray[np.int64]  #: per sample inside a step: the step's index
    dense_samples: NDArray[np.int64]  #: the indices of those samples (increasing)


def event_boundaries(params: Parameters, dt: float, n_steps: int, steps: dict[str, float],
                     refine: int = 1, max_steps: int | None = None, knot_every: int = 1
                     ) -> Grid | int:
    """Step boundaries [s] for a run of n_steps output intervals of dt [s] (samples at
    t_k = k*dt).

    Every ``knot_every``-th sample (and the first and last) is a boundary, except where a
    roller is over a pit whose step limit is finer than the coarse one; so are the events of
    :func:`pit_events` (only with a pit step given) and, next to the singular points of
    :func:`singular_points`, the points :data:`GRADE` of the inner pit step from them. An
    event within :data:`EVENT_MERGE` dt of a sample moves onto it
    (the sample is then marked as an event). ``steps`` gives the largest step [s] while a
    roller is over the outer pit ("outer pit passage") or the inner pit ("inner pit
    passage") and elsewhere ("coarse"); every piece between boundaries is cut into equal
    steps no longer than its limit, each then into ``refine``. A step boundary within 1e-9 dt
    of a sample becomes that sample; the other samples lie inside steps (dense output). With
    more than ``max_steps`` steps, returns their number instead (nothing is built)."""
    t_end = n_steps * dt
    knots = np.arange(0, n_steps + 1, knot_every, dtype=np.int64)
    if knots[-1] != n_steps:
        knots = np.append(knots, n_steps)
    has_events = "outer pit passage" in steps or "inner pit passage" in steps
    at_sample = np.empty(0, dtype=np.int64)
    grade = np.empty(0)
    if has_events:
        ev, spans, (after, before) = _pit_events(params, t_end)
        near, k_near = _near_sample(ev, dt, EVENT_MERGE)  # on a sample: the sample serves
        at_sample = k_near[near].astype(np.int64)
        ev = _merged(ev[~near], EVENT_MERGE * dt)
        if "inner pit passage" in steps and (after.size or before.size):
            h = min(steps["coarse"], steps["inner pit passage"])
            fr = np.asarray(GRADE) * h
            g = np.concatenate(((after[:, None] + fr).ravel(), (before[:, None] - fr).ravel()))
            g = np.sort(g[(g > 0.0) & (g < t_end)])
            g = g[~_near_sample(g, dt, EVENT_MERGE)[0]]  # a sample serves
            if ev.size and g.size:  # an event serves
                j = np.clip(np.searchsorted(ev, g), 1, ev.size) - 1
                k = np.clip(j + 1, 0, ev.size - 1)
                gap = np.minimum(np.abs(g - ev[j]), np.abs(g - ev[k]))
                g = g[gap > EVENT_MERGE * dt]
            grade = _merged(g, EVENT_MERGE * dt)
    else:
        ev, spans = np.empty(0), []
    if has_events:  # where the pit steps are finer than the coarse ones, no sample is a knot
        mid_outer, mid_inner = over_pit(knots.astype(np.float64) * dt, spans)
        drop = np.zeros(knots.size, dtype=bool)
        for name, over in (("outer pit passage", mid_outer), ("inner pit passage", mid_inner)):
            if name in steps and steps[name] < steps["coarse"]:
                drop |= over
        drop[0] = drop[-1] = False
        knots = knots[~drop]
    is_event = np.zeros(n_steps + 1, dtype=bool)  # masks over the samples: O(n), no sort
    is_event[at_sample] = True
    is_knot = is_event.copy()
    is_knot[knots] = True
    samples = np.flatnonzero(is_knot).astype(np.int64)
    times = np.concatenate((samples * dt, ev, grade))
    kind = np.concatenate((samples, np.full(ev.size, EVENT, dtype=np.int64),
                           np.full(grade.size, SUBSTEP, dtype=np.int64)))
    flag = np.concatenate((is_event[samples], np.ones(ev.size, dtype=bool),
                           np.zeros(grade.size, dtype=bool)))
    order = np.argsort(times, kind="stable")
    times, kind, flag = times[order], kind[order], flag[order]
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
    kinds = np.full(seg.size + 1, SUBSTEP, dtype=np.int64)
    kinds[first] = kind[:-1]
    kinds[-1] = n_steps
    nudge = np.zeros(seg.size + 1, dtype=bool)
    nudge[first] = flag[:-1]
    sub = np.flatnonzero(kinds == SUBSTEP)  # substeps on a sample become the sample
    on, k_sub = _near_sample(bounds[sub], dt, 1e-9)
    k_on = k_sub[on].astype(np.int64)
    bounds[sub[on]] = k_on * dt
    kinds[sub[on]] = k_on
    held = np.zeros(n_steps + 1, dtype=bool)
    held[kinds[kinds >= 0]] = True
    dense_samples = np.flatnonzero(~held).astype(np.int64)
    dense_steps = (np.searchsorted(bounds, dense_samples * dt, "right") - 1).astype(np.int64)
    return Grid(bounds, kinds, nudge, dense_steps, dense_samples)


__all__ = ["GRADE", "Grid", "event_boundaries", "over_pit", "pit_events",
           "singular_points"]
