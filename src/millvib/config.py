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
    AREA_KEYS,
    ASPECT_LIMIT,
    INNER_AXIAL_PER_K_MM,
    INNER_CIRCUMFERENTIAL_PER_K_MM,
    PRESETS,
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
    declarations,
    declared,
)


def _key_docs() -> dict[str, dict[str, str]]:
    """The meaning of every config key, in template order, from the fields' declarations:
    ``[mill]`` and ``[bearing]`` their fields, ``[fault]`` a preset, the pit sizes and the
    area form, ``[run]`` the operating point, the formulation, the backend and the solver
    settings."""
    table = declarations()

    def section(name: str, skip: tuple[str, ...] = ()) -> dict[str, str]:
        return {d.name: d.description for d in table.values()
                if d.section == name and d.name not in skip}

    settings = section("settings")
    return {
        "mill": section("mill"),
        "bearing": section("bearing"),
        "fault": {"severity": f"preset: {', '.join(PRESETS)}; keys below override it",
                  **section("fault", skip=("label",)),
                  **{key: doc for key, (doc, _) in AREA_KEYS.items()}},
        "run": {**section("operation"), "formulation": table["formulation"].description,
                "backend": settings.pop("backend"), **settings},
    }


#: One line of documentation for every key of the config, in template order.
KEY_DOCS: dict[str, dict[str, str]] = _key_docs()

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
        message = format_validation_error(exc, prefix=section)
        raise ConfigError(message, key=message.split(" ", 1)[0].rstrip(":")) from None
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
        raise ConfigError(f"{section}.{exc}", key=f"{section}.severity") from None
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


def parameter_ranges() -> list[tuple[str, str, str, str]]:
    """(key, default, allowed values, meaning) of every config key, in template order: the
    bounds and meaning from each field's declaration; the fault keys add the cross-checks
    against the bearing."""
    rows: list[tuple[str, str, str, str]] = []
    for section, docs in KEY_DOCS.items():
        for key, doc in docs.items():
            if section == "fault":
                allowed, default = _fault_range(key)
            else:
                d = declared(f"{section}.{key}")
                default = "not set" if d.default is None else _toml_value(d.default)
                allowed = d.allowed()
            rows.append((f"{section}.{key}", default, allowed, doc))
    return rows


#: The fault keys' cross-checks against the bearing, after the declared lower bound.
_FAULT_CROSS = {"outer_width_mm": "< roller_diameter_mm",
                "inner_axial_mm": "<= roller_length_mm / 2",
                "inner_circumferential_mm": "< outer_race_diameter_mm / 2"}


def _fault_range(key: str) -> tuple[str, str]:
    """(allowed, default) of a ``[fault]`` key."""
    if key == "severity":
        return f"one of {', '.join(PRESETS)}", '"de1"'
    if key in _FAULT_CROSS:
        lo, hi = declared(f"fault.{key}").bounds()
        default = getattr(CompoundFault.preset("de1"), key)
        return f"finite number {lo}, {_FAULT_CROSS[key]}, {hi}", f"{default!r} (de1)"
    if key == "inner_area_mm2":
        return ("finite number >= 0, <= pi * a_max * a_max / aspect with a_max = "
                "min(roller_length_mm / 2, aspect * outer_race_diameter_mm / 2) (not "
                "with the semi-axes)", "not set")
    return (f"finite number > 0, < {_toml_value(ASPECT_LIMIT)} (only with inner_area_mm2)",
            "2.5/3.5")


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
