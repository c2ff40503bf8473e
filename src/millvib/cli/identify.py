"""``millvib identify``: estimate the fault sizes (or other parameters) of a recording by
fitting the model to it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.analyze import (
    BandOption,
    ColumnOption,
    FsOption,
    PlotOption,
    QuantityOption,
    ScaleOption,
    SignalArgument,
    SpeedOption,
    UnitsOption,
)
from millvib.cli.app import (
    app,
    check_writable,
    deliver,
    one_line_warnings,
    out,
    progress_display,
)
from millvib.cli.commands import JsonOption, load
from millvib.cli.flags import FLAGS
from millvib.errors import MillvibError


def parse_bounds(items: list[str] | None) -> dict[str, tuple[float, float]]:
    """``KEY=LO:HI`` items (repeatable, or comma-separated) -> {KEY: (LO, HI)}."""
    out_: dict[str, tuple[float, float]] = {}
    for text in [p for item in items or [] for p in item.split(",") if p.strip()]:
        key, eq, rng = text.partition("=")
        lo, colon, hi = rng.partition(":")
        try:
            if not eq or not colon:
                raise ValueError
            out_[key.strip()] = (float(lo), float(hi))
        except ValueError:
            raise MillvibError(f"--bounds {text!r}: give KEY=LO:HI, e.g. "
                               f"outer_width_mm=0:6") from None
    return out_


@app.command()
def identify(
    signal: SignalArgument,
    speed: SpeedOption = None,
    column: ColumnOption = None,
    fs: FsOption = None,
    scale: ScaleOption = None,
    units: UnitsOption = None,
    quantity: QuantityOption = None,
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", help="TOML config: mill, bearing, preload, pit aspect.")] = None,
    band: BandOption = None,
    free: Annotated[str | None, typer.Option(
        "--free", help="Free parameters, comma-separated (default outer_width_mm,"
                       "inner_area_mm2; also preload_z0_mm, preload_y0_mm, inner_aspect, "
                       "contact_angle_deg).")] = None,
    bounds: Annotated[list[str] | None, typer.Option(
        "--bounds", metavar="KEY=LO:HI",
        help="Search range of a free parameter (repeatable).")] = None,
    budget: Annotated[int, typer.Option(
        "--budget", help="Most simulations the fit may run.")] = 300,
    max_budget: Annotated[int, typer.Option(
        "--max-budget", help="Largest --budget allowed without a word (its work is "
                             "estimated and printed before the fit starts).")] = 2000,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Address of a dask scheduler to evaluate on.")] = None,
    out_file: Annotated[Path | None, typer.Option(
        "--out", help="Write every candidate and its misfit to NetCDF (.nc) or zarr.")] = None,
    plot: PlotOption = None,
    json: JsonOption = False,
) -> None:
    """Estimate the outer pit width and inner pit area (or other parameters) of a recording."""
    from millvib.diagnosis.settings import AnalysisSettings
    from millvib.diagnosis.signals import read_recording
    from millvib.identify import FitSettings
    from millvib.identify import identify as fit

    inputs = {"the recording": signal, "--config": config}
    check_writable(out_file, "--out", inputs=inputs)
    check_writable(plot, "--plot", figure=True, inputs={**inputs, "--out": out_file})
    if band is not None and band[0] >= band[1]:
        raise MillvibError(f"--band = {band[0]:g} {band[1]:g}: LO must be below HI [Hz]")
    rng = parse_bounds(bounds)
    search = FitSettings(free=free, bounds=rng, budget=budget, max_budget=max_budget)
    settings = AnalysisSettings(band=band)
    rec = read_recording(signal, column=column, fs_hz=fs, scale=scale, units=units,
                         quantity=quantity, names=FLAGS)
    params = None
    if config is not None:
        params, _ = load(config)
    client = None
    if scheduler is not None:
        from millvib.sweep import connect_dask

        client = connect_dask(scheduler)
    try:
        with one_line_warnings(), progress_display() as display:
            result = fit(rec, speed_rpm=speed, fit=search, settings=settings, params=params,
                         quantity=quantity, client=client,
                         progress=display.task("simulations"), names=FLAGS,
                         notify=display.note)
    finally:
        if client is not None:
            client.close()
    deliver(result, out_file, plot, json, _print)


def _print(d: dict[str, Any]) -> None:
    out.print(f"{d['source']}: {d['duration_s']:.4g} s of {d['quantity']} at {d['fs_hz']:g} "
              f"Hz, {d['speed_rpm']:g} r/min; {d['windows']} fit windows of "
              f"{d['window_s']:.3g} s; detected: {', '.join(d['detected']) or 'none'}",
              markup=False)
    t = Table(title=f"Estimate ({d['evaluations']} simulations, misfit {d['misfit']:.3g} "
                    f"over {d['features']} features; range: misfit within the noise)")
    for col in ("parameter", "value", "low", "high", "bounds", "identifiable"):
        t.add_column(col, justify="left" if col == "parameter" else "right")
    for k, e in d["estimate"].items():
        lo, hi = d["bounds"][k]
        t.add_row(k, f"{e['value']:.4g}", f"{e['low']:.4g}", f"{e['high']:.4g}",
                  f"{lo:g}..{hi:g}", "yes" if d["identifiable"][k] else "NO")
    out.print(t)
    for s in d["statements"]:
        out.print(f"note: {s}", markup=False)
