"""``millvib analyze``: diagnose a recording (or a simulated run) of the work-roll bearing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.app import app, check_writable, deliver, emit_json, one_line_warnings, out
from millvib.cli.commands import JsonOption, load
from millvib.errors import MillvibError

#: Flag names used in error messages of the analysis.
FLAG_NAMES = {"fs": "--fs", "speed": "--speed", "band": "--band", "quantity": "--quantity",
              "harmonics": "--harmonics", "slip": "--slip", "components": "--components"}


#: The recording options that ``analyze`` and ``identify`` share.
SignalArgument = Annotated[Path, typer.Argument(
    help="Recording: .csv/.tsv (header; time column or --fs), .wav, .nc/.zarr from "
         "'millvib simulate', .npy (with --fs).")]
SpeedOption = Annotated[float | None, typer.Option(
    "--speed", help="Roll speed [r/min] (a simulate file carries its own).")]
ColumnOption = Annotated[str | None, typer.Option(
    "--column", help="Column name (CSV/TSV), variable (nc/zarr: a2, x2, ...) or number "
                     "from 0 (WAV channel, .npy column).")]
FsOption = Annotated[float | None, typer.Option(
    "--fs", help="Sampling rate [Hz] where the file has no time base.")]
ScaleOption = Annotated[float, typer.Option(
    "--scale", help="Factor from file values (e.g. WAV counts) to SI units.")]
QuantityOption = Annotated[str | None, typer.Option(
    "--quantity", help="acceleration (m/s^2, default), velocity (m/s) or displacement "
                       "(m).")]
BandOption = Annotated[tuple[float, float] | None, typer.Option(
    "--band", help="Demodulation band LO HI [Hz] (default: chosen by the kurtogram).")]
PlotOption = Annotated[Path | None, typer.Option(
    "--plot", help="Write the figure (.png, .pdf, .svg).")]


@app.command()
def analyze(
    signal: SignalArgument,
    speed: SpeedOption = None,
    column: ColumnOption = None,
    fs: FsOption = None,
    scale: ScaleOption = 1.0,
    quantity: QuantityOption = None,
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", help="TOML config: the bearing and mill (default: the paper's).")
    ] = None,
    band: BandOption = None,
    harmonics: Annotated[int, typer.Option(
        "--harmonics", help="Harmonics of each line searched.")] = 5,
    slip: Annotated[float, typer.Option(
        "--slip", help="Search window for slip, fraction of the line frequency.")] = 0.01,
    components: Annotated[str | None, typer.Option(
        "--components", help="Comma-separated subset of: outer,inner,roller,cage.")] = None,
    out_file: Annotated[Path | None, typer.Option(
        "--out", help="Write spectra, lines and parameters to NetCDF (.nc) or zarr.")] = None,
    plot: PlotOption = None,
    json: JsonOption = False,
    speed_column: Annotated[str | None, typer.Option(
        "--speed-column", help="Run-up: CSV/TSV column with the roll speed [r/min] at each "
                               "sample (replaces --speed).")] = None,
    tacho_column: Annotated[str | None, typer.Option(
        "--tacho-column", help="Run-up: CSV/TSV column with a tacho pulse signal (replaces "
                               "--speed).")] = None,
    pulses_per_rev: Annotated[int, typer.Option(
        "--pulses-per-rev", help="Tacho pulses per roll revolution.")] = 1,
) -> None:
    """Find the bearing's fault lines in a vibration recording and say which race is hit."""
    from millvib.diagnosis.pipeline import analyze_recording, natural_frequencies
    from millvib.diagnosis.signals import read_recording

    inputs = {"the recording": signal, "--config": config}
    check_writable(out_file, "--out", inputs=inputs)
    check_writable(plot, "--plot", figure=True, inputs={**inputs, "--out": out_file})
    if speed_column is not None or tacho_column is not None:
        _check_runup_flags(speed, speed_column, tacho_column, pulses_per_rev)
    elif pulses_per_rev != 1:
        raise MillvibError(f"--pulses-per-rev = {pulses_per_rev}: allowed only with "
                           "--tacho-column")
    comps = _components(components)
    extra = tuple(c for c in (speed_column, tacho_column) if c is not None)
    if extra and column is not None and column in extra:
        raise MillvibError(f"--column = {column!r}: is the speed/tacho column; allowed: "
                           "another column of the file")
    rec = read_recording(signal, column=column, fs_hz=fs, scale=scale, skip_columns=extra)
    bearing = mill = natural = None
    if config is not None:
        params, _ = load(config)
        bearing, mill = params.bearing, params.mill
        natural = natural_frequencies(mill, bearing)
    if band is not None and band[0] >= band[1]:
        raise MillvibError(f"--band = {band[0]:g} {band[1]:g}: LO must be below HI [Hz]")
    if extra:
        _runup(signal, rec, speed_column, tacho_column, pulses_per_rev, bearing=bearing,
               natural=natural, quantity=quantity, band=band, harmonics=harmonics, slip=slip,
               out_file=out_file, plot=plot, json=json)
        return
    with one_line_warnings():
        result = analyze_recording(rec, speed, bearing=bearing, mill=mill,
                                   natural_frequencies_hz=natural, quantity=quantity,
                                   band=band, harmonics=harmonics, slip=slip,
                                   components=comps, names=FLAG_NAMES)
    deliver(result, out_file, plot, json, _print)


