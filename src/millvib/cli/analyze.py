"""``millvib analyze``: diagnose a recording (or a simulated run) of the work-roll bearing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from millvib.cli.app import app, check_writable, deliver, emit_json, one_line_warnings, out
from millvib.cli.commands import JsonOption, load
from millvib.cli.flags import FLAGS
from millvib.errors import MillvibError

#: The recording options that ``analyze`` and ``identify`` share.
SignalArgument = Annotated[Path, typer.Argument(
    help="Recording: .csv/.tsv (header; time column or --fs), .wav, .mat (MATLAB, with "
         "--fs), .nc/.zarr from 'millvib simulate' (or --column of another file), .npy "
         "(with --fs).")]
SpeedOption = Annotated[float | None, typer.Option(
    "--speed", help="Roll speed [r/min] (a simulate file carries its own).")]
ColumnOption = Annotated[str | None, typer.Option(
    "--column", help="Column name (CSV/TSV), variable (.mat; nc/zarr: a2, x2, ...) or "
                     "number from 0 (WAV channel, .npy column).")]
FsOption = Annotated[float | None, typer.Option(
    "--fs", help="Sampling rate [Hz] where the file has no time base.")]
ScaleOption = Annotated[float | None, typer.Option(
    "--scale", help="Factor from file values (e.g. WAV counts) to the --units (default: SI "
                    "units).")]
UnitsOption = Annotated[str | None, typer.Option(
    "--units", help="Unit of the (scaled) values: g, mg, m/s2, mm/s2, in/s2 (acceleration), "
                    "m/s, mm/s, um/s, in/s (velocity), m, mm, um, in, mil (displacement).")]
MaxSamplesOption = Annotated[float | None, typer.Option(
    "--max-samples", help="Largest recording read, in samples of one channel (default "
                          "50000000).")]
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
    scale: ScaleOption = None,
    units: UnitsOption = None,
    quantity: QuantityOption = None,
    max_samples: MaxSamplesOption = None,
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
                               "sample, or speed_rpm of a 'millvib runup' file (replaces "
                               "--speed).")] = None,
    tacho_column: Annotated[str | None, typer.Option(
        "--tacho-column", help="Run-up: CSV/TSV column with a tacho pulse signal (replaces "
                               "--speed).")] = None,
    pulses_per_rev: Annotated[int, typer.Option(
        "--pulses-per-rev", help="Tacho pulses per roll revolution.")] = 1,
    speed_tolerance: Annotated[float, typer.Option(
        "--speed-tolerance", help="Fraction around --speed within which the shaft speed is "
                                  "estimated from the recording (0: take it as stated).")
    ] = 0.02,
    separation: Annotated[str, typer.Option(
        "--separation", help="Before the envelope: cepstral (prewhitening), none, or auto "
                             "(none for a millvib simulation file, else cepstral).")
    ] = "auto",
) -> None:
    """Find the bearing's fault lines in a vibration recording and say which race is hit."""
    from millvib.diagnosis.pipeline import analyze_recording, natural_frequencies
    from millvib.diagnosis.settings import AnalysisSettings
    from millvib.diagnosis.signals import check_channel_format, read_recording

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
    for name, flag in ((speed_column, "--speed-column"), (tacho_column, "--tacho-column")):
        if name is not None:
            check_channel_format(signal, name, flag)
    rec = read_recording(signal, column=column, fs_hz=fs, scale=scale, skip_columns=extra,
                         units=units, quantity=quantity, max_samples=max_samples, names=FLAGS)
    bearing = mill = natural = None
    if config is not None:
        params, _ = load(config)
        bearing, mill = params.bearing, params.mill
        natural = natural_frequencies(mill, bearing)
    if band is not None and band[0] >= band[1]:
        raise MillvibError(f"--band = {band[0]:g} {band[1]:g}: LO must be below HI [Hz]")
    settings = AnalysisSettings(band=band, harmonics=harmonics, slip=slip,
                                components=None if comps is None else tuple(comps),
                                speed_tolerance=speed_tolerance, separation=separation)
    if extra:
        _runup(signal, rec, speed_column, tacho_column, pulses_per_rev, bearing=bearing,
               natural=natural, quantity=quantity, settings=settings, out_file=out_file,
               plot=plot, json=json)
        return
    with one_line_warnings():
        result = analyze_recording(rec, speed, settings, bearing=bearing, mill=mill,
                                   natural_frequencies_hz=natural, quantity=quantity,
                                   names=FLAGS)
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
           settings: Any, out_file: Path | None,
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
            rec.values, rec.fs_hz, speed_rpm, settings, bearing=bearing,
            natural_frequencies_hz=natural,
            quantity=quantity or rec.quantity or "acceleration", source=rec.source,
            names={**FLAGS, "speed_rpm": flag})
    ds = result.to_xarray()
    if out_file is not None:
        from millvib.io import write_dataset

        write_dataset(ds, out_file)
    if plot is not None:
        from millvib.io import save_figure
        from millvib.plotting.dataset import figure_of_dataset

        save_figure(figure_of_dataset(ds), plot)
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
                    "against the local median floor; fundamentals, harmonics that reach the "
                    "threshold and those a shaft order explains, all in --json)",
              caption=f"amplitude: {d['amplitude_method']}")
    for col in ("line", "k", "spectrum", "expected order", "found order", "amplitude",
                "SNR dB", "threshold dB", ""):
        t.add_column(col, justify="left" if col in ("line", "spectrum", "") else "right")
    shaft = []
    for o in d["orders"]:
        explained = o["shaft_order"] is not None and o["snr_db"] >= o["threshold_db"]
        if explained:
            shaft.append(o)
        if not (o["detected"] or o["harmonic"] == 1 or explained):
            continue
        mark = "*" if o["detected"] else (f"= shaft order {o['shaft_order']}"
                                          if o["shaft_order"] is not None else "")
        t.add_row(o["name"], str(o["harmonic"]), o["spectrum"], f"{o['expected_order']:.3f}",
                  f"{o['order']:.3f}", f"{o['amplitude']:.3g}", f"{o['snr_db']:.1f}",
                  f"{o['threshold_db']:.1f}", mark)
    out.print(t)
    if shaft:
        out.print("not counted, indistinguishable from a shaft order: " + ", ".join(
            f"{_line_label(o['name'], o['harmonic'])} {o['spectrum']} ({o['shaft_order']}x "
            "f_axis)" for o in shaft), markup=False)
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
    if d["speed_source"] != "stated":
        out.print(f"shaft speed from the recording ({d['speed_source']}): "
                  f"{d['speed_rpm_estimated']:.5g} r/min", markup=False)
    v = Table(title="Grade per component (decided in the squared envelope spectrum)")
    for col in ("component", "line", "Hz", "grade", "harmonics: SNR dB", "sidebands",
                "direct", "why"):
        v.add_column(col)
    lf = d["line_frequencies_hz"]
    for c in d["components"]:
        snr = ", ".join(f"{k}: {x:.0f}" for k, x in c["harmonics_snr_db"].items()) or "-"
        why = c["reason"]
        if c["excluded"] and c["grade"] != "not found":
            why += "; not counted: " + "; ".join(f"{k}: {w}" for k, w in c["excluded"].items())
        v.add_row(c["component"], c["line"], f"{lf[c['line']]:.2f}", c["grade"], snr,
                  str(c["sidebands"]), ",".join(map(str, c["direct_harmonics"])) or "-", why)
    out.print(v)
    t = Table(title=f"Every fundamental and each harmonic that reaches the threshold (SNR of "
                    f"the peak bin against the local median floor; window "
                    f"+/-{100 * d['slip']:g} % + 1 bin; all in --json)",
              caption=f"amplitude: {d['amplitude_method']}")
    for col in ("line", "k", "spectrum", "expected Hz", "found Hz", "amplitude", "SNR dB",
                "threshold dB", ""):
        t.add_column(col, justify="left" if col in ("line", "spectrum") else "right")
    for ln in d["lines"]:
        if not (ln["detected"] or ln["harmonic"] == 1):
            continue
        # A window without a local maximum (e.g. on a line's flank) found no peak.
        peak = ln["amplitude"] > 0
        t.add_row(ln["name"], str(ln["harmonic"]), ln["spectrum"], f"{ln['expected_hz']:.2f}",
                  f"{ln['frequency_hz']:.2f}" if peak else "no peak",
                  f"{ln['amplitude']:.3g}" if peak else "-",
                  f"{ln['snr_db']:.1f}" if peak else "-",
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
    _print_resonance(d["resonance"], float(d["speed_rpm_estimated"] or d["speed_rpm"]))
    prob = f"; probable: {', '.join(d['probable'])}" if d["probable"] else ""
    out.print(f"detected: {', '.join(d['detected']) or 'none'}{prob} (rule: {d['rule']})",
              markup=False)
    for note in d["notes"]:
        out.print(f"note: {note}", markup=False)


#: Rows of the resonance-speed table beyond those of the harmonics found (all in --json).
RESONANCE_ROWS = 12


def _line_label(name: str, harmonic: int) -> str:
    """``3xBPFO``; ``3x(2xBSF)`` for a line whose name is itself a multiple."""
    return f"{harmonic}x({name})" if "x" in name else f"{harmonic}x{name}"


def near_lines_text(lines: list[dict[str, Any]]) -> str:
    """The detected harmonics near a natural frequency, each once, with the spectra that
    show it: ``2xBPFO (394.7 Hz, f2; direct, envelope)``."""
    grouped: dict[tuple[str, int, str], list[dict[str, Any]]] = {}
    for x in lines:
        if x["near"]:
            grouped.setdefault((x["name"], x["harmonic"], x["mode"]), []).append(x)
    parts = []
    for (name, k, mode), xs in grouped.items():
        spectra = ", ".join(dict.fromkeys(x["spectrum"] for x in xs))
        parts.append(f"{_line_label(name, k)} ({xs[0]['frequency_hz']:.1f} Hz, {mode}; "
                     f"{spectra})")
    return ", ".join(parts) or "none"


def resonance_rows(resonance: dict[str, Any], speed_rpm: float,
                   limit: int = RESONANCE_ROWS) -> tuple[list[dict[str, Any]], int]:
    """The resonance-risk speeds to print, and how many are left out: first every speed at
    which a harmonic found in the recording (of a detected race line) meets a natural
    frequency, nearest the running ``speed_rpm`` first, then the other harmonics' speeds,
    nearest first, until ``limit`` rows. Each row gains ``found`` (the spectra that show the
    harmonic, empty if none) and ``near`` (the harmonic lies near that natural frequency
    now)."""
    found: dict[tuple[str, int], list[str]] = {}
    near: set[tuple[str, int, str]] = set()
    for x in resonance["lines"]:
        found.setdefault((x["name"], x["harmonic"]), []).append(x["spectrum"])
        if x["near"]:
            near.add((x["name"], x["harmonic"], x["mode"]))
    rows = [{**x, "found": list(dict.fromkeys(found.get((x["source"], x["harmonic"]), []))),
             "near": (x["source"], x["harmonic"], x["mode"]) in near}
            for x in resonance["speeds"]]
    rows.sort(key=lambda x: (not x["near"], not x["found"],
                             abs(x["speed_rpm"] - speed_rpm)))
    shown = max(limit, sum(1 for x in rows if x["found"]))
    return rows[:shown], max(0, len(rows) - shown)


def _print_resonance(r: dict[str, Any], speed_rpm: float) -> None:
    nat = ", ".join(f"{f:.1f}" for f in r["natural_frequencies_hz"])
    out.print(f"natural frequencies: {nat} Hz; detected lines within "
              f"{100 * r['near_relative']:g} % of one: {near_lines_text(r['lines'])}",
              markup=False)
    if not r["speeds"]:
        return
    rows, more = resonance_rows(r, speed_rpm)
    t = Table(title=f"Speeds where a harmonic of a detected race line meets f1 or f2: those "
                    f"found in this recording first, then the nearest to {speed_rpm:g} r/min",
              caption=(f"{more} more such speeds, of harmonics not found here: all in --json"
                       if more else None))
    for col in ("speed r/min", "line", "meets", "Hz", "vs now %", "found in"):
        t.add_column(col, justify="left" if col in ("line", "meets", "found in") else "right")
    for x in rows:
        t.add_row(f"{x['speed_rpm']:.0f}", _line_label(x["source"], x["harmonic"]), x["mode"],
                  f"{x['frequency_hz']:.1f}",
                  f"{100 * (x['speed_rpm'] / speed_rpm - 1):+.1f}",
                  (", ".join(x["found"]) + (" (near now)" if x["near"] else ""))
                  if x["found"] else "-")
    out.print(t)
