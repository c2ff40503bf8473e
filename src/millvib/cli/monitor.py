"""``millvib monitor``: a history of recordings per machine and position, with baselines,
alarms, trends and a report for the browser (the library is :mod:`millvib.monitor`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.analyze import (
    BandOption,
    ColumnOption,
    FsOption,
    MaxSamplesOption,
    QuantityOption,
    ScaleOption,
    SpeedOption,
    UnitsOption,
)
from millvib.cli.app import app, emit_json, err_console, out, progress_display
from millvib.cli.commands import JsonOption
from millvib.cli.flags import FLAGS
from millvib.errors import MillvibError

monitor_app = typer.Typer(
    help="Condition monitoring: store recordings per machine and position, judge them "
         "against a baseline, show trends and write a report.", no_args_is_help=True)
app.add_typer(monitor_app, name="monitor")

DbOption = Annotated[str | None, typer.Option(
    "--db", help="Database: an SQLite file (default millvib-monitor.db in the working "
                 "folder) or a URL (sqlite:///PATH, postgresql://USER@HOST/DB).")]
#: Simulations of one fit with --size (as 'millvib identify').
DEFAULT_BUDGET = 300
MachineOption = Annotated[str, typer.Option("--machine", help="Machine (e.g. stand F3).")]
PositionOption = Annotated[str, typer.Option(
    "--position", help="Measuring position (e.g. work roll top, drive side).")]


def _engine(db: str | None, create: bool = True) -> Any:
    from millvib.monitor.db import connect

    return connect(db, create=create)


@monitor_app.command()
def ingest(
    recordings: Annotated[list[Path], typer.Argument(
        help="Recordings (the formats of 'millvib analyze') or folders of them.")],
    machine: MachineOption,
    position: PositionOption,
    time: Annotated[str | None, typer.Option(
        "--time", help="Time of the recording, ISO 8601 (no offset: UTC); default: the time "
                       "the file carries, else its modification time.")] = None,
    speed: SpeedOption = None,
    column: ColumnOption = None,
    fs: FsOption = None,
    scale: ScaleOption = None,
    units: UnitsOption = None,
    quantity: QuantityOption = None,
    max_samples: MaxSamplesOption = None,
    band: BandOption = None,
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", help="TOML config: the bearing and mill (default: the paper's).")
    ] = None,
    size: Annotated[bool, typer.Option(
        "--size", help="Also fit the fault sizes ('millvib identify'; slow).")] = False,
    budget: Annotated[int, typer.Option(
        "--budget", help="With --size: most simulations per fit.")] = DEFAULT_BUDGET,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Analyses at once (default: every core).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Address of a dask scheduler to analyse on.")] = None,
    max_recordings: Annotated[int, typer.Option(
        "--max-recordings", help="Refuse to ingest more files than this in one call.")
    ] = 10_000,
    db: DbOption = None,
    json: JsonOption = False,
) -> None:
    """Analyse recordings and store them with their verdicts for one machine position."""
    from millvib.diagnosis.signals import ALL_SUFFIXES
    from millvib.monitor import ingest as ing
    from millvib.monitor import records as rec

    machine = rec.check_name(machine, "--machine")
    position = rec.check_name(position, "--position")
    if max_recordings < 1:
        raise MillvibError(f"--max-recordings = {max_recordings}: allowed a whole number >= 1")
    if workers is not None and workers < 1:
        raise MillvibError(f"--workers = {workers}: allowed a whole number >= 1")
    if band is not None and band[0] >= band[1]:
        raise MillvibError(f"--band = {band[0]:g} {band[1]:g}: LO must be below HI [Hz]")
    if size:
        from millvib.identify.settings import MAX_BUDGET, MIN_BUDGET

        if not MIN_BUDGET <= budget <= MAX_BUDGET:
            raise MillvibError(f"--budget = {budget}: allowed an integer "
                               f"{MIN_BUDGET}..{MAX_BUDGET} (simulations)")
    elif budget != DEFAULT_BUDGET:
        raise MillvibError(f"--budget = {budget}: allowed only with --size")
    suffixes = (*ALL_SUFFIXES, ".mat")
    paths = ing.expand(recordings, suffixes, max_recordings)
    when = rec.parse_time(time) if time is not None else None
    if when is not None and len(paths) > 1:
        raise MillvibError(f"--time = {time!r}: allowed only with one recording "
                           f"({len(paths)} given)")
    bearing = mill = None
    if config is not None:
        import dataclasses

        from millvib.cli.commands import load

        params, _ = load(config)
        bearing, mill = dataclasses.asdict(params.bearing), dataclasses.asdict(params.mill)
    options = rec.Options(speed_rpm=speed, column=column, fs_hz=fs, scale=scale, units=units,
                          max_samples=max_samples,
                          quantity=quantity, band=band, bearing=bearing, mill=mill, size=size,
                          size_budget=budget, time=when,
                          names=FLAGS)
    engine = _engine(db)
    client = None
    if scheduler is not None:
        from millvib.sweep import connect_dask

        client = connect_dask(scheduler)
    results: list[Any] = []
    try:
        with progress_display() as shown:
            update = shown.task("analysing")

            def done(item: Any) -> None:
                results.append(item)
                if isinstance(item, ing.Refused):
                    shown.note(f"error: {item.error}", level=-1)
                elif item.duplicate:
                    shown.note(f"{item.path}: already stored (SHA-256 {item.sha256[:12]}..., "
                               f"{item.machine}/{item.position}, {item.time.isoformat()}); "
                               "nothing stored")
                else:
                    shown.note(f"{item.path}: stored for {machine}/{position} at "
                               f"{item.time.isoformat()}; state {item.state}", level=1)

            ing.ingest_files(engine, paths, machine, position, options,
                             workers=workers or os.cpu_count() or 1, client=client,
                             progress=update if len(paths) > 1 else None, on_done=done)
    finally:
        if client is not None:
            client.close()
        engine.dispose()
    stored = [r for r in results if isinstance(r, ing.Stored) and not r.duplicate]
    dups = [r for r in results if isinstance(r, ing.Stored) and r.duplicate]
    refused = [r for r in results if isinstance(r, ing.Refused)]
    if json:
        emit_json({
            "stored": [{"path": r.path, "sha256": r.sha256, "machine": r.machine,
                        "position": r.position, "time": r.time.isoformat(),
                        "state": r.state} for r in stored],
            "duplicates": [{"path": r.path, "sha256": r.sha256, "machine": r.machine,
                            "position": r.position, "time": r.time.isoformat()} for r in dups],
            "refused": [{"path": r.path, "error": r.error} for r in refused]})
    else:
        state = stored[-1].state if stored else None
        out.print(f"{machine}/{position}: {len(stored)} stored, {len(dups)} already stored, "
                  f"{len(refused)} refused" + (f"; state {state}" if state else ""),
                  markup=False)
    if refused:
        raise typer.Exit(2)


@monitor_app.command()
def status(
    machine: Annotated[str | None, typer.Option("--machine", help="Only this machine.")
                       ] = None,
    db: DbOption = None,
    json: JsonOption = False,
) -> None:
    """State of every position: recordings, state and since when, grades, features."""
    from millvib.monitor.queries import status as read

    engine = _engine(db, create=False)
    try:
        d = read(engine, machine)
    finally:
        engine.dispose()
    if json:
        # One line through the C encoder: indenting 1000 positions' JSON in pure Python
        # would take longer than reading them (every value stored is finite or null).
        import json as json_module
        import sys

        sys.stdout.write(json_module.dumps(d, allow_nan=False) + "\n")
        return
    if not d["positions"]:
        out.print("no positions stored" + (f" for machine {machine!r}" if machine else ""),
                  markup=False)
        return
    for p in d["positions"]:
        comps = "; ".join(f"{c} {v['grade']} since {v['since']}"
                          for c, v in p["components"].items()
                          if v["grade"] not in (None, "not found")
                          ) or "no component probable or clear"
        over = ", ".join(f"{k} {v['value']:.4g} over its {v['state']} limit" for k, v in
                         p["features"].items() if v.get("state") in ("watch", "alarm"))
        limits = "limits set" if any(v.get("watch") is not None
                                     for v in p["features"].values()) else "no baseline yet"
        latest = p["latest"]
        pending = (f"; latest recording ({latest['time']}) {latest['verdict']}, waiting for "
                   "the next to agree" if latest["verdict"] not in (None, p["state"]) else "")
        out.print(f"{p['machine']}/{p['position']}: {p['state']} since {p['since']} "
                  f"({p['recordings']} recordings; {limits}); {comps}"
                  + (f"; {over}" if over else "") + pending, markup=False)


@monitor_app.command()
def trend(
    machine: MachineOption,
    position: PositionOption,
    feature: Annotated[str | None, typer.Option(
        "--feature", help="Only this series (rms, peak, crest, kurtosis, velocity_rms_mm_s, "
                          "speed_rpm, speed_rpm_estimated, size).")] = None,
    db: DbOption = None,
    json: JsonOption = False,
) -> None:
    """Time series of a position's features, verdicts and size estimates, with the limits."""
    from millvib.monitor.queries import trend as read

    engine = _engine(db, create=False)
    try:
        d = read(engine, machine, position, feature)
    finally:
        engine.dispose()
    if json:
        emit_json(d)
        return
    names = [n for n in d["features"] if n != "size"]
    t = Table(title=f"{machine}/{position}: {len(d['recordings'])} recordings")
    for col in ("time", *names, "verdict", "baseline"):
        t.add_column(col)
    for r in d["recordings"]:
        t.add_row(r["time"], *[("-" if r[n] is None else f"{r[n]:.4g}") for n in names],
                  str(r["verdict"]), "yes" if r["baseline"] else "")
    out.print(t)
    for name, lim in d["limits"].items():
        out.print(f"{name}: watch above {lim['watch']:.4g}, alarm above {lim['alarm']:.4g}",
                  markup=False)
    for e in d["events"]:
        change = f"{e['old']} -> {e['new']}" if e["old"] is not None else \
            f"{e['new']} (first recording)"
        out.print(f"{e['time']}: {e['subject']} {change}: {e['reason']}", markup=False)


