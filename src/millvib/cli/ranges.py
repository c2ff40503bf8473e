"""Command-line text of sweep grids: ``START:STOP:STEP`` ranges, lists, severity ranges.

Values are computed exactly in decimal arithmetic (``"10:14:0.5"`` gives 10.0, 10.5, ...,
14.0). Malformed text raises a one-line :class:`~millvib.errors.MillvibError` naming the flag
the user wrote. :func:`flag_names` turns a library error that names a parameter
(``speed_rpm``) into one that names the flag (``--speeds``).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from decimal import Decimal, InvalidOperation
from typing import Any

from millvib.errors import MillvibError
from millvib.parameters import PRESETS, CompoundFault, parse_fault_text

# The sweep package (numpy, xarray) loads when a grid is parsed, not when the command line
# starts: the functions below import what they use from it.

_RANGE_FORMS = ("START:STOP:STEP or START:STOP (STOP included, START <= STOP, STEP > 0, "
                "default 1), "
                "a single value, or a comma-separated list of these")
_SEVERITY_FORMS = (f"presets {', '.join(PRESETS)}; ranges of one series such as de1:de6, "
                   "in1:in6 or de1:de6:2; explicit sizes OUTER/A/B in mm (outer pit width, "
                   "inner semi-axes along the roller and the raceway), e.g. 2/2.5/3.5; or a "
                   "comma-separated list of these")


def _refuse(flag: str, text: str, why: str, allowed: str) -> MillvibError:
    return MillvibError(f"{flag} = {text!r}: {why}; allowed: {allowed}")


def _number(part: str, flag: str, text: str, allowed: str) -> Decimal:
    try:
        value = Decimal(part.strip())
    except InvalidOperation:
        raise _refuse(flag, text, f"{part.strip()!r} is not a number", allowed) from None
    if not value.is_finite():
        raise _refuse(flag, text, f"{part.strip()!r} is not a finite number", allowed)
    return value


def _decimal_range(item: str, flag: str, text: str, allowed: str) -> list[Decimal]:
    parts = item.split(":")
    if len(parts) > 3:
        raise _refuse(flag, text, f"{item!r} has more than two ':'", allowed)
    nums = [_number(p, flag, text, allowed) for p in parts]
    if len(nums) == 1:
        return nums
    start, stop = nums[0], nums[1]
    step = nums[2] if len(nums) == 3 else Decimal(1)
    if step <= 0:
        raise _refuse(flag, text, f"step {parts[2].strip()} must be > 0", allowed)
    if stop < start:
        raise _refuse(flag, text, f"stop {parts[1].strip()} is below start {parts[0].strip()}",
                      allowed)
    count = int((stop - start) / step) + 1
    from millvib.sweep import MAX_AXIS_VALUES

    if count > MAX_AXIS_VALUES:
        raise _refuse(flag, text, f"{count} values, more than {MAX_AXIS_VALUES}", allowed)
    return [start + k * step for k in range(count)]


def _items(text: str, flag: str, allowed: str) -> list[str]:
    if not text.strip():
        raise _refuse(flag, text, "empty", allowed)
    items = [item.strip() for item in text.split(",")]
    if any(not item for item in items):
        raise _refuse(flag, text, "empty item in the list", allowed)
    return items


def _no_repeats(values: Sequence[Any], shown: Sequence[str], flag: str, text: str,
                allowed: str) -> None:
    seen: set[Any] = set()
    for value, name in zip(values, shown, strict=True):
        if value in seen:
            raise _refuse(flag, text, f"{name} appears twice", allowed)
        seen.add(value)
    from millvib.sweep import MAX_AXIS_VALUES

    if len(values) > MAX_AXIS_VALUES:
        raise _refuse(flag, text, f"{len(values)} values, more than {MAX_AXIS_VALUES}", allowed)


def parse_range(text: str, flag: str = "--values", integer: bool = False,
                example: str = "100:2300:10") -> tuple[float, ...] | tuple[int, ...]:
    """Values from ``"start:stop:step"`` (stop included), ``"start:stop"`` (step 1), a single
    value, or a comma-separated list of these, computed exactly in decimal arithmetic.
    ``integer`` refuses non-integers. Malformed text raises a one-line
    :class:`MillvibError` naming ``flag``."""
    kind = "integers" if integer else "numbers"
    allowed = f"{kind} as {_RANGE_FORMS}, e.g. {example}"
    values: list[Decimal] = []
    for item in _items(text, flag, allowed):
        values.extend(_decimal_range(item, flag, text, allowed))
    if integer:
        for v in values:
            if v != v.to_integral_value():
                raise _refuse(flag, text, f"{v} is not an integer", allowed)
        ints = tuple(int(v) for v in values)
        _no_repeats(ints, [str(v) for v in ints], flag, text, allowed)
        return ints
    floats = tuple(float(v) for v in values)
    _no_repeats(floats, [f"{v:g}" for v in floats], flag, text, allowed)
    return floats


def _level(name: str, flag: str, text: str) -> tuple[str, int]:
    from millvib.sweep.spec import preset_level

    level = preset_level(name)
    if level is None:
        raise _refuse(flag, text, f"unknown severity {name.strip()!r}", _SEVERITY_FORMS)
    return level


def _one_fault(item: str, flag: str, text: str) -> CompoundFault:
    return parse_fault_text(item, flag, shown=text, allowed=_SEVERITY_FORMS, name_item=True)


def parse_severities(text: str, flag: str = "--severities") -> tuple[CompoundFault, ...]:
    """Faults from presets (``"de3"``), ranges within one series (``"de1:de6"``,
    ``"in2:in6:2"``), explicit sizes ``"OUTER/A/B"`` [mm], or a comma-separated list of these.
    Each fault's label is its preset name or its sizes; labels must not repeat."""
    from millvib.sweep import fault_label

    faults: list[CompoundFault] = []
    for item in _items(text, flag, _SEVERITY_FORMS):
        parts = item.split(":")
        if "/" in item or len(parts) == 1:
            faults.append(_one_fault(item, flag, text))
            continue
        if len(parts) > 3:
            raise _refuse(flag, text, f"{item!r} has more than two ':'", _SEVERITY_FORMS)
        series, first = _level(parts[0], flag, text)
        series_stop, last = _level(parts[1], flag, text)
        if series_stop != series:
            raise _refuse(flag, text, f"{item!r} mixes the {series} and {series_stop} series",
                          _SEVERITY_FORMS)
        step = 1
        if len(parts) == 3:
            step_text = parts[2].strip()
            if not step_text.isdigit() or int(step_text) <= 0:
                raise _refuse(flag, text, f"step {step_text!r} must be an integer > 0",
                              _SEVERITY_FORMS)
            step = int(step_text)
        if last < first:
            raise _refuse(flag, text, f"stop {parts[1].strip()} is below start "
                          f"{parts[0].strip()}", _SEVERITY_FORMS)
        faults.extend(CompoundFault.preset(f"{series}{k}") for k in range(first, last + 1, step))
    labels = [fault_label(f) for f in faults]
    _no_repeats(labels, labels, flag, text, _SEVERITY_FORMS)
    return tuple(faults)


