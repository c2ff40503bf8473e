"""The one table from the Python API's parameter keys to the command line's flags.

The library names a bad argument by its key (``harmonics = 1: ...``, a
:class:`~millvib.errors.ParameterError` whose ``key`` is ``"harmonics"``); the command line
shows the same message with the flag the user typed (``--harmonics = 1: ...``): the
commands hand :data:`FLAGS` to the library as ``names`` where a message names several
arguments, and :func:`flag_message` rewrites the key of any other parameter error.
"""

from __future__ import annotations

from millvib.errors import MillvibError

#: Parameter key -> flag, for every command that reads a recording, analyses or fits it.
FLAGS = {
    # reading a recording
    "fs": "--fs", "column": "--column", "scale": "--scale", "units": "--units",
    "quantity": "--quantity", "max_samples": "--max-samples",
    # the analysis (AnalysisSettings) and its speed
    "speed_rpm": "--speed", "band": "--band", "harmonics": "--harmonics", "slip": "--slip",
    "components": "--components", "speed_tolerance": "--speed-tolerance",
    "separation": "--separation",
    # the fit (FitSettings)
    "free": "--free", "bounds": "--bounds", "budget": "--budget", "max_budget": "--max-budget",
    "window_s": "--window",
}


def flag_message(exc: MillvibError) -> str:
    """The message of ``exc`` as the command line shows it: the key that leads its message
    (an error's ``key``) replaced by its flag."""
    return exc.named(FLAGS)


__all__ = ["FLAGS", "flag_message"]