def _check_runup_flags(speed: float | None, speed_column: str | None,
                       tacho_column: str | None, pulses_per_rev: int) -> None:
    if speed_column is not None and tacho_column is not None:
        raise MillvibError(f"--speed-column = {speed_column!r} and --tacho-column = "
                           f"{tacho_column!r}: allowed one of the two")
    flag = "--speed-column" if speed_column is not None else "--tacho-column"
    if speed is not None:
        raise MillvibError(f"--speed = {speed:g}: not allowed with {flag} (the speed comes "
                           "from that column)")
    if speed_column is not None and pulses_per_rev != 1:
        raise MillvibError(f"--pulses-per-rev = {pulses_per_rev}: allowed only with "
                           "--tacho-column")
    if pulses_per_rev < 1:
        raise MillvibError(f"--pulses-per-rev = {pulses_per_rev}: allowed a whole number >= 1")


def _runup(signal: Path, rec: Any, speed_column: str | None, tacho_column: str | None,
           pulses_per_rev: int, *, bearing: Any, natural: Any, quantity: str | None,
           band: tuple[float, float] | None, harmonics: int, slip: float,
           out_file: Path | None,
           plot: Path | None, json: bool) -> None:
    """``millvib analyze`` of a run-up: speed per sample from a column, then the run-up
    analysis, its JSON or table, figure and Dataset."""
    from millvib.diagnosis.runup import analyze_runup, check_speed, speed_from_tacho
    from millvib.diagnosis.signals import read_text_column

    if speed_column is not None:
        flag = "--speed-column"
        raw = read_text_column(signal, speed_column, flag)
        speed_rpm = check_speed(raw, rec.values.size, f"{flag} = {speed_column!r}")
    else:
        flag = "--tacho-column"
        raw = read_text_column(signal, str(tacho_column), flag)
        with one_line_warnings():
            speed_rpm = speed_from_tacho(raw, rec.fs_hz, pulses_per_rev,
                                         f"{flag} = {tacho_column!r}", signal=rec.values)
    with one_line_warnings():
        result = analyze_runup(
            rec.values, rec.fs_hz, speed_rpm, bearing=bearing, natural_frequencies_hz=natural,
            quantity=quantity or rec.quantity or "acceleration", band=band,
            harmonics=harmonics, slip=slip,
            source=rec.source, names={"speed": flag, "band": "--band", "quantity": "--quantity",
                                      "slip": "--slip", "harmonics": "--harmonics"})
    ds = result.to_xarray()
    if out_file is not None:
        from millvib.io import write_dataset

        write_dataset(ds, out_file)
    if plot is not None:
        from millvib.io import save_figure
        from millvib.plotting.runup import plot_runup

        save_figure(plot_runup(ds), plot)
    d = result.to_dict()
    if json:
        emit_json(d)
        return
    lo, hi = d["speed_range_rpm"]
    out.print(f"{d['source']}: run-up of {d['duration_s']:.4g} s, {lo:.0f}-{hi:.0f} r/min "
              f"({flag}), {d['revolutions']:.1f} revolutions; envelope band "
              f"{d['band_hz'][0]:.0f}-{d['band_hz'][1]:.0f} Hz ({d['band_source']})",
              markup=False)
    t = Table(title="Characteristic orders: largest order-spectrum peak near each (SNR "
                    "against the local median floor; fundamentals and harmonics that reach "
                    "the threshold, all in --json)")
    for col in ("line", "k", "spectrum", "expected order", "found order", "amplitude",
                "SNR dB", "threshold dB", ""):
        t.add_column(col)
    for o in d["orders"]:
        if not (o["detected"] or o["harmonic"] == 1):
            continue
        t.add_row(o["name"], str(o["harmonic"]), o["spectrum"], f"{o['expected_order']:.3f}",
                  f"{o['order']:.3f}", f"{o['amplitude']:.3g}", f"{o['snr_db']:.1f}",
                  f"{o['threshold_db']:.1f}", "*" if o["detected"] else "")
    out.print(t)
    for name, tr in d["tracks"].items():
        out.print(f"{name} track: largest {tr['direct']['amplitude']:.3g} at "
                  f"{tr['direct']['speed_rpm']:.0f} r/min (signal), "
                  f"{tr['envelope']['amplitude']:.3g} at {tr['envelope']['speed_rpm']:.0f} "
                  "r/min (squared envelope)", markup=False)
    out.print(f"detected: {', '.join(d['detected']) or 'none'} (rule: {d['rule']})",
              markup=False)
    for path in (out_file, plot):
        if path is not None:
            out.print(f"wrote {path}", markup=False)


