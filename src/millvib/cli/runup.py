"""``millvib runup``: a variable-speed run (run-up or coast-down), its file and figures."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.app import (
    app,
    check_writable,
    emit_json,
    one_line_warnings,
    out,
    progress_display,
    replace,
)
from millvib.cli.commands import ConfigOption, JsonOption, fault_from_flags, load
from millvib.errors import MillvibError


def _profile(from_rpm: float | None, to_rpm: float | None, ramp_s: float | None,
             hold_before: float, hold_after: float, table: Path | None) -> Any:
    from millvib.runup import SpeedProfile

    ramp_flags = {"--from-rpm": from_rpm, "--to-rpm": to_rpm, "--ramp-s": ramp_s}
    if table is not None:
        given = [k for k, v in ramp_flags.items() if v is not None]
        if given:
            raise MillvibError(f"--speed-table = {str(table)!r}: give either a speed table or "
                               f"{', '.join(ramp_flags)}, not both ({given[0]} given too)")
        return SpeedProfile.from_csv(table)
    missing = [k for k, v in ramp_flags.items() if v is None]
    if missing:
        raise MillvibError(f"{missing[0]}: required for a ramp (or give --speed-table FILE)")
    for flag, value, positive in (("--from-rpm", from_rpm, True), ("--to-rpm", to_rpm, True),
                                  ("--ramp-s", ramp_s, True), ("--hold-before", hold_before,
                                                               False),
                                  ("--hold-after", hold_after, False)):
        v = float(value)  # type: ignore[arg-type]
        if not math.isfinite(v) or (v <= 0.0 if positive else v < 0.0):
            allowed = "a positive" if positive else "a zero or positive"
            raise MillvibError(f"{flag} = {v:g}: allowed: {allowed} finite number")
    return SpeedProfile.ramp(float(from_rpm), float(to_rpm), float(ramp_s),  # type: ignore[arg-type]
                             hold_before, hold_after)


@app.command()
def runup(
    from_rpm: Annotated[float | None, typer.Option(
        "--from-rpm", help="Roll speed at the start of the ramp [r/min].")] = None,
    to_rpm: Annotated[float | None, typer.Option(
        "--to-rpm", help="Roll speed at the end of the ramp [r/min].")] = None,
    ramp_s: Annotated[float | None, typer.Option(
        "--ramp-s", help="Duration of the ramp [s].")] = None,
    hold_before: Annotated[float, typer.Option(
        "--hold-before", help="Time at the first speed before the ramp [s].")] = 0.3,
    hold_after: Annotated[float, typer.Option(
        "--hold-after", help="Time at the last speed after the ramp [s].")] = 0.0,
    speed_table: Annotated[Path | None, typer.Option(
        "--speed-table", help="CSV with columns time_s,speed_rpm (or time_ms; speed_hz) "
                         "instead of a ramp.")] = None,
    severity: Annotated[str | None, typer.Option(
        "--severity", help="Fault preset: de1..de6, in1..in6 or healthy.")] = None,
    outer_width: Annotated[float | None, typer.Option(
        "--outer-width", help="Outer pit width [mm] (overrides the preset).")] = None,
    inner_axes: Annotated[tuple[float, float] | None, typer.Option(
        "--inner-axes", help="Inner pit semi-axes A (axial) B (circumferential) [mm].")] = None,
    config: ConfigOption = None,
    dt: Annotated[float | None, typer.Option(
        "--dt", help="Time step [s] (default: resolution rule at the top speed).")] = None,
    backend: Annotated[str | None, typer.Option(
        "--backend", help="reference or fast.")] = None,
    out_file: Annotated[Path | None, typer.Option(
        "--out", help="Write the run-up to NetCDF (.nc) or zarr (.zarr).")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Write the run-up figures (.png, .pdf, .svg).")] = None,
    json: JsonOption = False,
) -> None:
    """Simulate a run-up or coast-down from rest and report where the bearing lines peak."""
    from millvib.simulate import check_runup, simulate

    profile = _profile(from_rpm, to_rpm, ramp_s, hold_before, hold_after, speed_table)
    params, settings = load(config)
    fault = fault_from_flags(params.fault, severity, outer_width, inner_axes)
    params = replace(params, {}, fault=fault)
    settings = replace(settings, {"dt_s": "--dt", "backend": "--backend"}, dt_s=dt,
                       backend=backend)
    inputs = {"--speed-table": speed_table, "--config": config}
    check_writable(out_file, "--out", inputs=inputs)
    check_writable(plot, "--plot", figure=True, inputs={**inputs, "--out": out_file})
    ramp = ("--ramp-s, --hold-before or --hold-after" if speed_table is None
            else "the times of --speed-table (in s; a table in ms names its column time_ms)")
    check_runup(params, profile, settings,
                advice=f"give a shorter run-up ({ramp}), a lower top speed or a larger --dt, "
                "or raise, in the [run] section of a --config file,")
    with one_line_warnings():
        with progress_display() as display:
            result = simulate(params, settings, display.task("simulating"), speed=profile)
        summary = result.summary()
        if out_file is not None or plot is not None:
            ds = result.to_xarray()
            if out_file is not None:
                from millvib.io import write_dataset

                write_dataset(ds, out_file)
            if plot is not None:
                from millvib.io import save_figure
                from millvib.plotting.dataset import figure_of_dataset

                save_figure(figure_of_dataset(ds), plot)
    if json:
        emit_json(summary)
        return
    out.print(f"run-up {summary['profile']}, fault {summary['severity']}, dt = "
              f"{summary['dt_s']:.3g} s ({result.plan.rule} at the top speed), "
              f"{summary['n_steps']} steps, {summary['backend']} backend, "
              f"{summary['elapsed_s']:.2f} s wall", markup=False)
    t = Table(title="Largest tracked line amplitudes (x2)")
    for col in ("line", "amplitude [m]", "speed [r/min]", "time [s]"):
        t.add_column(col, justify="right")
    for line in ("BPFO", "BPFI"):
        peak = summary[f"{line.lower()}_peak"]
        t.add_row(line, f"{peak['amplitude_m']:.3e}", f"{peak['speed_rpm']:.1f}",
                  f"{peak['time_s']:.3f}")
    out.print(t)
    for path in (out_file, plot):
        if path is not None:
            out.print(f"wrote {path}", markup=False)
