"""``millvib config``, ``millvib frequencies`` and ``millvib simulate``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from millvib.cli.app import (
    app,
    check_writable,
    config_app,
    emit_json,
    note,
    one_line_warnings,
    out,
    progress_display,
    register_input,
    replace,
    verbosity,
)
from millvib.errors import MillvibError

if TYPE_CHECKING:
    from millvib.parameters import CompoundFault, Parameters, SolverSettings

# Heavy modules (numpy, scipy, numba, xarray, matplotlib, dask) are imported inside the
# commands that need them, so that 'millvib --help' and 'millvib frequencies' start fast.

ConfigOption = Annotated[
    Path | None, typer.Option("--config", "-c", help="TOML config (see 'millvib config template').")
]
JsonOption = Annotated[bool, typer.Option("--json", help="Print machine-readable JSON.")]
SEVERITY_HELP = ("Fault: de1..de6, in1..in6, healthy, or sizes OUTER/A/B [mm] (the forms of "
                 "the sweeps' --severity).")


def positive_finite(value: float | None, flag: str, unit: str) -> None:
    """Refuse a value that is not a positive finite number (one line naming ``flag``)."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise MillvibError(f"{flag} = {value:g}: must be a positive finite number [{unit}]")


def table(title: str, columns: list[tuple[str, str]]) -> Any:
    """A rich table with ``(header, justify)`` columns; headers are plain text."""
    from rich.table import Table
    from rich.text import Text

    t = Table(title=title)
    for header, justify in columns:
        t.add_column(Text(header), justify=justify)  # type: ignore[arg-type]
    return t


def load(config: Path | None) -> tuple[Parameters, SolverSettings]:
    """Parameters and settings from a config file, or the defaults."""
    if config is None:
        from millvib.parameters import Parameters, SolverSettings

        return Parameters(), SolverSettings()
    from millvib.config import load_config

    register_input("--config", config)
    return load_config(config)


def limit_flags(message: str, advice: dict[str, str]) -> str:
    """A limit's message with its advice (Python names) replaced by this command's flags."""
    for python, flag in advice.items():
        message = message.replace(python, flag)
    return message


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
    """The fault of ``--severity`` (a preset or sizes OUTER/A/B, parsed as by the sweeps)
    with ``--outer-width`` / ``--inner-axes`` overriding it."""
    from millvib.cli.sweep_steps import single_fault

    fault = single_fault(severity, base)
    if outer_width is None and inner_axes is None:
        return fault
    changes: dict[str, Any] = {"outer_width_mm": outer_width}
    if inner_axes is not None:
        changes["inner_axial_mm"], changes["inner_circumferential_mm"] = inner_axes
    return replace(fault, {"outer_width_mm": "--outer-width",
                           "inner_axial_mm": "--inner-axes (A)",
                           "inner_circumferential_mm": "--inner-axes (B)"}, **changes)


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
def config_check_cmd(file: Annotated[Path, typer.Argument(help="TOML config to validate.")],
                     json: JsonOption = False) -> None:
    """Validate a config file; exit status 2 and one line if it is wrong."""
    params, settings = load(file)
    from millvib.simulate import check_run

    check_run(params, settings)  # the work and memory limits a run would apply
    f = params.fault
    if json:
        emit_json({
            "file": str(file), "valid": True, "rollers": params.bearing.rollers,
            "contact_angle_deg": params.bearing.contact_angle_deg,
            "fault": {"label": f.label or "custom", "outer_width_mm": f.outer_width_mm,
                      "inner_axial_mm": f.inner_axial_mm,
                      "inner_circumferential_mm": f.inner_circumferential_mm},
            "speed_rpm": params.operation.speed_rpm, "formulation": params.formulation,
            "backend": settings.backend,
        })
        return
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
    t = table(f"Bearing lines at {n:g} r/min",
              [("line", "left"), ("Hz", "right"), ("x f_axis", "right")])
    for name, value in (("f_axis", fr.f_axis), ("FTF", fr.ftf), ("BPFO", fr.bpfo),
                        ("BPFI", fr.bpfi), ("BSF", fr.bsf)):
        t.add_row(name, f"{value:.4f}", f"{value / fr.f_axis:.4f}")
    out.print(t)
    m = table("Natural frequencies of the mill structure",
              [("mode", "right"), ("Hz", "right"), ("damping ratio", "right")])
    for i, (fn, z) in enumerate(zip(modal.natural_frequencies_hz, modal.damping_ratios,
                                    strict=True), start=1):
        m.add_row(f"f{i}", f"{fn:.2f}", f"{z:.4f}")
    out.print(m)
    r = table("Resonance-risk speeds, 100-2300 r/min (harmonic k of a line = f1 or f2)",
              [("speed [r/min]", "right"), ("line", "right"), ("k", "right"), ("mode", "right")])
    for risk in risks:
        r.add_row(f"{risk.speed_rpm:.1f}", risk.source, str(risk.harmonic), risk.mode)
    out.print(r)


