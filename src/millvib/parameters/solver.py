"""How to integrate and what to analyse (:class:`SolverSettings`)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator
from pydantic.dataclasses import dataclass

from millvib.limits import (
    DEFAULT_MAX_MEMORY_MB,
    DEFAULT_MAX_STEPS,
    MAX_MEMORY_MB_CEILING,
    MAX_STEPS_CEILING,
)
from millvib.parameters.declared import (
    register,
)
from millvib.parameters.fields import (
    _CONFIG,
    BAND_MARGIN,
    Backend,
    Bandwidth,
    Duration,
    SampleRate,
    Settle,
    Step,
    _declare,
)


@dataclass(frozen=True, config=_CONFIG)
class SolverSettings:
    """How to integrate and what to analyse.

    ``dt_s`` None picks the step from the resolution rule (see
    :func:`millvib.simulate.plan_run`): each fault passage spans ``steps_per_event`` steps and
    the highest natural period ``steps_per_period`` steps and 2*``steps_per_period`` output
    samples (a fixed step: twice as many of each). ``duration_s`` is the total
    simulated time from rest, ``settle_s`` the initial part discarded before any spectrum or
    statistic. None picks ``settle_s`` from the operating point (see
    :func:`millvib.simulate.settling_time`: 0.3 s unless a static load must decay) and a steady
    window of at least ``min_window_s`` seconds and ``min_window_revolutions`` roll
    revolutions. ``max_steps`` and ``max_memory_mb`` [MiB] bound one run's work and the memory
    of its stored time series (:mod:`millvib.limits`); a run beyond them is refused before it
    starts.
    """

    dt_s: Annotated[Step | None, _declare(
        "time step [s]; leave out for the resolution rule", "s")] = None
    duration_s: Annotated[Duration | None, _declare(
        "total simulated time from rest [s]; leave out for settle + window", "s")] = None
    settle_s: Annotated[Settle | None, _declare(
        "initial time discarded before analysis [s]; leave out for the operating-point rule "
        "(0.3 s without a static load)", "s")] = None
    steps_per_event: Annotated[int, Field(ge=1, le=10_000), _declare(
        "resolution rule: at least N steps per fault passage (a fixed step: 2N)", "1")] = 10
    steps_per_period: Annotated[int, Field(ge=4, le=100_000), _declare(
        "resolution rule: at least N steps per highest natural period (a fixed step: 2N "
        "steps)", "1")] = 20
    min_window_s: Annotated[Duration, _declare(
        "shortest steady window when duration_s is not given [s]", "s")] = 1.0
    min_window_revolutions: Annotated[float, Field(ge=0.0, le=1e6, allow_inf_nan=False),
                                      _declare("... and at least this many roll revolutions",
                                               "1")] = 2.0
    backend: Annotated[Backend, _declare(
        "\"reference\" (readable numpy) or \"fast\" (compiled)", "")] = "fast"
    max_steps: Annotated[int, Field(ge=1, le=MAX_STEPS_CEILING), _declare(
        "refuse a run of more RK4 steps than this (work limit)", "1")] = DEFAULT_MAX_STEPS
    max_memory_mb: Annotated[float, Field(gt=0, le=MAX_MEMORY_MB_CEILING, allow_inf_nan=False),
                             _declare("refuse a run whose stored time series needs more [MiB]",
                                      "MiB")] = DEFAULT_MAX_MEMORY_MB
    sample_rate_hz: Annotated[SampleRate, _declare(
        "simulated accelerometer: output samples a second [Hz]", "Hz")] = 51200.0
    bandwidth_hz: Annotated[Bandwidth, _declare(
        "simulated accelerometer: band in which the output is faithful (anti-alias filtered) "
        "[Hz], < sample_rate_hz/2", "Hz")] = 20000.0

    @model_validator(mode="after")
    def _check_times(self) -> SolverSettings:
        if self.bandwidth_hz >= 0.5 * self.sample_rate_hz * (1 - BAND_MARGIN):
            raise ValueError(
                f"bandwidth_hz = {self.bandwidth_hz:g}: must be below sample_rate_hz/2 "
                f"= {0.5 * self.sample_rate_hz:g} by at least {100 * BAND_MARGIN:g} % "
                f"(allowed: 10 .. {0.5 * self.sample_rate_hz * (1 - BAND_MARGIN):g}; "
                f"usual: sample_rate_hz/2.56 = {self.sample_rate_hz / 2.56:g})"
            )
        if (
            self.duration_s is not None
            and self.settle_s is not None
            and self.settle_s >= self.duration_s
        ):
            raise ValueError(
                f"settle_s = {self.settle_s:g} must be shorter than duration_s = "
                f"{self.duration_s:g} (duration is the total simulated time)"
            )
        return self


register("settings", SolverSettings)


__all__ = ["SolverSettings"]
