"""``millvib waterfall``, ``millvib indicators`` and ``millvib design``: the paper's sweeps.

Each command validates everything (flags, ranges, every point, the output paths, the
cluster) before it computes, runs the sweep with a progress bar on stderr, keeps finished runs
in ``<out>.parts`` so the same command resumes after an interruption, writes the result
atomically and prints a short summary (or, with ``--json``, a JSON summary of what was
written). The steps they share live in :mod:`millvib.cli.sweep_steps`; the text of their
grids is parsed by :mod:`millvib.cli.ranges`.
"""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any

import typer
from rich.table import Table
from rich.text import Text

from millvib.cli.app import app, out, replace
from millvib.cli.commands import ConfigOption, load, with_speed
from millvib.cli.ranges import flag_names, parse_range, parse_severities
from millvib.cli.sweep_steps import (
    BackendOption,
    ChunkOption,
    DaskTimeoutOption,
    DurationOption,
    JsonOption,
    Limits,
    MaxFrequencyOption,
    MaxMemoryOption,
    MaxPointsOption,
    MaxStepsOption,
    OutOption,
    PlotOption,
    SchedulerFileOption,
    SchedulerOption,
    SettleOption,
    WorkersOption,
    build_spec,
    execute,
    report_written,
    save_plot,
    single_fault,
    where,
)

# --------------------------------------------------------------------------- commands


@app.command()
def waterfall(
    out_file: OutOption,
    severity: Annotated[str | None, typer.Option(
        "--severity", help="Fault: de1..de6 (Figs. 14-19), in1..in6 (Figs. 8-13), healthy, "
        "or sizes OUTER/A/B [mm] (default: the config's, else de1).")] = None,
    speeds: Annotated[str, typer.Option(
        "--speeds", help="Roll speeds [r/min] as START:STOP:STEP (stop included).")
    ] = "100:2300:10",
    plot: PlotOption = None,
    config: ConfigOption = None,
    backend: BackendOption = None,
    max_frequency: MaxFrequencyOption = 1000.0,
    scheduler: SchedulerOption = None,
    scheduler_file: SchedulerFileOption = None,
    duration: DurationOption = None,
    settle: SettleOption = None,
    workers: WorkersOption = None,
    chunk_size: ChunkOption = None,
    json: JsonOption = False,
    max_points: MaxPointsOption = 100_000,
    max_steps: MaxStepsOption = 2e10,
    max_memory: MaxMemoryOption = 8.0,
    dask_timeout: DaskTimeoutOption = 120.0,
) -> None:
    """Spectra of the work roll displacement against roll speed, as in figures 8 to 19."""
    from millvib.sweep import Axis, largest_near, reference_lines

    limits = Limits(max_points, max_steps, max_memory, dask_timeout)
    params, settings = load(config)
    params = replace(params, {}, fault=single_fault(severity, params.fault))
    with flag_names():
        axis = Axis("speed_rpm", parse_range(speeds, "--speeds", example="100:2300:10"))
        spec = build_spec(params, settings, [axis], max_frequency, "waterfall",
                          backend, duration, settle)
    ds, elapsed = execute(spec, out_file, plot, scheduler, scheduler_file, workers, chunk_size,
                          limits)
    lines = reference_lines(params)
    if plot is not None:
        from millvib.sweep import SweepResult

        save_plot(SweepResult(ds).plot(), plot)
    report_written(ds, out_file, plot, elapsed, json)
    if json:
        return
    t = Table(title=f"Largest amplitudes, fault {params.fault.label or 'custom'}")
    for col in ("near", "amplitude [m]", "speed [r/min]", "frequency [Hz]"):
        t.add_column(Text(col), justify="right" if col != "near" else "left")
    for i, fn in enumerate(lines["natural_frequencies_hz"][:2], start=1):
        hit = largest_near(ds, fn)
        if hit is None:
            t.add_row(f"f{i} = {fn:.1f} Hz", "beyond --max-frequency", "", "")
        else:
            t.add_row(f"f{i} = {fn:.1f} Hz", f"{hit['amplitude_m']:.3e}",
                      f"{hit['speed_rpm']:g}", f"{hit['frequency_hz']:.1f}")
    overall = _above_zero_hz(ds)
    k = _unravel(overall)
    t.add_row("anywhere (> 0 Hz)", f"{float(overall[k]):.3e}",
              f"{float(ds['speed_rpm'].values[k[0]]):g}",
              f"{float(ds['frequency'].values[k[1]]):.1f}")
    out.print(t)


def _above_zero_hz(ds: Any) -> Any:
    """The amplitudes with the 0 Hz bin as NaN, in numpy (arithmetic on the Dataset would
    import dask.array, 0.2 s, when dask is installed)."""
    import numpy as np

    return np.where(ds["frequency"].values > 0, ds["amplitude"].values, np.nan)


def _unravel(values: Any) -> tuple[int, ...]:
    import numpy as np

    return tuple(int(v) for v in np.unravel_index(int(np.nanargmax(values)), values.shape))