@app.command()
def simulate(
    speed: Annotated[float | None, typer.Option("--speed", help="Roll speed [r/min].")] = None,
    severity: Annotated[str | None, typer.Option("--severity", help=SEVERITY_HELP)] = None,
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
    check_writable(out_file, "--out", inputs={"--config": config})
    check_writable(plot, "--plot", figure=True, inputs={"--config": config, "--out": out_file})
    from millvib.simulate import check_run

    try:  # the run limits, named by this command's flags
        check_run(params, settings)
    except MillvibError as exc:
        raise MillvibError(limit_flags(str(exc), {
            "a larger dt_s": "a larger --dt", "a shorter duration_s": "a shorter --duration",
            "a lower speed_rpm": "a lower --speed",
            "raise max_steps": "raise max_steps in the [run] section of a --config file",
            "raise max_memory_mb": "raise max_memory_mb in the [run] section of a --config "
                                   "file"})) from None
    with one_line_warnings():
        if verbosity() > 0:
            from millvib.simulate import plan_run

            plan = plan_run(params, settings)
            note(f"plan: {plan.n_steps} output samples every {plan.dt_s:.4g} s ({plan.rule}), "
                 f"{plan.integration_steps} RK4 steps, "
                 f"{settings.backend} backend", level=1)
        with progress_display() as display:
            result = run_simulation(params, settings, progress=display.task("simulating"))
    summary = result.summary()
    note(f"integrated in {result.elapsed_s:.2f} s", level=1)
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
        f"n = {s['speed_rpm']:g} r/min, fault {s['severity']}, output every {s['dt_s']:.3g} s "
        f"({rule}), {s['integration_steps']} RK4 steps, {s['duration_s']:.3g} s simulated, "
        f"first {s['settle_s']:.3g} s discarded (indicators and spectrum of the steady window "
        f"of {s['duration_s'] - s['settle_s']:.4g} s), "
        f"{s['backend']} backend, {s['elapsed_s']:.2f} s wall", markup=False,
    )
    t = table("Work roll (steady window)", [("quantity", "left"), ("value", "right")])
    t.add_row("displacement mean [m]", f"{s['x2_mean_m']:.4g}")
    t.add_row("displacement peak-to-peak [m]", f"{s['x2_p2p_m']:.4g}")
    t.add_row("acceleration peak [m/s^2]", f"{s['a2_peak_m_s2']:.4g}")
    t.add_row("acceleration RMS [m/s^2]", f"{s['a2_rms_m_s2']:.4g}")
    t.add_row("crest factor", f"{s['a2_crest']:.4g}")
    t.add_row("kurtosis (Pearson)", f"{s['a2_kurtosis']:.4g}")
    out.print(t)
    p = table("Largest peaks of the x2 spectrum",
              [("frequency [Hz]", "right"), ("amplitude [m]", "right"), ("label", "left")])
    for peak in s["peaks"]:
        p.add_row(f"{peak['frequency_hz']:.2f}", f"{peak['amplitude_m']:.3e}", peak["label"])
    out.print(p)


@app.command("plot")
def plot_file(
    file: Annotated[Path, typer.Argument(help="A millvib result file (.nc or .zarr).")],
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Figure to write (.png, .pdf, .svg).")] = None,
    out_alias: Annotated[Path | None, typer.Option(
        "--out", hidden=True, help="Same as --plot (the earlier spelling).")] = None,
    max_frequency: Annotated[float | None, typer.Option(
        "--max-frequency", help="Upper end of spectra [Hz] (runs: default 1000; analyses: "
        "default their own).")] = None,
    json: JsonOption = False,
) -> None:
    """Draw the figure of any file millvib writes: a run, a sweep (waterfall, indicators,
    design), a run-up, an analysis, a run-up analysis, an identification or a calibration."""
    if plot is not None and out_alias is not None:
        raise MillvibError("give the figure once: --plot (or its earlier spelling --out)")
    figure, flag = (plot, "--plot") if out_alias is None else (out_alias, "--out")
    if figure is None:
        raise MillvibError("missing option --plot FIGURE (.png, .pdf or .svg) "
                           "(see 'millvib plot --help')")
    positive_finite(max_frequency, "--max-frequency", "Hz")
    from millvib.io import read_dataset, save_figure
    from millvib.plotting.dataset import RUN_MAX_FREQUENCY_HZ, dataset_kind, figure_of_dataset

    check_writable(figure, flag, figure=True, inputs={"the result file": file})
    ds = read_dataset(file)
    try:
        try:
            kind = dataset_kind(ds)
        except MillvibError as exc:
            raise MillvibError(f"{str(file)!r}: {exc}") from None
        try:
            fig = figure_of_dataset(ds, max_frequency_hz=max_frequency)
        except KeyError as exc:
            raise MillvibError(f"{str(file)!r}: not a complete millvib result file (no "
                               f"{exc.args[0]!r}); write it again") from None
    finally:
        ds.close()
    save_figure(fig, figure)
    if json:
        shown = (max_frequency if max_frequency is not None or kind == "analysis"
                 else RUN_MAX_FREQUENCY_HZ)
        emit_json({"file": str(file), "kind": kind, "figure": str(figure),
                   "max_frequency_hz": shown})
        return
    out.print(f"wrote {figure}", markup=False)
