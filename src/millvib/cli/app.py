"""The typer application, its error handling and helpers shared by the commands.

Every user error ends as one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console, ConsoleDimensions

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

#: Width of the output when it is not a terminal (a file, a pipe): tables are never cut.
UNBOUNDED_WIDTH = 10_000


class _Console(Console):
    """A rich console as wide as the terminal on a terminal and :data:`UNBOUNDED_WIDTH`
    otherwise, so that a table written to a file or a pipe keeps every column name and
    value whole (rich would squeeze it into 80 columns and cut cells to "amplitu...")."""

    @property
    def size(self) -> ConsoleDimensions:
        dims = super().size
        if self.is_terminal:
            return dims
        return ConsoleDimensions(max(dims.width, UNBOUNDED_WIDTH), dims.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        self._width, self._height = new_size


# Markup and emoji codes off: messages carry brackets ("[r/min]", "[mill]") and ranges
# such as "2300:100:10" that rich would otherwise turn into emoji.
out = _Console(highlight=False, soft_wrap=True, markup=False, emoji=False)
err_console = _Console(stderr=True, highlight=False, soft_wrap=True, markup=False,
                       emoji=False)


#: -1 with --quiet, 0 by default, 1 or more with -v / -vv.
_verbosity = [0]

#: Progress is printed as plain lines (for logs) every this many percent.
PLAIN_PROGRESS_STEP_PERCENT = 10


def verbosity() -> int:
    """-1 (``--quiet``), 0 (default) or the number of ``-v`` given."""
    return _verbosity[0]


def note(message: str, level: int = 0) -> None:
    """A note on stderr, shown at verbosity ``level`` and above (0: unless ``--quiet``)."""
    if _verbosity[0] >= level:
        err_console.print(message, markup=False)


def _show_version(value: bool) -> None:
    if value:
        from millvib.version import __version__

        out.print(f"millvib {__version__}", markup=False)
        raise typer.Exit(0)


@app.callback()
def _global_options(
    version: Annotated[bool, typer.Option(
        "--version", callback=_show_version, is_eager=True,
        help="Print the millvib version and exit.")] = False,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress and no notes on stderr; results, warnings and "
        "errors only.")] = False,
    verbose: Annotated[int, typer.Option(
        "--verbose", "-v", count=True, help="More detail on stderr (the run plan, timings).")
    ] = 0,
) -> None:
    """Vertical vibration of a four-high strip mill with a compound work-roll bearing fault."""
    if quiet and verbose:
        raise MillvibError("give either --quiet or --verbose, not both")
    _verbosity[0] = -1 if quiet else verbose


class ProgressDisplay:
    """Progress of one or more tasks on stderr.

    On a terminal: a rich bar per task. Otherwise (a log file, a pipe): one plain line per
    task each time it passes a multiple of :data:`PLAIN_PROGRESS_STEP_PERCENT`, e.g.
    ``simulating: 30% (2.1 s)``. With ``--quiet``: nothing.
    """

    def __init__(self, bar: Any | None, plain: bool,
                 step_percent: int = PLAIN_PROGRESS_STEP_PERCENT) -> None:
        self._bar = bar
        self._plain = plain
        self._step = step_percent
        self._start = time.perf_counter()

    def task(self, label: str) -> Callable[..., None]:
        """A callback ``update(done, total, detail="")`` for one task called ``label``."""
        if self._bar is not None:
            bar = self._bar
            ids: list[Any] = []

            def update_bar(done: float, total: float, detail: str = "") -> None:
                if not ids:  # created at the first update so that resumed work skews no ETA
                    ids.append(bar.add_task(label, total=total, completed=done,
                                            detail=detail))
                else:
                    bar.update(ids[0], total=total, completed=done, detail=detail)

            return update_bar
        if not self._plain:
            return lambda done, total, detail="": None
        printed = [-1]
        start = time.perf_counter()

        def update_plain(done: float, total: float, detail: str = "") -> None:
            percent = 100.0 * done / total if total else 100.0
            step = int(percent // self._step) * self._step
            if step <= printed[0]:
                return
            printed[0] = step
            extra = f", {detail}" if detail else ""
            err_console.print(f"{label}: {step}% ({time.perf_counter() - start:.1f} s{extra})",
                              markup=False)

        return update_plain

    def note(self, message: str, level: int = 0) -> None:
        """A note that does not break the bars."""
        if _verbosity[0] < level:
            return
        console = self._bar.console if self._bar is not None else err_console
        console.print(message, markup=False)

    def stop(self) -> None:
        """Remove the bars now (before a final message)."""
        if self._bar is not None:
            self._bar.stop()


@contextmanager
def progress_display(terminal: bool | None = None,
                     step_percent: int = PLAIN_PROGRESS_STEP_PERCENT
                     ) -> Iterator[ProgressDisplay]:
    """A :class:`ProgressDisplay` for the commands; ``terminal`` overrides the detection of
    whether stderr is a terminal; ``step_percent`` spaces the plain lines."""
    is_tty = err_console.is_terminal if terminal is None else terminal
    if _verbosity[0] < 0:
        yield ProgressDisplay(None, plain=False)
        return
    if not is_tty:
        yield ProgressDisplay(None, plain=True, step_percent=step_percent)
        return
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
               TextColumn("{task.fields[detail]}"), TimeElapsedColumn(), TextColumn("ETA"),
               TimeRemainingColumn())
    with Progress(*columns, console=err_console, transient=True) as bar:
        yield ProgressDisplay(bar, plain=False)


T = TypeVar("T")

#: Config keys (field names) the user set with a flag in this invocation, and that flag.
#: Every error message is rewritten to name the flag (:func:`name_flags`).
_typed_flags: dict[str, str] = {}


def name_flags(message: str) -> str:
    """``message`` with every config key the user gave as a flag replaced by that flag.

    ``settle_s``, ``run.settle_s`` and ``settings.settle_s`` all become ``--settle`` when the
    user typed ``--settle``; keys the user did not type are left as they are.
    """
    for key, flag in sorted(_typed_flags.items(), key=lambda kv: -len(kv[0])):
        message = re.sub(rf"(?<![\w.-])(?:[a-z_]+\.)?{re.escape(key)}\b", flag, message)
    return message


def build(cls: Callable[..., T], flags: dict[str, str], **values: Any) -> T:
    """Construct a parameter object; a validation error names the CLI flag (``flags`` maps
    field name to flag) instead of the field."""
    from pydantic import ValidationError

    _typed_flags.update(flags)
    try:
        return cls(**values)
    except ValidationError as exc:
        raise MillvibError(name_flags(format_validation_error(exc))) from None


def replace(obj: T, flags: dict[str, str], **changes: Any) -> T:
    """``dataclasses.replace`` with flag-named validation errors; ``None`` changes nothing.

    Only the fields actually changed count as typed: an error about a field that came from
    the config file keeps the config key's name.
    """
    fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    given = {k: v for k, v in changes.items() if v is not None}
    fields.update(given)
    return build(type(obj), {k: f for k, f in flags.items() if k in given}, **fields)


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


#: Input files of this invocation (flag -> path) that no output may be: every config file
#: read (:func:`millvib.cli.commands.load`), added to the ``inputs`` of :func:`check_writable`.
_input_files: dict[str, Path] = {}


def register_input(option: str, path: Path) -> None:
    """Note that this invocation reads ``path`` (given as ``option``): no output may be it."""
    _input_files[option] = path


def check_writable(path: Path | None, option: str, figure: bool = False,
                   inputs: dict[str, Path | None] | None = None) -> None:
    """Refuse, before computing, an unwritable output path, one of the wrong format, or one
    that is any of the command's ``inputs`` (what the user named -> path: the recording, the
    config, the speed table, another output) or of the files it has read
    (:func:`register_input`), by path, symlink or hard link."""
    from millvib.files import refuse_input_as_output
    from millvib.io import FIGURE_SUFFIXES, SUFFIXES, check_output_path

    if path is not None:
        refuse_input_as_output(path, option, {**_input_files, **(inputs or {})})
        check_output_path(path, option, FIGURE_SUFFIXES if figure else SUFFIXES)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``millvib`` console script; returns the exit status."""
    _typed_flags.clear()
    _input_files.clear()
    _verbosity[0] = 0
    try:
        return _run(argv)
    except KeyboardInterrupt:
        err_console.print("error: interrupted")
        return INTERRUPTED
    except BrokenPipeError:  # e.g. millvib ... | head: the reader has gone
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 1


