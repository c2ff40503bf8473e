"""TOML configuration <-> parameter objects.

A config has four sections, all optional: ``[mill]`` (Table 1), ``[bearing]`` (Table 2),
``[fault]`` (a preset and/or explicit pit sizes) and ``[run]`` (operating point, formulation
and solver settings). Keys are the parameter field names, which carry their unit where it is
not SI, so no unit conversion happens anywhere. Unknown sections and keys, wrong types and
out-of-range values are refused with one line naming the key.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from millvib.errors import ConfigError, MillvibError, format_validation_error
from millvib.parameters import (
    INNER_AXIAL_PER_K_MM,
    INNER_CIRCUMFERENTIAL_PER_K_MM,
    PRESETS,
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
)

#: One line of documentation for every key of the config, in template order.
KEY_DOCS: dict[str, dict[str, str]] = {
    "mill": {
        "m1": "back-up roll equivalent mass [kg]",
        "m2": "work roll + bearing inner ring equivalent mass [kg]",
        "m3": "bearing outer ring + chock equivalent mass [kg]",
        "k0": "work roll - strip stiffness [N/m]",
        "k1": "back-up roll - frame stiffness [N/m]",
        "k2": "back-up roll - work roll stiffness [N/m]",
        "k3": "chock - frame stiffness [N/m]",
        "c1": "back-up roll - frame damping [N*s/m]",
        "c2": "back-up roll - work roll damping [N*s/m]",
        "c3": "chock - frame damping [N*s/m]",
    },
    "bearing": {
        "outer_diameter_mm": "bearing outer diameter do [mm]",
        "bore_diameter_mm": "bearing bore di [mm]",
        "outer_race_diameter_mm": "outer raceway mean diameter D0 [mm]",
        "roller_diameter_mm": "roller mean diameter Db [mm]",
        "roller_length_mm": "effective roller length Le [mm]",
        "rollers": "number of rollers Z per row (integer >= 3)",
        "contact_angle_deg": "contact angle alpha [deg], 0 <= alpha < 45 (13 deg 8' 21\")",
        "pitch_diameter_mm": "pitch diameter dm [mm]; leave out for (do + di)/2",
        "rows": "roller rows acting in parallel (the factor 8 of eq. 21)",
        "stiffness_coefficient": "line-contact stiffness constant of eq. (9)",
    },
    "fault": {
        "severity": f"preset: {', '.join(PRESETS)}; keys below override it",
        "outer_width_mm": "outer pit width b [mm] (0: no outer pit)",
        "inner_axial_mm": "inner pit semi-axis a along the roller [mm]",
        "inner_circumferential_mm": "inner pit semi-axis b along the raceway [mm]",
        "inner_area_mm2": "inner pit area S [mm^2], instead of the two semi-axes",
        "inner_aspect": "a/b used with inner_area_mm2 (default 2.5/3.5)",
    },
    "run": {
        "speed_rpm": "roll speed n [r/min]",
        "preload_y0_mm": "initial horizontal contact deformation y0 of eq. (20) [mm]",
        "preload_z0_mm": "initial axial contact deformation z0 of eq. (20) [mm]",
        "inner_fault_start_deg": "inner pit angle at t = 0 from 3 o'clock [deg]",
        "formulation": "contact model of eq. (20): \"paper\" (as printed) or \"consistent\"",
        "backend": "\"reference\" (readable numpy) or \"fast\" (compiled)",
        "dt_s": "time step [s]; leave out for the resolution rule",
        "duration_s": "total simulated time from rest [s]; leave out for settle + window",
        "settle_s": "initial time discarded before analysis [s]; leave out for the "
                    "operating-point rule (0.3 s without a static load)",
        "steps_per_event": "resolution rule: at least N steps per fault passage (a fixed "
                           "step: 2N)",
        "steps_per_period": "resolution rule: at least N steps per highest natural period "
                            "(a fixed step: 2N steps)",
        "min_window_s": "shortest steady window when duration_s is not given [s]",
        "min_window_revolutions": "... and at least this many roll revolutions",
        "max_steps": "refuse a run of more RK4 steps than this (work limit)",
        "max_memory_mb": "refuse a run whose stored time series needs more [MiB]",
        "sample_rate_hz": "simulated accelerometer: output samples a second [Hz]",
        "bandwidth_hz": "simulated accelerometer: band in which the output is faithful "
                        "(anti-alias filtered) [Hz], < sample_rate_hz/2",
    },
}

#: Example values shown (commented out) for keys whose default is "not set".
_EXAMPLES = {"pitch_diameter_mm": "805.0", "dt_s": "2e-5", "duration_s": "1.3",
             "settle_s": "0.3"}

_OPERATION_KEYS = {f.name for f in dataclasses.fields(Operation)}
_SETTINGS_KEYS = {f.name for f in dataclasses.fields(SolverSettings)}
_FAULT_SIZE_KEYS = ("outer_width_mm", "inner_axial_mm", "inner_circumferential_mm")


def _build(cls: Any, section: str, values: dict[str, Any]) -> Any:
    try:
        return cls(**values)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, prefix=section)) from None
    except TypeError as exc:  # pragma: no cover - pydantic reports unknown keys itself
        raise ConfigError(f"{section}: {exc}") from None


def fault_from_section(values: dict[str, Any], section: str = "fault",
                       bearing: BearingGeometry | None = None) -> CompoundFault:
    """Resolve a ``[fault]`` section: a preset, explicit sizes, or a preset with overrides.
    With ``bearing``, an inner pit given by its area is checked against it, so that an area
    too large is reported as ``inner_area_mm2`` (the key the user wrote)."""
    values = dict(values)
    unknown = set(values) - set(KEY_DOCS["fault"])
    if unknown:
        key = sorted(unknown)[0]
        raise ConfigError(f"{section}.{key}: unknown key; allowed: "
                          f"{', '.join(KEY_DOCS['fault'])}")
    severity = values.pop("severity", None)
    if severity is not None and not isinstance(severity, str):
        raise ConfigError(f"{section}.severity = {severity!r}: must be a string, one of "
                          f"{', '.join(PRESETS)}")
    try:
        base = CompoundFault.preset(severity) if severity is not None else CompoundFault()
    except MillvibError as exc:
        raise ConfigError(f"{section}.{exc}") from None
    area = values.pop("inner_area_mm2", None)
    aspect = values.pop("inner_aspect", None)
    if area is not None:
        if "inner_axial_mm" in values or "inner_circumferential_mm" in values:
            raise ConfigError(f"{section}.inner_area_mm2: give either the area or the two "
                              "semi-axes, not both")
        for key, v in (("inner_area_mm2", area), ("inner_aspect", aspect)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
                raise ConfigError(f"{section}.{key} = {v!r}: must be a number")
        outer = values.get("outer_width_mm", base.outer_width_mm)
        ratio = INNER_AXIAL_PER_K_MM / INNER_CIRCUMFERENTIAL_PER_K_MM if aspect is None else (
            float(aspect))
        try:
            fault = CompoundFault.from_area(outer, float(area), aspect=ratio)
        except ValidationError as exc:
            message = format_validation_error(exc, prefix=section)
            if message.startswith(f"{section}.inner_"):
                message = (f"{section}.inner_area_mm2 = {area!r}: gives inner semi-axes out of "
                           f"range ({message.split(':', 1)[1].strip()})")
            if bearing is not None:
                _check_area_fits(float(area), ratio, bearing, section)
            raise ConfigError(message) from None
        except MillvibError as exc:
            raise ConfigError(f"{section}.{exc}") from None
        if bearing is not None:
            _check_area_fits(float(area), ratio, bearing, section)
        return fault
    if aspect is not None:
        raise ConfigError(f"{section}.inner_aspect: only used together with inner_area_mm2")
    if not values:
        return base
    fields = {k: getattr(base, k) for k in _FAULT_SIZE_KEYS}
    fields.update(values)
    return _build(CompoundFault, section, fields)


def _check_area_fits(area: float, aspect: float, b: BearingGeometry, section: str) -> None:
    """Refuse an inner pit area [mm^2] (axis ratio ``aspect`` = a/b) that does not fit the
    bearing, naming ``inner_area_mm2`` and the largest area that fits."""
    # The pit must satisfy a <= Le/2 and b < D0/2 with a = aspect*b.
    b_max = min(b.roller_length_mm / (2 * aspect), b.outer_race_radius_mm)
    s_max = math.pi * aspect * b_max * b_max
    if area > s_max:
        semi = math.sqrt(area / (math.pi * aspect))
        raise ConfigError(
            f"{section}.inner_area_mm2 = {area:g}: an inner pit of that area (semi-axes "
            f"{aspect * semi:.4g} x {semi:.4g} mm at a/b = {aspect:.4g}) does not fit the "
            f"bearing (roller_length_mm = {b.roller_length_mm:g}, outer_race_diameter_mm = "
            f"{b.outer_race_diameter_mm:g}); allowed: <= {s_max:.6g} mm^2")


def parse_config(data: dict[str, Any], source: str = "config") -> tuple[Parameters, SolverSettings]:
    """Build parameters and settings from a parsed TOML document."""
    unknown = set(data) - set(KEY_DOCS)
    if unknown:
        name = sorted(unknown)[0]
        raise ConfigError(f"{source}: unknown section [{name}]; allowed: "
                          f"{', '.join('[' + s + ']' for s in KEY_DOCS)}")
    for name, section in data.items():
        if not isinstance(section, dict):
            raise ConfigError(f"{source}: {name} must be a [{name}] table")
    _check_depth(data, source)
    mill = _build(MillStructure, "mill", data.get("mill", {}))
    bearing = _build(BearingGeometry, "bearing", data.get("bearing", {}))
    fault = fault_from_section(data.get("fault", {}), bearing=bearing)
    run = dict(data.get("run", {}))
    formulation = run.pop("formulation", "paper")
    if formulation not in ("paper", "consistent"):
        raise ConfigError(f"run.formulation = {formulation!r}: allowed \"paper\" or "
                          "\"consistent\"")
    op_values = {k: v for k, v in run.items() if k in _OPERATION_KEYS}
    set_values = {k: v for k, v in run.items() if k in _SETTINGS_KEYS}
    unknown_run = set(run) - _OPERATION_KEYS - _SETTINGS_KEYS
    if unknown_run:
        key = sorted(unknown_run)[0]
        raise ConfigError(f"run.{key}: unknown key; allowed: {', '.join(KEY_DOCS['run'])}")
    operation = _build(Operation, "run", op_values)
    settings = _build(SolverSettings, "run", set_values)
    try:
        params = Parameters(mill=mill, bearing=bearing, fault=fault, operation=operation,
                            formulation=formulation)
    except ValidationError as exc:
        fault_keys = data.get("fault", {})
        message = format_validation_error(exc)
        written = _written_fault_key(message, fault_keys)
        raise ConfigError(written + message) from None
    return params, settings


def _written_fault_key(message: str, fault_keys: dict[str, Any]) -> str:
    """Prefix for a fault cross-check naming a key the user did not write: the preset they
    chose (``fault.severity = 'de6': ``), or nothing."""
    named = message.split(" ", 1)[0].removeprefix("fault.")
    if named in _FAULT_SIZE_KEYS and named not in fault_keys and "severity" in fault_keys:
        return f"fault.severity = {fault_keys['severity']!r} gives "
    return ""


#: Deepest nesting of tables and arrays a config may hold (a config has sections of values).
MAX_DEPTH = 8


def _check_depth(data: Any, source: str) -> None:
    """Refuse a document nested deeper than ``MAX_DEPTH`` (iteratively: no recursion)."""
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ConfigError(f"{source}: tables or arrays nested deeper than {MAX_DEPTH} "
                              "levels; a millvib config holds sections of plain values")
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)


def load_config(path: str | Path) -> tuple[Parameters, SolverSettings]:
    """Read and validate a TOML config file."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} is not a file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {str(p)!r} cannot be read: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: malformed TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{p}: tables or arrays nested too deeply to read (at most "
                          f"{MAX_DEPTH} levels)") from None
    return parse_config(data, source=str(p))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        if value != 0 and (abs(value) >= 1e6 or abs(value) < 1e-3):
            mantissa, exponent = f"{value:.15e}".split("e")
            return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
        text = repr(value)
        return text if any(ch in text for ch in ".en") else text + ".0"
    return str(value)


