"""The typer application, its error handling and helpers shared by the commands.

Every user error ends as one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import typer
from pydantic import ValidationError
from rich.console import Console

from millvib.errors import MillvibError, format_validation_error

# Recent typer releases carry their own copy of click; older ones use click itself.
try:
    from typer._click import exceptions as _click_exceptions
except ImportError:  # pragma: no cover - depends on the installed typer
    from click import exceptions as _click_exceptions  # type: ignore[no-redef]

_UsageError: type[Exception] = _click_exceptions.UsageError
_NoArgsIsHelp: type[Exception] = _click_exceptions.NoArgsIsHelpError
_Abort: type[BaseException] = getattr(_click_exceptions, "Abort", typer.Abort)
_Exit: type[BaseException] = getattr(_click_exceptions, "Exit", typer.Exit)

app = typer.Typer(
    name="millvib",
    help="Vertical vibration of a four-high strip mill with a compound work-roll bearing fault.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
config_app = typer.Typer(help="Write or check TOML configuration files.", no_args_is_help=True)
app.add_typer(config_app, name="config")

# Markup and emoji codes off: messages carry brackets ("[r/min]", "[mill]") and ranges
# such as "2300:100:10" that rich would otherwise turn into emoji.
out = Console(highlight=False, soft_wrap=True, markup=False, emoji=False)
err_console = Console(stderr=True, highlight=False, soft_wrap=True, markup=False, emoji=False)

T = TypeVar("T")


def build(cls: Callable[..., T], flags: dict[str, str], **values: Any) -> T:
    """Construct a parameter object; a validation error names the CLI flag (``flags`` maps
    field name to flag) instead of the field."""
    try:
        return cls(**values)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        field = str(first["loc"][0]) if first.get("loc") else ""
        prefix = ""
        if field in flags:
            # Report the flag in place of the field name.
            msg = format_validation_error(exc)
            raise MillvibError(flags[field] + msg[len(field):]) from None
        raise MillvibError(format_validation_error(exc, prefix)) from None


def replace(obj: T, flags: dict[str, str], **changes: Any) -> T:
    """``dataclasses.replace`` with flag-named validation errors."""
    fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    fields.update({k: v for k, v in changes.items() if v is not None})
    return build(type(obj), flags, **fields)


def emit_json(data: Any) -> None:
    """Print ``data`` as standard JSON; NaN and infinities (undefined indicators) become null."""
    sys.stdout.write(json.dumps(_finite(data), indent=2, default=_json_default,
                                allow_nan=False) + "\n")


def _finite(data: Any) -> Any:
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite(v) for v in data]
    return data


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Show Python warnings raised inside as one ``warning:`` line each."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        err_console.print(f"warning: {w.message}")


def check_writable(path: Path | None, option: str, figure: bool = False) -> None:
    """Refuse an unwritable output path, or one of the wrong format, before computing."""
    from millvib.io import FIGURE_SUFFIXES, SUFFIXES, check_output_path

    if path is not None:
        check_output_path(path, option, FIGURE_SUFFIXES if figure else SUFFIXES)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``millvib`` console script; returns the exit status."""
    try:
        rv = app(args=list(argv) if argv is not None else None, prog_name="millvib",
                 standalone_mode=False)
    except _NoArgsIsHelp as exc:
        out.print(exc.format_message(), markup=False)  # type: ignore[attr-defined]
        return 0
    except _UsageError as exc:
        ctx = getattr(exc, "ctx", None)
        name = ctx.command_path if ctx is not None else "millvib"
        message = " ".join(exc.format_message().split())  # type: ignore[attr-defined]
        err_console.print(f"error: {message} (see '{name} --help')")
        return 2
    except (typer.Abort, _Abort, KeyboardInterrupt):
        err_console.print("error: interrupted; finished work was kept")
        return 130
    except (typer.Exit, _Exit) as exc:
        return int(getattr(exc, "exit_code", 1))
    except MillvibError as exc:
        err_console.print(f"error: {exc}")
        return 2
    except ValidationError as exc:
        err_console.print(f"error: {format_validation_error(exc)}")
        return 2
    except OSError as exc:
        err_console.print(f"error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "))
        return 2
    return rv if isinstance(rv, int) else 0
