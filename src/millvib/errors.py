"""Errors that millvib reports to its users as one line."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # only for annotations: importing errors stays cheap
    from pydantic import ValidationError


class MillvibError(ValueError):
    """Bad input or an impossible request; the message is one line meant for the user."""


class ConfigError(MillvibError):
    """A configuration file or value that cannot be used."""


class IntegrationError(MillvibError):
    """The integration produced a non-finite state."""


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
    else:
        line = f"{loc}: {msg}" if loc else msg
    if len(errors) > 1:
        line += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return line