def config_template() -> str:
    """The complete default config (the paper's mill, de1 at 100 r/min), commented."""
    defaults: dict[str, dict[str, Any]] = {
        "mill": dataclasses.asdict(MillStructure()),
        "bearing": dataclasses.asdict(BearingGeometry()),
        "fault": {"severity": "de1"},
        "run": {**dataclasses.asdict(Operation()), "formulation": "paper",
                **dataclasses.asdict(SolverSettings())},
    }
    lines = [
        "# millvib configuration. Every key is optional; the defaults are the paper's mill",
        "# (Table 1), bearing (Table 2) and compound fault de1 (Table 3) at 100 r/min.",
        "# Units are SI unless the key name says otherwise (_mm, _deg, _rpm).",
    ]
    for section, docs in KEY_DOCS.items():
        lines += ["", f"[{section}]"]
        for key, doc in docs.items():
            value = defaults[section].get(key)
            if section == "fault" and key != "severity":
                example = getattr(CompoundFault.preset("de1"), key, None)
                if key == "inner_area_mm2":
                    example = round(CompoundFault.preset("de1").inner_area_mm2, 4)
                if key == "inner_aspect":
                    example = round(2.5 / 3.5, 6)
                lines.append(f"# {key} = {_toml_value(example)}  # {doc}")
            elif value is None:
                example = _EXAMPLES.get(key, "")
                lines.append(f"# {key} = {example}  # {doc}")
            else:
                lines.append(f"{key} = {_toml_value(value)}  # {doc}")
    return "\n".join(lines) + "\n"


