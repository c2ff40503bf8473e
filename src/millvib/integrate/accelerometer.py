"""The simulated accelerometer: what a data-acquisition system records of a run.

A run's output is sampled at ``sample_rate_hz`` and faithful up to ``bandwidth_hz`` (the
[run] keys of the same names), whatever the integration does. The integrator provides the
state and the bearing force on an internal grid of ``oversample`` samples per output sample
(h = 1/(oversample * sample_rate_hz)); the recorder then

1. averages every signal over [t_k - h, t_k + h] around each internal sample: the
   displacements and velocities by Simpson's rule; the work-roll acceleration a2 by
   Simpson's rule on eq. (25) evaluated at the samples (F_b(t, u) in closed form at each
   sample's own time), except next to a closed-form event of the force (a jump or kink at a
   pit edge, :attr:`RunPlan.nudge`), where the exact mean (v2(t + h) - v2(t - h))/(2h) is
   taken, so a jump enters with its exact time and area whatever the grid (a fixed step,
   whose events are not known, takes the velocity difference everywhere: its samples are
   the steps' own ends); the bearing force from eq. (25) solved for F_b with those means, so
   that eq. (25) holds between the recorded states, force and accelerations;
2. low-passes them with one linear-phase FIR anti-alias filter (:func:`design`, scipy's
   ``firwin2`` with a Kaiser window): gain 1/sinc(2 f h) to midway between ``bandwidth_hz``
   and sample_rate_hz/2, 0 above, the window's transition between the two (so that box and
   filter together pass the band with the stated ripple), at least :data:`STOPBAND_DB` down
   from the Nyquist frequency of ``sample_rate_hz`` on;
3. keeps every ``oversample``-th sample (decimation), at t_j = j/sample_rate_hz.

The filter looks :attr:`Accelerometer.half` internal samples ahead and behind: the
integration runs that far past the last output sample, and the run's state at rest stands
for the times before t = 0, so only the first ``half`` internal samples (a fraction of a
millisecond, inside the discarded settling part) carry the filter's start-up transient.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from millvib.integrate.plan import RunPlan
    from millvib.mill.model import ModelConstants

Array = NDArray[np.float64]

#: Internal samples per output sample of a run with event-aligned steps [-] (4: measured by
#: benchmarks/accelerometer.py, 8 buys no accuracy that matters for twice the force
#: evaluations).
OVERSAMPLE = 4
#: Fewest internal samples per output sample (a fixed step is at most
#: 1/(MIN_OVERSAMPLE*sample_rate_hz)) [-].
MIN_OVERSAMPLE = 4
#: Stop-band attenuation of the anti-alias filter from sample_rate_hz/2 on [dB]; the
#: pass-band ripple of a Kaiser-window design is the same fraction, 10^(-STOPBAND_DB/20).
STOPBAND_DB = 80.0
#: The stated pass-band ripple of box average and filter together, up to bandwidth_hz
#: (measured by the tests on closed-form sines: at most 1.1e-3, at the band edge of
#: displacements and velocities with 4 internal samples an output sample, where Simpson's
#: rule departs from the exact mean; 1e-4 with 8) [-].
PASSBAND_RIPPLE = 2e-3
#: Default sample rate [Hz] and faithful band [Hz]: a common acquisition rate and its
#: usable band, sample_rate/2.56.
DEFAULT_SAMPLE_RATE_HZ = 51200.0
DEFAULT_BANDWIDTH_HZ = 20000.0
#: A recording's faithful band, when its file does not state one: fs/BAND_DIVISOR.
BAND_DIVISOR = 2.56
#: State columns (x1, x2, x3, v1, v2, v3): all of them, and those that eq. (25) solved for
#: F_b needs (x1, x2, v1, v2; with F_b, all that x2 and a2 need).
ALL_STATES = (0, 1, 2, 3, 4, 5)
A2_STATES = (0, 1, 3, 4)


#: The designs of :func:`design_taps` for the usual bands (fs/2.56 with 4 internal samples:
#: every default run and every recording whose band is not stated), so that a run loads no
#: scipy.signal (a second of a command's start-up); ``tests/unit/test_accelerometer.py``
#: checks them against scipy's design. Written by :func:`write_shipped_taps`.
SHIPPED_TAPS = Path(__file__).with_name("anti_alias_taps.json")


def _key(sample_rate_hz: float, bandwidth_hz: float, oversample: int) -> str:
    """What a design depends on: the band as a fraction of the sample rate (to 12 digits;
    every frequency of the design is a multiple of the sample rate) and the oversampling."""
    return f"{bandwidth_hz / sample_rate_hz:.12f}/{int(oversample)}"


@cache
def _shipped() -> dict[str, list[float]]:
    try:
        data: dict[str, list[float]] = json.loads(SHIPPED_TAPS.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data


@cache
def design(sample_rate_hz: float, bandwidth_hz: float, oversample: int) -> Array:
    """Taps of the anti-alias filter at the internal rate oversample*sample_rate_hz (odd
    length, symmetric: linear phase, delay (len - 1)/2 internal samples): the shipped design
    of :data:`SHIPPED_TAPS` where there is one, else :func:`design_taps`."""
    taps = _shipped().get(_key(sample_rate_hz, bandwidth_hz, oversample))
    if taps is not None:
        return np.asarray(taps, dtype=np.float64)
    return design_taps(sample_rate_hz, bandwidth_hz, oversample)


def design_taps(sample_rate_hz: float, bandwidth_hz: float, oversample: int) -> Array:
    """The filter's design by scipy.signal (``kaiserord``, ``firwin2``; see the module
    docstring)."""
    from scipy.signal import firwin2, kaiser_beta, kaiserord

    fi = oversample * sample_rate_hz
    stop = 0.5 * sample_rate_hz
    numtaps, _ = kaiserord(STOPBAND_DB, (stop - bandwidth_hz) / (0.5 * fi))
    numtaps += 1 - numtaps % 2  # odd: a whole-sample delay
    cutoff = 0.5 * (bandwidth_hz + stop)  # the Kaiser window's transition: centred here
    f_pass = np.linspace(0.0, cutoff, 64)
    gain_pass = 1.0 / np.sinc(2.0 * f_pass / fi)  # undo the box of width 2h
    freq = np.concatenate((f_pass, [cutoff, 0.5 * fi]))
    gain = np.concatenate((gain_pass, [0.0, 0.0]))
    nfreqs = 1 + 2 ** math.ceil(math.log2(8 * numtaps))
    taps = firwin2(numtaps, freq, gain, nfreqs=nfreqs,
                   window=("kaiser", kaiser_beta(STOPBAND_DB)), fs=fi)
    return np.asarray(taps, dtype=np.float64)


#: The designs shipped in :data:`SHIPPED_TAPS`: (band as a fraction of the rate, oversample).
SHIPPED_DESIGNS = ((1.0 / BAND_DIVISOR, OVERSAMPLE),)


def write_shipped_taps(path: Path = SHIPPED_TAPS) -> None:
    """Write the designs of :data:`SHIPPED_DESIGNS` (floats in full precision) to ``path``."""
    table = {_key(1.0, r, m): design_taps(1.0, r, m).tolist() for r, m in SHIPPED_DESIGNS}
    path.write_text(json.dumps(table, indent=0) + "\n", encoding="utf-8")


@dataclass(frozen=True)
class Accelerometer:
    """Sample rate [Hz], faithful band [Hz] and internal samples per output sample."""

    sample_rate_hz: float
    bandwidth_hz: float
    oversample: int

    @property
    def internal_dt_s(self) -> float:
        """The internal sample interval h [s]."""
        return 1.0 / (self.oversample * self.sample_rate_hz)

    @cached_property
    def taps(self) -> Array:
        return design(self.sample_rate_hz, self.bandwidth_hz, self.oversample)

    @property
    def numtaps(self) -> int:
        """The filter's length, known before it is designed: Kaiser's estimate for the
        stop-band attenuation and the transition width (what scipy's ``kaiserord`` returns),
        made odd. A run is sized and refused on it before any filter is designed."""
        width = (0.5 * self.sample_rate_hz - self.bandwidth_hz) / (
            0.5 * self.oversample * self.sample_rate_hz)
        n = math.ceil((STOPBAND_DB - 7.95) / 2.285 / (math.pi * width) + 1)
        return n + 1 - n % 2

    @property
    def half(self) -> int:
        """Internal samples the filter (with the box) reaches either side of a sample."""
        return (self.numtaps - 1) // 2 + 1

    @property
    def settle_s(self) -> float:
        """The filter's start-up: output before this time [s] is not yet faithful."""
        return self.half * self.internal_dt_s

    def response(self, f_hz: Array) -> Array:
        """Gain of box average and filter together at frequencies f [Hz] (for a signal that
        is sampled on the internal grid)."""
        fi = self.oversample * self.sample_rate_hz
        n = np.arange(self.taps.size) - (self.taps.size - 1) / 2
        w = 2.0 * np.pi * np.asarray(f_hz, dtype=np.float64)[..., None] / fi
        h = np.abs(np.sum(self.taps * np.cos(w * n), axis=-1))
        return h * np.abs(np.sinc(2.0 * np.asarray(f_hz, dtype=np.float64) / fi))

    def filter(self, x: Array) -> Array:
        """Filter and decimate internal-grid channels x (rows: internal samples from
        -half .. , along axis 0; 2-d: one column a channel) to the output samples: row j of
        the result is at internal sample j*oversample, the convolution with the taps where
        they lie inside x ("valid").

        Computed directly at the output samples only, phase by phase (the polyphase form: tap
        t reads every oversample-th row from t on; compiled,
        :func:`millvib._compiled.fir.polyphase_decimate`), the taps summed in one fixed
        order, so that an output sample's value depends on the rows it is made of and not on
        how much of the run is filtered: a sweep's steady window equals the same samples of
        the whole run bit for bit."""
        from millvib._compiled.fir import polyphase_decimate  # (numba: loaded when a run is)

        taps = np.ascontiguousarray(self.taps[::-1])  # (symmetric: convolution = correlation)
        m, size = self.oversample, taps.size
        n_out = (x.shape[0] - size) // m + 1
        if n_out <= 0:
            return np.empty((0, *x.shape[1:]))
        # phases[r, c, i] = x[i*m + r, c]: each phase of each channel contiguous
        phases = np.zeros((m, x.shape[1], -(-x.shape[0] // m)))
        for r in range(m):
            phase = x[r::m]
            phases[r, :, : phase.shape[0]] = phase.T
        out = np.empty((n_out, x.shape[1]))
        polyphase_decimate(phases, taps, n_out, out)
        return out

    def rows(self, start: int, n_out: int) -> tuple[int, int]:
        """The internal samples (first, last) that output samples start .. start + n_out - 1
        are made of (the state at rest stands for those before t = 0)."""
        first = max(0, start * self.oversample - self.half)
        return first, (start + n_out - 1) * self.oversample + self.half

    def record(self, states: Array, n_out: int, masses: tuple[float, ...],
               structure: tuple[float, ...], force: Array | None = None,
               events_s: Array | None = None, start: int = 0,
               columns: tuple[int, ...] = ALL_STATES) -> tuple[Array, Array]:
        """The output states (n_out, 6) and bearing force (n_out,) of output samples start ..
        start + n_out - 1 from the internal-grid states (rows at t = k*h for the internal
        samples k of :meth:`rows`, from its first on; with ``start`` = 0 and at rest at t = 0,
        k = 0 .. (n_out - 1)*oversample + half at least).

        ``masses`` is m2, ``structure`` (c2, k2, k0) of eq. (25): F_b = m2*a2 + c2*(v2 -
        v1) + k2*(x2 - x1) + k0*x2. Without ``force`` the mean of a2 over [t - h, t + h] is
        (v2(t + h) - v2(t - h))/(2h) everywhere (a fixed step: the samples are the steps'
        ends). With ``force`` (F_b at every internal sample) it is Simpson's rule on a2 of
        eq. (25) at the samples, except where an event of ``events_s`` [s] (a jump or kink of
        the force) lies within h of the sample: there the velocity difference.

        ``columns``: the state columns recorded (the others are NaN in the output); the
        bearing force needs x1, x2, v1 and v2 (:data:`A2_STATES`, all that x2 and a2 need).
        Each channel is filtered on its own, so a column's samples do not depend on which
        others are recorded."""
        first, last = self.rows(start, n_out)
        need = last - first + 1
        if states.shape[0] < need:
            raise ValueError(f"accelerometer: {states.shape[0]} internal samples, "
                             f"{need} needed")
        lead = start * self.oversample - self.half  # the internal sample of row 0 below
        pad = first - lead  # rows before t = 0: the state at rest
        used = sorted(set(columns) | set(A2_STATES))  # the columns read, one copy of them
        col = {c: k for k, c in enumerate(used)}
        s = np.concatenate((np.repeat(states[:1, used], pad, axis=0), states[:need, used]))
        h = self.internal_dt_s
        (m2,), (c2, k2, k0) = masses, structure
        box = (s[:-2] + 4.0 * s[1:-1] + s[2:]) / 6.0  # Simpson: mean over [t - h, t + h]
        i1, i2, j1, j2 = (col[c] for c in A2_STATES)  # x1, x2, v1, v2
        a2 = (s[2:, j2] - s[:-2, j2]) / (2.0 * h)  # exact mean of x2'' over the same
        if force is not None:
            f = np.concatenate((np.repeat(force[:1], pad), force[:need]))
            ap = (f - c2 * (s[:, j2] - s[:, j1]) - k2 * (s[:, i2] - s[:, i1]) - k0 * s[:, i2]) / m2
            smooth = (ap[:-2] + 4.0 * ap[1:-1] + ap[2:]) / 6.0
            near = np.zeros(smooth.size, dtype=bool)
            if events_s is not None and events_s.size:
                pos = np.asarray(events_s, dtype=np.float64) / h - lead - 1  # box row units
                for off in (-1.0, 0.0, 1.0):
                    k = np.round(pos + off).astype(np.int64)
                    k = k[(k >= 0) & (k < near.size)]
                    near[k] = True
                k = np.floor(pos).astype(np.int64)  # (the two samples around an event)
                for off in (0, 1):
                    kk = k + off
                    near[kk[(kk >= 0) & (kk < near.size)]] = True
            a2 = np.where(near, a2, smooth)
        fb = (m2 * a2 + c2 * (box[:, j2] - box[:, j1]) + k2 * (box[:, i2] - box[:, i1])
              + k0 * box[:, i2])
        out = self.filter(np.column_stack((box[:, [col[c] for c in columns]], fb)))[:n_out]
        recorded = np.full((out.shape[0], 6), np.nan)
        recorded[:, list(columns)] = out[:, : len(columns)]
        return recorded, np.ascontiguousarray(out[:, -1])


def record_run(plan: RunPlan, states: Array, c: ModelConstants, force: Array | None = None,
               window: bool = False, columns: tuple[int, ...] = ALL_STATES
               ) -> tuple[Array, Array]:
    """The output (states, bearing force) of a recorded plan from the states of its
    integration (rows at its samples) and, for event-aligned steps, F_b at them; with
    ``window``, of the steady window only, from the rows :meth:`RunPlan.recorded_rows` of the
    integration; ``columns``: the state columns recorded (:meth:`Accelerometer.record`)."""
    sensor, inner = plan.sensor, plan.integration
    if sensor is None or inner is None:
        raise ValueError("record_run: the plan has no accelerometer")
    events = None
    if inner.boundaries is not None and inner.nudge is not None:
        events = inner.boundaries[inner.nudge]
    else:
        force = None  # a fixed step: the steps' own velocity differences
    start, n_out = (plan.n_settle, plan.n_window) if window else (0, plan.n_steps + 1)
    return sensor.record(states, n_out, (c.m2,), (c.c2, c.k2, c.k0), force, events, start,
                         columns)


def band_of(sample_rate_hz: float, bandwidth_hz: float | None) -> float:
    """A recording's faithful band [Hz]: the stated one, else sample_rate_hz/2.56."""
    return sample_rate_hz / BAND_DIVISOR if bandwidth_hz is None else float(bandwidth_hz)


__all__ = [
    "A2_STATES",
    "ALL_STATES",
    "BAND_DIVISOR",
    "DEFAULT_BANDWIDTH_HZ",
    "DEFAULT_SAMPLE_RATE_HZ",
    "MIN_OVERSAMPLE",
    "OVERSAMPLE",
    "PASSBAND_RIPPLE",
    "STOPBAND_DB",
    "Accelerometer",
    "band_of",
    "design",
    "record_run",
]
