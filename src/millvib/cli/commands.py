"""``millvib config``, ``millvib frequencies`` and ``millvib simulate``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from millvib.cli.app import (
    app,
    check_writable,
    config_app,
    emit_json,
    err_console,
    one_line_warnings,
    out,
    replace,
)
from millvib.errors import MillvibError
from millvib.parameters import CompoundFault, Parameters, SolverSettings

ConfigOption = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML config (see 'millvib config template').")
]
JsonOption = Annotated[bool, typer.Option("--json", help="Print machine-readable JSON.")]


def load(config: Path | None) -> tuple[Parameters, SolverSettings]:
    """Parameters and settings from a config file, or the defaults."""
    if config is None:
        return Parameters(), SolverSettings()
    from millvib.config import load_config

    return load_config(config)


def with_speed(params: Parameters, speed: float | None) -> Parameters:
    if speed is None:
        return params
    if not math.isfinite(speed) or speed <= 0:
        raise MillvibError(f"--speed = {speed:g}: must be a positive finite roll speed [r/min]")
    op = replace(params.operation, {"speed_rpm": "--speed"}, speed_rpm=speed)
    return replace(params, {}, operation=op)


def fault_from_flags(
    base: CompoundFault, severity: str | None, outer_width: float | None,
    inner_axes: tuple[float, float] | None,
) -> CompoundFault:
    """The fault of ``--severity`` with ``--outer-width`` / ``--inner-axes`` overriding it."""
    fault = CompoundFault.preset(severity) if severity is not None else base
    if outer_width is None and inner_axes is None:
        return fault
    changes: dict[str, Any] = {"outer_width_mm": outer_width}
    if inner_axes is not None:
        changes["inner_axial_mm"], changes["inner_circumferential_mm"] = inner_axes
    return replace(fault, {"outer_width_mm": "--outer-width", "inner_axial_mm": "--inner-axes",
                           "inner_circumferential_mm": "--inner-axes"}, **changes)


@config_app.command("template")
def config_template_cmd() -> None:
    """Print the complete default config, commented."""
    from millvib.config import config_template

    out.print(config_template(), end="", markup=False)


@config_app.command("ranges")
def config_ranges_cmd() -> None:
    """Print every config key with its default and valid range (Markdown)."""
    from millvib.config import ranges_markdown

    out.print(ranges_markdown(), end="", markup=False)


@config_app.command("check")
def config_check_cmd(file: Annotated[Path, typer.Argument(help="TOML config to validate.")]
                     ) -> None:
    """Validate a config file; exit status 2 and one line if it is wrong."""
    params, settings = load(file)
    from millvib.simulate import check_run

    check_run(params, settings)  # the work and memory limits a run would apply
    f = params.fault
    out.print(
        f"{file}: valid (Z = {params.bearing.rollers}, alpha = "
        f"{params.bearing.contact_angle_deg:.4f} deg, fault {f.label or 'custom'}: outer "
        f"{f.outer_width_mm:g} mm, inner {f.inner_axial_mm:g} x {f.inner_circumferential_mm:g}"
        f" mm, n = {params.operation.speed_rpm:g} r/min, {params.formulation} formulation, "
        f"{settings.backend} backend)", markup=False,
    )


@app.command()
def frequencies(
    speed: Annotated[float | None, typer.Option("--speed", help="Roll speed [r/min].")] = None,
    config: ConfigOption = None,
    json: JsonOption = False,
) -> None:
    """Bearing characteristic frequencies, natural frequencies and resonance-risk speeds."""
    from millvib.analysis.resonance import resonance_speeds
    from millvib.bearing.kinematics import characteristic_frequencies
    from millvib.simulate import operating_point

    params, _ = load(config)
    params = with_speed(params, speed)
    n = params.operation.speed_rpm
    fr = characteristic_frequencies(params.bearing, n)
    modal = operating_point(params).modal  # the modes at the operating point
    risks = resonance_speeds(params.bearing, modal.natural_frequencies_hz)
    if json:
        emit_json({
            "speed_rpm": n, "f_axis_hz": fr.f_axis, "ftf_hz": fr.ftf, "bpfo_hz": fr.bpfo,
            "bpfi_hz": fr.bpfi, "bsf_hz": fr.bsf,
            "natural_frequencies_hz": modal.natural_frequencies_hz.tolist(),
            "damping_ratios": modal.damping_ratios.tolist(),
            "resonance_speeds": [
                {"speed_rpm": r.speed_rpm, "source": r.source, "harmonic": r.harmonic,
                 "mode": r.mode} for r in risks
            ],
        })
        return
    t = Table(title=f"Bearing lines at {n:g} r/min")
    t.add_column("line")
    t.add_column("Hz", justify="right")
    t.add_column("x f_axis", justify="right")
    for name, value in (("f_axis", fr.f_axis), ("FTF", fr.ftf), ("BPFO", fr.bpfo),
                        ("BPFI", fr.bpfi), ("BSF", fr.bsf)):
        t.add_row(name, f"{value:.4f}", f"{value / fr.f_axis:.4f}")
    out.print(t)
    m = Table(title="Natural frequencies of the mill structure")
    for col in ("mode", "Hz", "damping ratio"):
        m.add_column(col, justify="right")
    for i, (fn, z) in enumerate(zip(modal.natural_frequencies_hz, modal.damping_ratios,
                                    strict=True), start=1):
        m.add_row(f"f{i}", f"{fn:.2f}", f"{z:.4f}")
    out.print(m)
    r = Table(title="Resonance-risk speeds, 100-2300 r/min (harmonic k of a line = f1 or f2)")
    for col in ("speed [r/min]", "line", "k", "mode"):
        r.add_column(col, justify="right")
    for risk in risks:
        r.add_row(f"{risk.speed_rpm:.1f}", risk.source, str(risk.harmonic), risk.mode)
    out.print(r)


@app.command()
def simulate(
    speed: Annotated[float | None, typer.Option("--speed", help="Roll speed [r/min].")] = None,
    severity: Annotated[str | None, typer.Option(
        "--severity", help="Fault preset: de1..de6, in1..in6 or healthy.")] = None,
    outer_width: Annotated[float | None, typer.Option(
        "--outer-width", help="Outer pit width [mm] (overrides the preset).")] = None,
    inner_axes: Annotated[tuple[float, float] | None, typer.Option(
        "--inner-axes", help="Inner pit semi-axes A (axial) B (circumferential) [mm].")] = None,
    config: ConfigOption = None,
    duration: Annotated[float | None, typer.Option(
        "--duration", help="Total simulated time from rest [s].")] = None,
    settle: Annotated[float | None, typer.Option(
        "--settle", help="Settling time discarded before analysis [s].")] = None,
    dt: Annotated[float | None, typer.Option(
        "--dt", help="Time step [s] (default: resolution rule).")] = None,
    backend: Annotated[str | None, typer.Option(
        "--backend", help="reference or fast.")] = None,
    out_file: Annotated[Path | None, typer.Option(
        "--out", help="Write the run to NetCDF (.nc) or zarr (.zarr).")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Write the displacement/spectrum figure (.png, .pdf, .svg).")] = None,
    json: JsonOption = False,
) -> None:
    """Simulate one run and report indicators, displacement and the largest spectral peaks."""
    from millvib.simulate import simulate as run_simulation

    params, settings = load(config)
    params = with_speed(params, speed)
    fault = fault_from_flags(params.fault, severity, outer_width, inner_axes)
    params = replace(params, {}, fault=fault)
    settings = replace(settings, {"dt_s": "--dt", "duration_s": "--duration",
                                  "settle_s": "--settle", "backend": "--backend"},
                       dt_s=dt, duration_s=duration, settle_s=settle, backend=backend)
    check_writable(out_file, "--out")
    check_writable(plot, "--plot", figure=True)
    with one_line_warnings():
        with Progress(TextColumn("simulating"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                      TimeElapsedColumn(), TimeRemainingColumn(), console=err_console,
                      transient=True) as bar:
            task = bar.add_task("run", total=1)

            def progress(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            result = run_simulation(params, settings, progress=progress)
    summary = result.summary()
    if out_file is not None:
        from millvib.io import write_dataset

        write_dataset(result.to_xarray(), out_file)
    if plot is not None:
        result.plot(str(plot))
    if json:
        emit_json(summary)
        return
    _print_summary(summary, result.plan.rule)
    for path in (out_file, plot):
        if path is not None:
            out.print(f"wrote {path}", markup=False)


def _print_summary(s: dict[str, Any], rule: str) -> None:
    out.print(
        f"n = {s['speed_rpm']:g} r/min, fault {s['severity']}, dt = {s['dt_s']:.3g} s "
        f"({rule}), {s['duration_s']:.3g} s simulated, first {s['settle_s']:.3g} s discarded, "
        f"{s['backend']} backend, {s['elapsed_s']:.2f} s wall", markup=False,
    )
    d, a = s["displacement"], s["acceleration"]
    t = Table(title="Work roll (steady window)")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("displacement mean [m]", f"{d['mean_m']:.4g}")
    t.add_row("displacement peak-to-peak [m]", f"{d['p2p_m']:.4g}")
    t.add_row("acceleration peak [m/s^2]", f"{a['peak']:.4g}")
    t.add_row("acceleration RMS [m/s^2]", f"{a['rms']:.4g}")
    t.add_row("crest factor", f"{a['crest']:.4g}")
    t.add_row("kurtosis (Pearson)", f"{a['kurtosis']:.4g}")
    out.print(t)
    p = Table(title="Largest peaks of the x2 spectrum")
    for col in ("frequency [Hz]", "amplitude [m]", "label"):
        p.add_column(col, justify="right" if col != "label" else "left")
    for peak in s["peaks"]:
        p.add_row(f"{peak['frequency_hz']:.2f}", f"{peak['amplitude_m']:.3e}", peak["label"])
    out.print(p)


@app.command("plot")
def plot_file(
    file: Annotated[Path, typer.Argument(help="A millvib result file (.nc or .zarr).")],
    out_file: Annotated[Path, typer.Option("--out", help="Figure to write (.png, .pdf, .svg).")],
    max_frequency: Annotated[float, typer.Option(
        "--max-frequency", help="Upper end of spectra [Hz] (runs).")] = 1000.0,
) -> None:
    """Draw the figure of a saved run or sweep (run, waterfall, indicators or design)."""
    from millvib.io import read_dataset, save_figure

    check_writable(out_file, "--out", figure=True)
    ds = read_dataset(file)
    try:
        fig = _figure_of(ds, max_frequency)
    finally:
        ds.close()
    save_figure(fig, out_file)
    out.print(f"wrote {out_file}")


def _figure_of(ds: Any, max_frequency: float) -> Any:
    kind = ds.attrs.get("sweep_kind")
    if kind is None and "time" in ds.dims:
        from millvib.analysis import fault_lines, labelled_peaks
        from millvib.plotting.run import plot_run

        a = ds.attrs
        lines = fault_lines(float(a["f_axis_hz"]), float(a["bpfo_hz"]), float(a["bpfi_hz"]),
                            [float(f) for f in a["natural_frequencies_hz"]])
        peaks = labelled_peaks(ds["frequency"].values, ds["amplitude"].values, lines, count=8)
        return plot_run(ds, peaks, max_frequency_hz=max_frequency)
    if kind == "waterfall" or (kind is not None and "speed_rpm" in ds["amplitude"].dims):
        from millvib.plotting.waterfall import plot_waterfall

        slopes = {"f_axis": ds.attrs["f_axis_hz_per_rpm"], "BPFO": ds.attrs["bpfo_hz_per_rpm"],
                  "BPFI": ds.attrs["bpfi_hz_per_rpm"]}
        return plot_waterfall(ds, slopes, list(ds.attrs["natural_frequencies_hz"]))
    if kind == "design":
        from millvib.plotting.design import plot_design

        return plot_design(ds)
    if kind is not None:
        from millvib.plotting.indicators import plot_indicators

        return plot_indicators(ds)
    raise MillvibError("file holds neither a run nor a sweep millvib can draw")
