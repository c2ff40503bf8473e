"""Writing, reading and verifying result files (see :mod:`millvib.io`)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from millvib.errors import MillvibError
from millvib.files import atomic_folder, atomic_path, recover_folder
from millvib.io import netcdf
from millvib.io.kinds import KIND_ATTR, KINDS, MARKER, SCHEMA_VERSION, file_kind, maker
from millvib.version import __version__

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

SUFFIXES = (".nc", ".zarr")
#: Free space kept beyond a file's estimated size [bytes], and the estimate's factor.
SPACE_MARGIN_BYTES = 1 << 20
SPACE_FACTOR = 1.25
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def file_format(path: str | os.PathLike[str], option: str = "path") -> str:
    """``"netcdf"`` for a ``.nc`` path, ``"zarr"`` for ``.zarr`` (either case); any other
    suffix is refused naming the path and the allowed suffixes."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".nc":
        return "netcdf"
    if suffix == ".zarr":
        return "zarr"
    raise MillvibError(f"{option} = {str(p)!r}: unknown format; allowed suffixes: "
                       f"{', '.join(SUFFIXES)} (NetCDF or zarr, any case)")


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _stored_attrs(path: Path) -> dict[str, Any] | None:
    """The global attributes of an existing result file or store, None if unreadable."""
    try:
        if path.is_dir():
            meta = path / "zarr.json"
            if meta.is_file():
                return dict(json.loads(meta.read_text(encoding="utf-8")).get("attributes", {}))
            legacy = path / ".zattrs"
            return dict(json.loads(legacy.read_text(encoding="utf-8"))) if legacy.is_file() \
                else None
        import h5netcdf

        with h5netcdf.File(path, "r") as fh:
            return dict(fh.attrs)
    except Exception:  # anything unreadable is not a millvib file
        return None