def _bounds(info: Any) -> list[str]:
    """Human-readable bounds of a pydantic field (including inside ``X | None``)."""
    import typing

    import annotated_types as at

    found: list[str] = []
    metas = list(getattr(info, "metadata", []))
    for arg in typing.get_args(getattr(info, "annotation", None)):
        metas += list(getattr(arg, "metadata", []))
        for inner in typing.get_args(arg)[1:]:
            metas += list(getattr(inner, "metadata", []))
    for m in metas:
        for cls, sym, attr in ((at.Gt, ">", "gt"), (at.Ge, ">=", "ge"), (at.Lt, "<", "lt"),
                               (at.Le, "<=", "le")):
            if isinstance(m, cls):
                found.append(f"{sym} {getattr(m, attr):g}")
    return found


def parameter_ranges() -> list[tuple[str, str, str, str]]:
    """(key, default, allowed values, meaning) of every config key, in template order."""
    import typing

    classes: dict[str, list[Any]] = {
        "mill": [MillStructure], "bearing": [BearingGeometry],
        "run": [Operation, SolverSettings],
    }
    rows: list[tuple[str, str, str, str]] = []
    for section, docs in KEY_DOCS.items():
        for key, doc in docs.items():
            default, allowed = "", "finite number"
            for cls in classes.get(section, []):
                info = cls.__pydantic_fields__.get(key)
                if info is None:
                    continue
                default = "not set" if info.default is None else _toml_value(info.default)
                ann = info.annotation
                literal = [a for a in typing.get_args(ann)] if typing.get_origin(
                    ann) is typing.Literal else []
                if literal:
                    allowed = " or ".join(f'"{v}"' for v in literal)
                else:
                    kind = "integer" if ann is int else "finite number"
                    bounds = _bounds(info)
                    allowed = kind + (" " + ", ".join(bounds) if bounds else "")
                    if type(None) in typing.get_args(ann):
                        allowed += ", or not set"
            if section == "fault":
                allowed, default = _FAULT_RANGES[key]
            if key == "formulation":
                allowed, default = '"paper" or "consistent"', '"paper"'
            rows.append((f"{section}.{key}", default, allowed, doc))
    return rows