#: What each command can shrink when memory runs out (its own flags).
MEMORY_ADVICE = {
    "simulate": "a shorter --duration or a larger --dt",
    "runup": "a shorter --ramp-s/--hold-before/--hold-after or --speed-table, a lower top "
             "speed or a larger --dt",
    "waterfall": "fewer --speeds, a shorter --duration or a larger --dt",
    "indicators": "fewer --severities, a shorter --duration or a larger --dt",
    "design": "fewer --rollers/--angles, a shorter --duration or a larger --dt",
    "analyze": "a shorter recording (cut the file)",
    "identify": "a shorter recording (cut the file) or a smaller --budget",
    "reproduce": "--quick or a smaller --calibration-budget",
    "plot": "a smaller result file",
}

#: Exit status after Ctrl-C (128 + SIGINT).
INTERRUPTED = 130

#: Global options accepted anywhere on the command line (moved in front of the command).
_GLOBAL_FLAGS = re.compile(r"^(-q|--quiet|--verbose|-v+)$")


def hoist_global_flags(args: Sequence[str]) -> list[str]:
    """``args`` with ``-q``/``--quiet``/``-v``/``--verbose`` moved to the front, so that
    ``millvib simulate -q`` means ``millvib -q simulate``; nothing after ``--`` moves."""
    args = list(args)
    end = args.index("--") if "--" in args else len(args)
    flags = [a for a in args[:end] if _GLOBAL_FLAGS.match(a)]
    rest = [a for a in args[:end] if not _GLOBAL_FLAGS.match(a)]
    return flags + rest + args[end:]