def is_millvib_output(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a result file or store millvib wrote, of the format its suffix
    says (it carries the marker, or the schema version of older files)."""
    p = Path(path)
    attrs = _stored_attrs(p)
    if attrs is None or p.is_dir() != (file_format(p) == "zarr"):
        return False
    # Files of schema version 1 carry no marker but their schema version, also written
    # at write time.
    return attrs.get("millvib_file") == MARKER or "millvib_schema_version" in attrs


def check_output_path(path: str | os.PathLike[str], option: str = "--out",
                      suffixes: tuple[str, ...] = SUFFIXES, *, parts: bool = False) -> Path:
    """Refuse, before any computing, an output path millvib cannot or must not write: a
    suffix not in ``suffixes`` (result files by default; :data:`FIGURE_SUFFIXES` for
    figures), a missing or unwritable folder, a name too long for the file system (with the
    ``.parts`` suffix of a sweep's folder when ``parts``), or an existing file or folder
    that is not a millvib result of that format (it is never replaced)."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise MillvibError(f"{option} = {str(p)!r}: unknown format; allowed suffixes: "
                           f"{', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        why = "is not a folder" if parent.exists() else "does not exist"
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} {why}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise MillvibError(f"{option} = {str(p)!r}: folder {str(parent)!r} is not writable")
    longest = len(p.name.encode()) + (len(".parts") if parts else 0)
    limit = _name_max(parent)
    if longest > limit:
        extra = " with the '.parts' suffix of its folder of finished runs" if parts else ""
        raise MillvibError(f"{option} = {str(p)!r}: the name is {longest} bytes long{extra}; "
                           f"allowed: at most {limit} bytes; choose a shorter name")
    if suffixes == SUFFIXES:
        recover_folder(p)
        if p.exists() or p.is_symlink():
            kind = "folder" if p.is_dir() else "file"
            if not is_millvib_output(p):
                raise MillvibError(f"{option} = {str(p)!r}: an existing {kind} that is not a "
                                   f"{'zarr store' if file_format(p) == 'zarr' else 'NetCDF file'}"
                                   " millvib wrote; it is left untouched; choose another name "
                                   "or remove it yourself")
    elif p.is_dir():
        raise MillvibError(f"{option} = {str(p)!r}: an existing folder; it is left "
                           "untouched; choose a file name")
    return p


def _canonical(values: np.ndarray) -> bytes:
    if values.dtype.kind in "OUST":
        return "\x1f".join(str(v) for v in values.ravel()).encode("utf-8")
    return np.ascontiguousarray(values).tobytes()


def content_manifest(ds: xr.Dataset) -> tuple[dict[str, Any], str]:
    """Every variable's dims, shape and dtype kind, and a SHA-256 over their values, in the
    form stored in the ``millvib_variables_json`` and ``millvib_checksum`` attributes."""
    manifest: dict[str, Any] = {}
    h = hashlib.sha256()
    for name in sorted(str(n) for n in ds.variables):
        var = ds.variables[name]
        values = np.asarray(var.values)
        kind = "str" if values.dtype.kind in "OUST" else values.dtype.str.lstrip("<>=|")
        manifest[name] = {"dims": list(var.dims), "shape": list(values.shape), "dtype": kind}
        h.update(f"{name}|{kind}|{values.shape}|".encode())
        if kind != "str":
            values = values.astype(values.dtype.newbyteorder("<"), copy=False)
        h.update(_canonical(values))
    return manifest, h.hexdigest()


def estimated_size(ds: xr.Dataset) -> int:
    """Bytes a file of ``ds`` may take on disk (data, attributes, a margin)."""
    data = sum(int(np.asarray(v.values).nbytes) for v in ds.variables.values())
    attrs = len(json.dumps({k: str(v) for k, v in ds.attrs.items()}))
    return int(SPACE_FACTOR * (data + attrs)) + 64 * 1024


def _check_space(ds: xr.Dataset, p: Path, parent: Path) -> None:
    need = estimated_size(ds)
    try:
        free = shutil.disk_usage(parent).free
    except OSError:
        return
    if free < need + SPACE_MARGIN_BYTES:
        raise MillvibError(f"cannot write {str(p)!r}: about {need / 2**20:.3g} MiB needed but "
                           f"{free / 2**20:.3g} MiB free in {str(parent)!r}; nothing was "
                           "written; free some space")


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to NetCDF (.nc, h5netcdf) or zarr (.zarr), either case, atomically: a
    temporary file or store in the target folder, synced, then renamed in (a zarr store is
    swapped: old one aside, new one in, old one removed). The marker, the manifest and the
    checksum are added to the attributes of what is written. An existing target that is not
    a millvib result is refused; so is a write that would not fit on the disk."""
    p = Path(path)
    fmt = file_format(p, "path")
    parent = p.parent if str(p.parent) else Path(".")
    check_output_path(p, "path")
    ds = ds.copy(deep=False)
    for key in _INTEGRITY:
        ds.attrs.pop(key, None)
    if KIND_ATTR not in ds.attrs:
        kind = file_kind(ds)
        if kind is not None:
            ds.attrs[KIND_ATTR] = kind
    manifest, checksum = content_manifest(ds)
    ds.attrs.update({"millvib_file": MARKER, "millvib_variables_json": json.dumps(manifest),
                     "millvib_checksum": checksum})
    _check_space(ds, p, parent)
    if fmt == "zarr":
        with atomic_folder(p) as tmp:
            ds.to_zarr(tmp, mode="w", consolidated=False)
        return p
    with atomic_path(p) as tmp:
        netcdf.write_netcdf(ds, tmp)
    return p


#: Attributes that make a file verifiable; added on writing, removed after reading.
_INTEGRITY = ("millvib_file", "millvib_variables_json", "millvib_checksum")


def _damaged(p: Path, why: str) -> MillvibError:
    return MillvibError(f"{str(p)!r}: damaged or incomplete result file ({why}); write it "
                        "again with the command that made it")


def verify_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> None:
    """Check a loaded Dataset against the manifest and checksum recorded at write time."""
    p = Path(path)
    try:
        expected = json.loads(str(ds.attrs.get("millvib_variables_json", "")))
    except ValueError:
        raise _damaged(p, "no readable manifest of its variables") from None
    manifest, checksum = content_manifest(ds)
    for name, info in expected.items():
        if name not in manifest:
            raise _damaged(p, f"variable {name!r} is missing")
        if manifest[name]["shape"] != info["shape"] or manifest[name]["dims"] != info["dims"]:
            raise _damaged(p, f"variable {name!r} has shape {tuple(manifest[name]['shape'])}, "
                           f"expected {tuple(info['shape'])}")
    if checksum != ds.attrs.get("millvib_checksum"):
        raise _damaged(p, "its data do not match the checksum recorded when it was written")


def read_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a millvib result file, load it and verify it (see :func:`verify_dataset`);
    refuse one of another schema version, another format than its suffix says, or a
    damaged one, naming the file (:class:`~millvib.errors.MillvibError`)."""
    import xarray as xr

    p = Path(path)
    fmt = file_format(p, "file")
    if fmt == "zarr":
        recover_folder(p)  # a swap killed between its two renames
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    try:
        if fmt == "zarr":
            if not p.is_dir():
                raise _damaged(p, "a .zarr name but not a zarr store (folder)")
            ds = xr.open_zarr(p, consolidated=False)
        else:
            if p.is_dir():
                raise _damaged(p, "a .nc name but a folder")
            with p.open("rb") as fh:
                if fh.read(3) == b"CDF":
                    raise MillvibError(f"{str(p)!r}: a NetCDF-3 (classic) file, not a result "
                                       "file millvib wrote (millvib writes NetCDF-4)")
            ds = xr.open_dataset(p, engine="h5netcdf")
    except MillvibError:
        raise
    except Exception as exc:  # any failure to open is a damaged file
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _damaged(p, f"cannot be opened: {first[:120]}") from None
    version = ds.attrs.get("millvib_schema_version")
    if version is None and ds.attrs.get("millvib_file") != MARKER:
        listing = ", ".join(f"{n} ({', '.join(str(d) for d in ds[n].dims)})"
                            for n in ds.data_vars) or "none"
        ds.close()
        raise MillvibError(f"{str(p)!r}: not a result file millvib wrote (no millvib "
                           f"attributes); its variables: {listing}")
    kind = file_kind(ds)
    if version is None and kind in KINDS and KINDS[kind].versionless:
        version = SCHEMA_VERSION  # identification files of millvib 0.1 carried no version
    if version != SCHEMA_VERSION:
        ds.close()
        shown = version.item() if isinstance(version, np.generic) else version
        command = f"millvib {maker(ds)} ... --out"
        how = (f"; it was written by an older millvib: write it again with the command that "
               f"made it ({command})"
               if isinstance(version, int | np.integer) and version < SCHEMA_VERSION else "")
        raise MillvibError(
            f"{str(p)!r}: result schema version {shown!r} is not supported by millvib "
            f"{__version__} (expects {SCHEMA_VERSION}){how}"
        )
    try:
        loaded = ds.load()
    except Exception as exc:  # a chunk that cannot be read
        ds.close()
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _damaged(p, f"data cannot be read: {first[:120]}") from None
    ds.close()
    verify_dataset(loaded, p)
    for key in _INTEGRITY:  # recorded for the file, not part of its content
        loaded.attrs.pop(key, None)
    if kind is not None and KIND_ATTR not in loaded.attrs:
        loaded.attrs[KIND_ATTR] = kind  # a file written before the kind attribute
    return loaded


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Save a figure atomically; the format follows the suffix (.png, .pdf, .svg)."""
    p = Path(path)
    with atomic_path(p, suffix=p.suffix) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return p


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write a text file atomically (temporary file beside it, then rename)."""
    p = Path(path)
    with atomic_path(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p
