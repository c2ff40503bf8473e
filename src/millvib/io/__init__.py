"""Result files: runs, sweeps, run-ups, analyses, fits and calibrations as xarray Datasets in
NetCDF (h5netcdf) or zarr.

* The suffix decides the format, compared without case: ``.nc`` is NetCDF (h5netcdf),
  ``.zarr`` a zarr store; any other suffix is refused (:func:`file_format`).
* Every result file names its kind in ``millvib_kind`` (:mod:`.kinds`, the one table of the
  kinds of file), carries the marker attribute ``millvib_file`` and a manifest of its
  variables (dims, shape, dtype) with a SHA-256 over their values (``millvib_checksum``).
  An existing ``--out`` that is not a millvib result of the same format is refused, never
  replaced (:func:`check_output_path`), and reading verifies the file
  (:func:`read_dataset`): a missing chunk, a flipped byte, a truncated file or a missing
  variable is refused naming the file.
* Writes are atomic (:mod:`millvib.files`): the new file or store is written and synced
  under a temporary name in the target folder, then renamed in; free space is checked
  first, and a full disk is one line naming the path, the old file kept.

Modules: :mod:`.kinds` (the kinds of file, the schema version), :mod:`.records` (a run as a
Dataset, the attributes every file carries), :mod:`.netcdf` (the NetCDF writer),
:mod:`.store` (writing, reading, verifying; figures and text files).
"""

from millvib.io.kinds import KIND_ATTR, KINDS, MARKER, SCHEMA_VERSION, FileKind, file_kind
from millvib.io.netcdf import write_netcdf
from millvib.io.records import (
    JSON_KEYS,
    PER_RUN_SCALARS,
    RunRecord,
    coordinate,
    flat_attrs,
    provenance_attrs,
    result_to_dataset,
    variable,
)
from millvib.io.store import (
    FIGURE_SUFFIXES,
    SPACE_FACTOR,
    SPACE_MARGIN_BYTES,
    SUFFIXES,
    check_output_path,
    content_manifest,
    estimated_size,
    file_format,
    is_millvib_output,
    read_dataset,
    save_figure,
    verify_dataset,
    write_dataset,
    write_text,
)

__all__ = [
    "FIGURE_SUFFIXES", "JSON_KEYS", "KINDS", "KIND_ATTR", "MARKER", "PER_RUN_SCALARS",
    "SCHEMA_VERSION", "SPACE_FACTOR", "SPACE_MARGIN_BYTES", "SUFFIXES", "FileKind",
    "RunRecord", "check_output_path", "content_manifest", "coordinate", "estimated_size",
    "file_format", "file_kind", "flat_attrs", "is_millvib_output", "provenance_attrs",
    "read_dataset", "result_to_dataset", "save_figure", "variable", "verify_dataset",
    "write_dataset", "write_netcdf", "write_text",
]