def _run(argv: Sequence[str] | None) -> int:
    args = hoist_global_flags(sys.argv[1:] if argv is None else argv)
    try:
        rv = app(args=args, prog_name="millvib", standalone_mode=False)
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
        err_console.print("error: interrupted")
        return INTERRUPTED
    except (typer.Exit, _Exit) as exc:
        return int(getattr(exc, "exit_code", 1))
    except MillvibError as exc:
        from millvib.cli.flags import flag_message

        err_console.print(f"error: {name_flags(flag_message(exc))}")
        return 2
    except MemoryError:
        command = next((a for a in args if not a.startswith("-")), "")
        err_console.print("error: not enough memory for this request; ask for less: "
                          f"{MEMORY_ADVICE.get(command, 'a smaller request')}")
        return 2
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            raise
        err_console.print(f"error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "))
        return 2
    except Exception as exc:
        from pydantic import ValidationError

        if not isinstance(exc, ValidationError):
            raise
        err_console.print(f"error: {name_flags(format_validation_error(exc))}")
        return 2
    if rv == INTERRUPTED:  # typer turns a KeyboardInterrupt into a silent exit 130
        err_console.print("error: interrupted")
    return rv if isinstance(rv, int) else 0


def deliver(result: Any, out_file: Path | None, plot: Path | None, json: bool,
            print_tables: Callable[[dict[str, Any]], None]) -> None:
    """The end of a command that made a result object (``.to_xarray()``, ``.plot(path)``,
    ``.to_dict()``): write its Dataset (``--out``) and figure (``--plot``), then print its
    JSON (``--json``) or its tables and what was written."""
    if out_file is not None:
        from millvib.io import write_dataset

        write_dataset(result.to_xarray(), out_file)
    if plot is not None:
        result.plot(str(plot))
    if json:
        emit_json(result.to_dict())
        return
    print_tables(result.to_dict())
    for path in (out_file, plot):
        if path is not None:
            out.print(f"wrote {path}", markup=False)