_COMPONENT_FLAGS = {"outer": "outer race", "inner": "inner race", "roller": "roller",
                    "cage": "cage"}


def _components(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in _COMPONENT_FLAGS]
    if bad or not names:
        raise MillvibError(f"--components = {text!r}: allowed a comma-separated subset of "
                           f"{','.join(_COMPONENT_FLAGS)}")
    return [_COMPONENT_FLAGS[n] for n in names]


def _print(d: dict[str, Any]) -> None:
    lo, hi = d["band_hz"]
    ind = d["indicators"]
    out.print(
        f"{d['source']}: {d['duration_s']:.4g} s of {d['quantity']} [{d['units']}] at "
        f"{d['fs_hz']:g} Hz, {d['speed_rpm']:g} r/min; envelope band {lo:.0f}-{hi:.0f} Hz "
        f"({'kurtogram' if d['band_source'] == 'kurtogram' else 'given'}); peak "
        f"{ind['peak']:.4g}, RMS {ind['rms']:.4g}, crest {ind['crest']:.3g}, kurtosis "
        f"{ind['kurtosis']:.3g}", markup=False)
    v = Table(title="Verdict per component")
    for col in ("component", "line", "Hz", "detected", "in", "harmonics (direct/env.)",
                "sidebands"):
        v.add_column(col)
    lf = d["line_frequencies_hz"]
    for c in d["components"]:
        h = c["harmonics_detected"]
        v.add_row(c["component"], c["line"], f"{lf[c['line']]:.2f}",
                  "YES" if c["detected"] else "no", ", ".join(c["spectra"]) or "-",
                  f"{h['direct']}/{h['envelope']}", str(c["sidebands_detected"]))
    out.print(v)
    t = Table(title=f"Fundamentals and harmonics that reach the threshold (SNR against the "
                    f"local median floor; window +/-{100 * d['slip']:g} % + 1 bin; all in "
                    f"--json)")
    for col in ("line", "k", "spectrum", "expected Hz", "found Hz", "amplitude", "SNR dB",
                "threshold dB", ""):
        t.add_column(col, justify="left" if col in ("line", "spectrum") else "right")
    for ln in d["lines"]:
        if not (ln["detected"] or ln["harmonic"] == 1):
            continue
        t.add_row(ln["name"], str(ln["harmonic"]), ln["spectrum"], f"{ln['expected_hz']:.2f}",
                  f"{ln['frequency_hz']:.2f}", f"{ln['amplitude']:.3g}", f"{ln['snr_db']:.1f}",
                  f"{ln['threshold_db']:.1f}", "*" if ln["detected"] else "")
    out.print(t)
    s = d["severity"]
    z = Table(title=f"RMS velocity {s['band_hz'][0]:g}-{s['band_hz'][1]:g} Hz: "
                    f"{s['velocity_rms_mm_s']:.3g} mm/s against ISO 10816-3 (a guide only)")
    for col in ("machine group", "support", "A/B, B/C, C/D [mm/s]", "zone"):
        z.add_column(col)
    for row in s["iso_10816_3"]:
        z.add_row(row["group"], row["support"],
                  ", ".join(f"{b:g}" for b in row["boundaries_mm_s"]), row["zone"])
    out.print(z)
    out.print(s["note"], markup=False)
    r = d["resonance"]
    nat = ", ".join(f"{f:.1f}" for f in r["natural_frequencies_hz"])
    near = [x for x in r["lines"] if x["near"]]
    out.print(f"natural frequencies: {nat} Hz; detected lines within "
              f"{100 * r['near_relative']:g} % of one: "
              + (", ".join(f"{x['harmonic']}x{x['name']} ({x['frequency_hz']:.1f} Hz, "
                           f"{x['mode']})" for x in near) or "none"), markup=False)
    if r["speeds"]:
        out.print("speeds where a detected race line meets f1/f2 [r/min]: " + ", ".join(
            f"{x['speed_rpm']:.0f} ({x['harmonic']}x{x['source']}={x['mode']})"
            for x in r["speeds"][:12]), markup=False)
    out.print(f"detected: {', '.join(d['detected']) or 'none'} (rule: {d['rule']})",
              markup=False)
    for note in d["notes"]:
        out.print(f"note: {note}", markup=False)