@app.command()
def indicators(
    out_file: OutOption,
    speed: Annotated[float | None, typer.Option(
        "--speed", help="Roll speed [r/min] (default: the config's, else 100).")] = None,
    severities: Annotated[str, typer.Option(
        "--severities", help="Faults: a range such as de1:de6 or in1:in6, presets, or sizes "
        "OUTER/A/B [mm], comma-separated.")] = "de1:de6",
    plot: PlotOption = None,
    config: ConfigOption = None,
    backend: BackendOption = None,
    max_frequency: MaxFrequencyOption = 1000.0,
    scheduler: SchedulerOption = None,
    scheduler_file: SchedulerFileOption = None,
    duration: DurationOption = None,
    settle: SettleOption = None,
    workers: WorkersOption = None,
    chunk_size: ChunkOption = None,
    json: JsonOption = False,
    max_points: MaxPointsOption = 100_000,
    max_steps: MaxStepsOption = 2e10,
    max_memory: MaxMemoryOption = 8.0,
    dask_timeout: DaskTimeoutOption = 120.0,
) -> None:
    """Peak, RMS, crest factor and kurtosis of the work roll acceleration against fault
    severity, as in figure 20."""
    from millvib.sweep import Axis

    limits = Limits(max_points, max_steps, max_memory, dask_timeout)
    params, settings = load(config)
    params = with_speed(params, speed)
    with flag_names():
        axis = Axis("severity", parse_severities(severities, "--severities"))
        spec = build_spec(params, settings, [axis], max_frequency, "indicators",
                          backend, duration, settle)
        if duration is None and settings.duration_s is None:
            # the steady window of 'millvib simulate' at this speed (at least 1 s and two
            # revolutions), so that both give one point the same indicators
            window = max(settings.min_window_s, settings.min_window_revolutions * 60.0
                         / params.operation.speed_rpm)
            spec = dataclasses.replace(spec, settings=dataclasses.replace(
                spec.settings, duration_s=(spec.settings.settle_s or 0.0) + window))
    ds, elapsed = execute(spec, out_file, plot, scheduler, scheduler_file, workers, chunk_size,
                          limits)
    if plot is not None:
        from millvib.sweep import SweepResult

        save_plot(SweepResult(ds).plot(), plot)
    report_written(ds, out_file, plot, elapsed, json)
    if json:
        return
    t = Table(title=f"Work roll acceleration at {params.operation.speed_rpm:g} r/min "
                    "(steady window)")
    for col in ("severity", "peak [m/s^2]", "RMS [m/s^2]", "crest", "kurtosis", "x2 p2p [m]"):
        t.add_column(Text(col), justify="right" if col != "severity" else "left")
    for i, label in enumerate(ds["severity"].values):
        row = [float(ds[v].values[i]) for v in ("a2_peak", "a2_rms", "a2_crest",
                                                  "a2_kurtosis", "x2_p2p")]
        t.add_row(Text(str(label)), f"{row[0]:.4g}", f"{row[1]:.4g}", f"{row[2]:.4g}",
                  f"{row[3]:.4g}", f"{row[4]:.3e}")
    out.print(t)


@app.command()
def design(
    out_file: OutOption,
    rollers: Annotated[str, typer.Option(
        "--rollers", help="Roller counts Z as START:STOP[:STEP] (integers).")] = "34:46",
    angles: Annotated[str, typer.Option(
        "--angles", help="Contact angles [deg] as START:STOP:STEP.")] = "10:14:0.5",
    speed: Annotated[float | None, typer.Option(
        "--speed", help="Roll speed [r/min] (default: the config's, else 100).")] = None,
    severity: Annotated[str | None, typer.Option(
        "--severity", help="Fault: a preset or sizes OUTER/A/B [mm] (default: the config's, "
        "else de1).")] = None,
    plot: PlotOption = None,
    config: ConfigOption = None,
    backend: BackendOption = None,
    max_frequency: MaxFrequencyOption = 1000.0,
    scheduler: SchedulerOption = None,
    scheduler_file: SchedulerFileOption = None,
    duration: DurationOption = None,
    settle: SettleOption = None,
    workers: WorkersOption = None,
    chunk_size: ChunkOption = None,
    json: JsonOption = False,
    max_points: MaxPointsOption = 100_000,
    max_steps: MaxStepsOption = 2e10,
    max_memory: MaxMemoryOption = 8.0,
    dask_timeout: DaskTimeoutOption = 120.0,
) -> None:
    """Work roll displacement fluctuation (peak-to-peak) over roller count and contact angle,
    as in figure 21."""
    import numpy as np

    from millvib.sweep import Axis

    limits = Limits(max_points, max_steps, max_memory, dask_timeout)
    params, settings = load(config)
    params = with_speed(params, speed)
    params = replace(params, {}, fault=single_fault(severity, params.fault))
    with flag_names():
        axes = [Axis("rollers", parse_range(rollers, "--rollers", integer=True,
                                            example="34:46")),
                Axis("contact_angle_deg", parse_range(angles, "--angles",
                                                      example="10:14:0.5"))]
        spec = build_spec(params, settings, axes, max_frequency, "design",
                          backend, duration, settle)
    ds, elapsed = execute(spec, out_file, plot, scheduler, scheduler_file, workers, chunk_size,
                          limits)
    if plot is not None:
        from millvib.sweep import SweepResult

        save_plot(SweepResult(ds).plot(), plot)
    report_written(ds, out_file, plot, elapsed, json)
    if json:
        return
    p2p = ds["x2_p2p"].values
    lo = np.unravel_index(int(np.nanargmin(p2p)), p2p.shape)
    hi = np.unravel_index(int(np.nanargmax(p2p)), p2p.shape)
    out.print(f"x2 peak-to-peak: min {float(p2p[lo]):.3e} m at "
              f"{where(ds, 'x2_p2p', tuple(int(v) for v in lo))}; max {float(p2p[hi]):.3e} m "
              f"at {where(ds, 'x2_p2p', tuple(int(v) for v in hi))}", markup=False)
