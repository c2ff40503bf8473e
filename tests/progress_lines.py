"""Telling the plain progress lines of a command (stderr not a terminal) from its messages."""

from __future__ import annotations

import re

#: ``LABEL: 30% (2.1 s)`` or ``LABEL: 30% (2.1 s, 2/6 runs)``, as cli.app.ProgressDisplay
#: prints them off a terminal.
PROGRESS_LINE = re.compile(r"^.+: \d{1,3}% \(\d+\.\d s(, .*)?\)$")


def message_lines(stderr: str) -> list[str]:
    """The non-empty stderr lines that are not progress lines."""
    return [line for line in stderr.splitlines()
            if line.strip() and not PROGRESS_LINE.match(line)]


def error_lines(stderr: str) -> list[str]:
    """The message lines that are neither progress nor ``warning:`` lines."""
    return [line for line in message_lines(stderr) if not line.startswith("warning:")]