_FAULT_RANGES = {
    "severity": (f"one of {', '.join(PRESETS)}", '"de1"'),
    "outer_width_mm": ("finite number >= 0, < roller_diameter_mm, <= 1000", "1.0 (de1)"),
    "inner_axial_mm": ("finite number >= 0, <= roller_length_mm / 2, <= 1000", "2.5 (de1)"),
    "inner_circumferential_mm": ("finite number >= 0, < outer_race_diameter_mm / 2, <= 1000",
                                 "3.5 (de1)"),
    "inner_area_mm2": ("finite number >= 0, <= pi * a_max * a_max / aspect with a_max = "
                       "min(roller_length_mm / 2, aspect * outer_race_diameter_mm / 2) (not "
                       "with the semi-axes)", "not set"),
    "inner_aspect": ("finite number > 0, < 1e6 (only with inner_area_mm2)", "2.5/3.5"),
}


def ranges_markdown() -> str:
    """The table of every config key with its default and valid range (docs/parameters.md)."""
    lines = [
        "# millvib parameters: defaults and valid ranges",
        "",
        "Generated by `millvib config ranges`; a test keeps this file equal to its output.",
        "Values outside these ranges are refused with one line naming the key (exit status 2).",
        "Cross-checks: bore < pitch < outer raceway < outer diameter; roller diameter <",
        "(outer diameter - bore)/2 and < outer raceway radius; rollers * roller diameter <",
        "pi * pitch diameter; the pits fit the roller and raceway (fault keys); settle_s <",
        "duration_s. Before a run starts, its RK4 steps and the memory of its time series",
        "(88 bytes per sample) are estimated and the run is refused beyond `run.max_steps`",
        "or `run.max_memory_mb`; `millvib config check` applies the same limits.",
        "",
        "| key | default | allowed | meaning |",
        "|---|---|---|---|",
    ]
    for key, default, allowed, doc in parameter_ranges():
        lines.append(f"| `{key}` | {default} | {allowed} | {doc.replace('|', '/')} |")
    return "\n".join(lines) + "\n"