@monitor_app.command()
def baseline(
    machine: MachineOption,
    position: PositionOption,
    start: Annotated[str | None, typer.Option(
        "--from", help="First time of the normal period, ISO 8601.")] = None,
    end: Annotated[str | None, typer.Option(
        "--to", help="Last time of the normal period, ISO 8601.")] = None,
    db: DbOption = None,
    json: JsonOption = False,
) -> None:
    """Mark the recordings of --from..--to as normal (neither: the first 5 recordings)."""
    from millvib.monitor.alarms import DEFAULT_BASELINE
    from millvib.monitor.queries import set_baseline
    from millvib.monitor.records import parse_time

    lo = None if start is None else parse_time(start, "--from")
    hi = None if end is None else parse_time(end, "--to")
    engine = _engine(db, create=False)
    try:
        d = set_baseline(engine, machine, position, lo, hi)
    finally:
        engine.dispose()
    if json:
        emit_json(d)
        return
    n = d["recordings"]
    what = (f"{n} recording{'' if n == 1 else 's'}" if lo is not None else
            f"the first {DEFAULT_BASELINE} recordings (the default"
            f"{')' if n else '), once they are stored'}")
    out.print(f"{machine}/{position}: baseline of {what}; state {d['state']}", markup=False)
    for name, lim in (d["limits"] or {}).items():
        out.print(f"{name}: watch above {lim['watch']:.4g}, alarm above {lim['alarm']:.4g}",
                  markup=False)


