"""Reading a recording (kept for its importers): the readers live in
:mod:`millvib.diagnosis.readers`, one module per format."""

from __future__ import annotations

from millvib.diagnosis.readers import (
    ALL_SUFFIXES,
    MAX_SAMPLES,
    MIN_SAMPLES,
    QUANTITIES,
    TIME_GRID_TOLERANCE,
    UNITS,
    Recording,
    array_recording,
    check_channel_format,
    check_fs,
    check_live,
    check_samples,
    fs_from_time,
    read_recording,
    read_text_column,
    resolve_units,
)

__all__ = ["ALL_SUFFIXES", "MAX_SAMPLES", "MIN_SAMPLES",
           "QUANTITIES", "TIME_GRID_TOLERANCE", "UNITS", "Recording", "array_recording",
           "check_channel_format", "check_fs", "check_live", "check_samples", "fs_from_time",
           "read_recording", "read_text_column", "resolve_units"]