#: The flag of each sweep parameter and argument, for the sweep commands' messages.
SWEEP_FLAGS: dict[str, str] = {
    "speed_rpm": "--speeds",
    "severity": "--severities",
    "rollers": "--rollers",
    "contact_angle_deg": "--angles",
    "max_frequency_hz": "--max-frequency",
    "max_points": "--max-points",
    "max_steps": "--max-steps",
    "max_memory_bytes": "--max-memory",
    "out": "--out",
    "scheduler": "--scheduler",
    "scheduler_file": "--scheduler-file",
    "dask_timeout_s": "--dask-timeout",
}


def with_flags(message: str, flags: Mapping[str, str]) -> str:
    """``message`` with a leading parameter name, and the name of a limit it says to raise,
    replaced by its flag."""
    for name, flag in sorted(flags.items(), key=lambda kv: -len(kv[0])):
        if message.startswith(name + " ") or message.startswith(name + ":"):
            message = flag + message[len(name):]
        message = message.replace(f"raise {name} ", f"raise {flag} ")
    return message


@contextmanager
def flag_names(flags: Mapping[str, str] = SWEEP_FLAGS) -> Iterator[None]:
    """Re-raise a library MillvibError with parameter names replaced by their flags."""
    try:
        yield
    except MillvibError as exc:
        text = str(exc)
        new = with_flags(text, flags)
        if new == text:
            raise
        raise MillvibError(new) from None