@monitor_app.command()
def report(
    out_file: Annotated[Path, typer.Option("--out", help="The page to write (.html).")],
    machine: Annotated[str | None, typer.Option("--machine", help="Only this machine.")
                       ] = None,
    db: DbOption = None,
    json: JsonOption = False,
) -> None:
    """One self-contained HTML page: states, trend charts with limits and events, and the
    latest envelope spectrum of every position (interactive, works offline)."""
    from millvib.monitor.report import write_report

    if out_file.suffix.lower() not in (".html", ".htm"):
        raise MillvibError(f"--out = {str(out_file)!r}: allowed a .html file")
    if not out_file.parent.resolve().is_dir():
        raise MillvibError(f"--out = {str(out_file)!r}: folder {out_file.parent} does not "
                           "exist")
    engine = _engine(db, create=False)
    try:
        d = write_report(engine, out_file, machine)
    finally:
        engine.dispose()
    if json:
        emit_json(d)
        return
    n_pos, n_charts = d["positions"], d["charts"]
    out.print(f"wrote {out_file} ({n_pos} position{'' if n_pos == 1 else 's'}, "
              f"{n_charts} chart{'' if n_charts == 1 else 's'})", markup=False)


@monitor_app.command()
def migrate(db: DbOption = None, json: JsonOption = False) -> None:
    """Bring a database made by an older millvib to this version's schema."""
    from millvib.monitor.db import migrate as run

    before, after = run(db)
    if json:
        emit_json({"from_version": before, "to_version": after})
        return
    err_console.print(f"schema version {before} -> {after}", markup=False)
