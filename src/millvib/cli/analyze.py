"""``millvib analyze``: diagnose a recording (or a simulated run) of the work-roll bearing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.app import app, check_writable, emit_json, one_line_warnings, out
from millvib.errors import MillvibError

#: Flag names used in error messages of the analysis.
FLAG_NAMES = {"fs": "--fs", "speed": "--speed", "band": "--band", "quantity": "--quantity",
              "harmonics": "--harmonics", "slip": "--slip", "components": "--components"}


@app.command()
def analyze(
    signal: Annotated[Path, typer.Argument(
        help="Recording: .csv/.tsv (header; time column or --fs), .wav, .nc/.zarr from "
             "'millvib simulate', .npy (with --fs).")],
    speed: Annotated[float | None, typer.Option(
        "--speed", help="Roll speed [r/min] (a simulate file carries its own).")] = None,
    column: Annotated[str | None, typer.Option(
        "--column", help="Column name (CSV/TSV), variable (nc/zarr: a2, x2, ...) or number "
                         "from 0 (WAV channel, .npy column).")] = None,
    fs: Annotated[float | None, typer.Option(
        "--fs", help="Sampling rate [Hz] where the file has no time base.")] = None,
    scale: Annotated[float, typer.Option(
        "--scale", help="Factor from file values (e.g. WAV counts) to SI units.")] = 1.0,
    quantity: Annotated[str | None, typer.Option(
        "--quantity", help="acceleration (m/s^2, default), velocity (m/s) or displacement "
                           "(m).")] = None,
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", help="TOML config: the bearing and mill (default: the paper's).")
    ] = None,
    band: Annotated[tuple[float, float] | None, typer.Option(
        "--band", help="Demodulation band LO HI [Hz] (default: chosen by the kurtogram).")
    ] = None,
    harmonics: Annotated[int, typer.Option(
        "--harmonics", help="Harmonics of each line searched.")] = 5,
    slip: Annotated[float, typer.Option(
        "--slip", help="Search window for slip, fraction of the line frequency.")] = 0.01,
    components: Annotated[str | None, typer.Option(
        "--components", help="Comma-separated subset of: outer,inner,roller,cage.")] = None,
    out_file: Annotated[Path | None, typer.Option(
        "--out", help="Write spectra, lines and parameters to NetCDF (.nc) or zarr.")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Write the figure (.png, .pdf, .svg).")] = None,
    json: Annotated[bool, typer.Option("--json", help="Print machine-readable JSON.")] = False,
) -> None:
    """Find the bearing's fault lines in a vibration recording and say which race is hit."""
    from millvib.diagnosis.pipeline import analyze_recording, natural_frequencies
    from millvib.diagnosis.signals import read_recording

    check_writable(out_file, "--out")
    check_writable(plot, "--plot", figure=True)
    comps = _components(components)
    rec = read_recording(signal, column=column, fs_hz=fs, scale=scale)
    bearing = mill = natural = None
    if config is not None:
        from millvib.cli.commands import load

        params, _ = load(config)
        bearing, mill = params.bearing, params.mill
        natural = natural_frequencies(mill, bearing)
    if band is not None and band[0] >= band[1]:
        raise MillvibError(f"--band = {band[0]:g} {band[1]:g}: LO must be below HI [Hz]")
    with one_line_warnings():
        result = analyze_recording(rec, speed, bearing=bearing, mill=mill,
                                   natural_frequencies_hz=natural, quantity=quantity,
                                   band=band, harmonics=harmonics, slip=slip,
                                   components=comps, names=FLAG_NAMES)
    if out_file is not None:
        from millvib.io import write_dataset

        write_dataset(result.to_xarray(), out_file)
    if plot is not None:
        result.plot(str(plot))
    if json:
        emit_json(result.to_dict())
        return
    _print(result.to_dict())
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
