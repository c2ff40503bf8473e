"""Steps shared by the sweep commands: their options, work limits, settings, output checks,
execution with a progress bar, and what they print.

The commands themselves (:mod:`millvib.cli.sweeps`) parse their grid, build a spec and call
:func:`execute`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from millvib.cli.app import (
    check_writable,
    emit_json,
    err_console,
    one_line_warnings,
    out,
    progress_display,
    replace,
)
from millvib.cli.ranges import flag_names, parse_severities
from millvib.errors import MillvibError
from millvib.parameters import CompoundFault, Parameters, SolverSettings

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

    from millvib.sweep import Axis, SweepDivergedError, SweepProgress, SweepSpec


OutOption = Annotated[Path, typer.Option(
    "--out", help="Result file: NetCDF (.nc) or zarr (.zarr). Finished runs are kept in "
    "<out>.parts until it is written; the same command resumes from them.")]
PlotOption = Annotated[Path | None, typer.Option(
    "--plot", help="Also write the figure (.png, .pdf, .svg).")]
BackendOption = Annotated[str | None, typer.Option(
    "--backend", help="fast or reference (default: the config's, else fast).")]
MaxFrequencyOption = Annotated[float, typer.Option(
    "--max-frequency", help="Upper end of the stored spectra [Hz].")]
SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", help="Run on an existing dask.distributed cluster at this address "
    "(e.g. tcp://10.0.0.5:8786).")]
SchedulerFileOption = Annotated[Path | None, typer.Option(
    "--scheduler-file", help="Run on the dask.distributed cluster described by this file "
    "(dask scheduler --scheduler-file FILE).")]
DurationOption = Annotated[float | None, typer.Option(
    "--duration", help="Total simulated time of every run from rest [s] (default: settle "
    "+ 1.0 s, which gives 1 Hz bins).")]
SettleOption = Annotated[float | None, typer.Option(
    "--settle", help="Settling time discarded before analysis [s] (default: 0.3, or the "
    "longest settling time over the grid where a horizontal preload y0 loads the mill).")]
WorkersOption = Annotated[int | None, typer.Option(
    "--workers", help="Local worker processes for the reference backend (default: all "
    "cores).")]
ChunkOption = Annotated[int | None, typer.Option(
    "--chunk-size", help="Runs per task for the reference backend's worker processes and "
    "for dask (default: 1 for the reference backend, 8 on dask); a local fast sweep runs "
    "all its points as one batch.")]
JsonOption = Annotated[bool, typer.Option(
    "--json", help="Print a JSON summary of what was written (path, dims, sizes, and each "
    "point's results) instead of the tables.")]
MaxPointsOption = Annotated[int, typer.Option(
    "--max-points", help="Refuse a sweep of more points than this.")]
MaxStepsOption = Annotated[float, typer.Option(
    "--max-steps", help="Refuse a sweep of more integration steps (all points) than this.")
    ]
MaxMemoryOption = Annotated[float, typer.Option(
    "--max-memory", help="Refuse a sweep whose estimated memory exceeds this [GiB].")]
DaskTimeoutOption = Annotated[float, typer.Option(
    "--dask-timeout", help="Give up a dask sweep after this long without any connected "
    "worker [s]; finished runs are kept.")]


class Limits:
    """The work bounds and the dask timeout of one sweep command."""

    def __init__(self, max_points: int, max_steps: float, max_memory_gib: float,
                 dask_timeout_s: float) -> None:
        for flag, value in (("--max-points", max_points), ("--max-steps", max_steps),
                            ("--max-memory", max_memory_gib),
                            ("--dask-timeout", dask_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise MillvibError(f"{flag} = {value:g}: must be a positive finite number")
        self.max_points, self.max_steps = max_points, max_steps
        self.max_memory_bytes = max_memory_gib * 2**30
        self.dask_timeout_s = dask_timeout_s


# --------------------------------------------------------------------------- shared steps


def sweep_solver_settings(settings: SolverSettings, backend: str | None, duration: float | None,
              settle: float | None, grid_settle: float | None = None) -> SolverSettings:
    """Settings with the backend and one fixed duration/settle for every point: the flags,
    else the config's, else ``grid_settle`` (the grid's longest settling time) and the
    library's defaults (:func:`millvib.sweep.sweep_settings`)."""
    from millvib.sweep import sweep_settings

    settings = replace(settings, {"backend": "--backend"}, backend=backend)
    grid = settle is None and settings.settle_s is None and grid_settle is not None
    if grid:
        settings = dataclasses.replace(settings, settle_s=grid_settle)
    for flag, value in (("--duration", duration), ("--settle", settle)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise MillvibError(f"{flag} = {value:g}: must be a finite time >= 0 in seconds")
    typed = {key: flag for key, flag, value in (("duration_s", "--duration", duration),
                                                 ("settle_s", "--settle", settle))
             if value is not None}
    try:
        fixed = sweep_settings(settings, duration, settle)
    except MillvibError as exc:
        message = str(exc)
        if grid:  # a settling time nobody typed: say where it comes from
            message = message.replace(
                f"settle_s = {grid_settle:g}",
                f"the settling time {grid_settle:g} s (the longest over the grid, where a "
                "horizontal preload loads the mill; --settle sets another)")
        for key, flag in typed.items():
            message = message.replace(key, flag)
        raise MillvibError(message) from None
    settings = fixed
    if settings.backend == "fast":
        try:
            from millvib.integrate import kernels  # noqa: F401
        except ImportError as exc:
            raise MillvibError(f"--backend = 'fast': the compiled backend is not available "
                               f"({exc}); use --backend reference") from None
    return settings


def single_fault(text: str | None, base: CompoundFault, flag: str = "--severity"
                  ) -> CompoundFault:
    if text is None:
        return base
    faults = parse_severities(text, flag)
    if len(faults) != 1:
        raise MillvibError(f"{flag} = {text!r}: give one severity here (a preset such as de3 "
                           "or sizes OUTER/A/B in mm)")
    return faults[0]


def _check_paths(out_file: Path, plot: Path | None) -> None:
    from millvib.io import check_output_path
    from millvib.sweep import parts_folder

    check_output_path(out_file, "--out", parts=True)
    parts = parts_folder(out_file)
    if parts.exists() and not parts.is_dir():
        raise MillvibError(f"--out = {str(out_file)!r}: {str(parts)!r} (where finished runs "
                           "are kept) exists and is not a folder")
    if plot is not None:
        check_writable(plot, "--plot", figure=True, inputs={"--out": out_file})


def _positive_int(value: int | None, flag: str) -> None:
    if value is not None and value < 1:
        raise MillvibError(f"{flag} = {value}: must be an integer >= 1")


def build_spec(base: Parameters, settings: SolverSettings, axes: list[Axis], max_frequency: float,
               kind: str, backend: str | None, duration: float | None, settle: float | None
               ) -> SweepSpec:
    """The sweep of the command: its grid, and the settings with the flags applied (without
    --settle or a configured settle_s, the longest settling time over the grid)."""
    from millvib.sweep import SweepSpec, grid_settling_time

    grid = (grid_settling_time(base, axes) if settle is None and settings.settle_s is None
            else None)
    settings = sweep_solver_settings(settings, backend, duration, settle, grid)
    return SweepSpec(base=base, settings=settings, axes=tuple(axes),
                     max_frequency_hz=max_frequency, kind=kind)


def _diverged(exc: SweepDivergedError, settings: SolverSettings) -> MillvibError:
    """A diverged sweep point, with the advice this command can follow (it has no --dt)."""
    change = ("a smaller dt_s" if settings.dt_s is not None
              else "a larger steps_per_period or steps_per_event")
    return MillvibError(
        f"sweep point {exc.index} ({exc.point}) diverged: {exc.detail}; this command takes "
        f"its time step from a --config file: set {change} in its [run] section, or sweep "
        "a smaller range")


def execute(spec: SweepSpec, out_file: Path, plot: Path | None, scheduler: str | None,
             scheduler_file: Path | None, workers: int | None, chunk_size: int | None,
             limits: Limits) -> tuple[xr.Dataset, float]:
    """Validate, run with a progress bar, write; returns the Dataset and the wall time [s]."""
    from millvib import sweep

    _check_paths(out_file, plot)
    _positive_int(workers, "--workers")
    _positive_int(chunk_size, "--chunk-size")
    if scheduler is not None and scheduler_file is not None:
        raise MillvibError("give either --scheduler or --scheduler-file, not both")
    with one_line_warnings(), flag_names():
        plan = sweep.plan_sweep(spec, max_points=limits.max_points,
                                max_steps=limits.max_steps,
                                max_memory_bytes=limits.max_memory_bytes)
    client = None
    if scheduler is not None or scheduler_file is not None:
        with flag_names():
            client = sweep.connect_dask(scheduler, scheduler_file)
    start = time.perf_counter()
    try:
        with one_line_warnings(), flag_names(), progress_display() as display:
            update = display.task(f"{spec.kind} ({spec.settings.backend})")

            def progress(p: SweepProgress) -> None:
                update(p.done_steps, p.total_steps, f"{p.done}/{p.total} runs")

            def notify(message: str) -> None:
                display.note(message)

            try:
                ds, _ = sweep.run_to_file(spec, out_file, plan=plan, workers=workers,
                                          chunk_size=chunk_size, client=client,
                                          progress=progress, notify=notify,
                                          dask_timeout_s=limits.dask_timeout_s)
            except sweep.SweepInterrupted as exc:
                display.stop()
                where = f" in {exc.folder}" if exc.folder is not None else ""
                err_console.print(f"interrupted: {exc.kept} of {exc.total} runs kept{where}; "
                                  "run the same command again to resume", markup=False)
                raise SystemExit(130) from None
            except sweep.SweepDivergedError as exc:
                raise _diverged(exc, spec.settings) from None
    finally:
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - start
    return ds, elapsed


def save_plot(fig: Figure, plot: Path | None) -> None:
    if plot is None:
        return
    from millvib.io import save_figure

    save_figure(fig, plot)


def report_written(ds: xr.Dataset, out_file: Path, plot: Path | None, elapsed: float,
           json: bool) -> None:
    if json:
        from millvib.sweep import SweepResult

        emit_json({"path": str(out_file), "format": "zarr" if out_file.suffix.lower()
                   == ".zarr" else "netcdf", "plot": None if plot is None else str(plot),
                   "wall_s": elapsed, **SweepResult(ds).to_dict()})
        return
    n = int(ds["x2_p2p"].size)
    out.print(f"wrote {out_file}: {n} runs, {ds.attrs['backend']} backend, "
              f"{ds.attrs['settings.duration_s']:g} s simulated each (first "
              f"{ds.attrs['settings.settle_s']:g} s discarded: indicators and spectra of the "
              f"steady window of {ds.attrs['window_s']:.4g} s, "
              f"{1 / ds.attrs['window_s']:.3g} Hz bins to {ds.attrs['max_frequency_hz']:g} Hz), "
              f"{elapsed:.1f} s wall", markup=False)
    if plot is not None:
        out.print(f"wrote {plot}", markup=False)


def where(ds: xr.Dataset, name: str, index: tuple[int, ...]) -> str:
    parts = []
    for dim, k in zip(ds[name].dims, index, strict=True):
        value = ds[dim].values[k]
        if dim == "contact_angle_deg":
            parts.append(f"alpha = {float(value):g} deg")
        elif dim == "rollers":
            parts.append(f"Z = {int(value)}")
        elif dim == "speed_rpm":
            parts.append(f"{float(value):g} r/min")
        else:
            parts.append(f"{dim} = {value}")
    return ", ".join(parts)
