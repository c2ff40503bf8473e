"""Errors that millvib reports to its users as one line."""

from __future__ import annotations

import math
import numbers
import operator
import re
import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # only for annotations: importing errors stays cheap
    from pydantic import ValidationError


class MillvibError(ValueError):
    """Bad input or an impossible request; the message is one line meant for the user.

    ``key`` names the parameter, config key or flag the message is about (the message starts
    with it), where there is one: ``MillvibError("severity = 'de9': ...", key="severity")``.
    The command line shows the error with its flag in place of the key
    (:meth:`named`, :data:`millvib.cli.flags.FLAGS`).
    """

    key: str | None = None

    def __init__(self, *args: object, key: str | None = None) -> None:
        super().__init__(*args)
        if key is not None:
            self.key = key  # in __dict__, so that it survives pickling

    def named(self, names: Mapping[str, str]) -> str:
        """The message with its leading key replaced by ``names[key]`` (a flag of the command
        line, say); unchanged where there is no key, ``names`` has no such key or the
        message does not begin with it."""
        text = str(self)
        name = None if self.key is None else names.get(self.key)
        if name is None or self.key is None or not re.match(
                rf"{re.escape(self.key)}(?![\w.-])", text):
            return text
        return name + text[len(self.key):]


class ParameterError(MillvibError):
    """A bad value of one parameter of the Python API; ``key`` (required here) is that
    parameter's name (``"harmonics"``, ``"fs"``, ``"column"``), which the message names as the
    caller wrote it."""

    key: str

    def __init__(self, message: str, key: str) -> None:
        super().__init__(message, key=key)

    def __reduce__(self) -> tuple[Any, ...]:  # picklable (dask workers send errors back)
        return (type(self), (str(self), self.key))


class Names(dict[str, str]):
    """What error messages call each argument: a mapping key -> name (the command line's
    :data:`millvib.cli.flags.FLAGS`), each key not in it named as itself."""

    def __init__(self, names: Mapping[str, str] | None = None) -> None:
        super().__init__(names or {})

    def __missing__(self, key: str) -> str:
        return key


class ConfigError(MillvibError):
    """A configuration file or value that cannot be used."""


class IntegrationError(MillvibError):
    """The integration produced a non-finite state; in a batch, ``run_index`` is the run's
    position in it."""

    run_index: int | None = None


class MillvibWarning(UserWarning):
    """A run that finished but whose result needs a caveat; the message says why."""


class ShortWindowWarning(MillvibWarning):
    """The steady window is shorter than one period of the slowest fault line, so the
    spectrum cannot separate the fault lines."""


class NoMotionWarning(MillvibWarning):
    """The bearing carries no load (no preload), so the mill stays at rest."""


class ResolutionWarning(MillvibWarning):
    """A user time step coarser than the resolution rule asks for."""


# --- argument guards of the public API: TypeError/ValueError naming the argument


def require_type(value: object, cls: type, name: str, what: str) -> None:
    if not isinstance(value, cls):
        shown = repr(value) if isinstance(value, str | int | float) else type(value).__name__
        raise TypeError(f"{name}: expected {what}, got {shown}")


def is_int(value: object) -> bool:
    """Whether ``value`` is an integer: a Python int or a numpy integer scalar, not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np_bool())


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number: an int, a float or a numpy integer or floating
    scalar (``np.float32(5)``), not a bool, a string or an array."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np_bool())


def np_bool() -> type:
    """numpy's bool scalar type (or bool when numpy is not imported: nothing else is one)."""
    np = sys.modules.get("numpy")
    return bool if np is None else np.bool_


def as_int(value: object, name: str, what: str = "an integer") -> int:
    """``value`` as a Python int (numpy integer scalars accepted); a TypeError naming
    ``name`` for anything else (a bool, a float, a string)."""
    if not is_int(value):
        raise TypeError(f"{name}: expected {what}, got {_shown(value)}")
    return operator.index(value)  # type: ignore[arg-type]


def as_real(value: object, name: str, what: str = "a number") -> float:
    """``value`` as a Python float (numpy scalars accepted); a TypeError naming ``name`` for
    anything else (a bool, a string, an array, None)."""
    if not is_real(value):
        raise TypeError(f"{name}: expected {what}, got {_shown(value)}")
    return float(value)  # type: ignore[arg-type]


def _shown(value: object) -> str:
    return (repr(value) if isinstance(value, str | int | float | bool) and len(repr(value)) < 60
            else type(value).__name__)


def require_count(count: object, name: str) -> int:
    count = as_int(count, name, "an integer >= 0")
    if count < 0:
        raise ValueError(f"{name} = {count}: must be an integer >= 0")
    return count


def require_frequency(value: object, name: str, optional: bool = True) -> None:
    if value is None and optional:
        return
    v = as_real(value, name, "a frequency [Hz] (a number > 0)")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {v!r}: must be a finite frequency > 0 [Hz]")


def _describe_input(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """Turn a pydantic ValidationError into one line: ``field = value: what is allowed``.

    Only the first error is reported (the one the user must fix first); a count of the
    others is appended.
    """
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = ".".join(str(part) for part in first.get("loc", ()) if part != "__root__")
    if prefix:
        loc = f"{prefix}.{loc}" if loc else prefix
    msg = str(first.get("msg", "invalid value"))
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    kind = first.get("type", "")
    if kind == "unexpected_keyword_argument" or kind == "extra_forbidden":
        line = f"{loc}: unknown key (not a setting of this section)"
    elif kind == "missing":
        line = f"{loc}: required but not given"
    elif "input" in first and kind not in ("value_error", "assertion_error"):
        line = f"{loc} = {_describe_input(first['input'])}: {msg.lower()}"
    elif loc == prefix and prefix and re.match(r"[a-z_0-9]+( = |: )", msg):
        line = f"{prefix}.{msg}"  # a cross-check naming its field: section.field = ...
    else:
        line = f"{loc}: {msg}" if loc else msg
    if len(errors) > 1:
        line += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return line
