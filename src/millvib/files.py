"""One atomic writer for every file millvib writes (result files, figures, text, sweep parts).

A file is written under a temporary name in its target folder, flushed and fsynced, then
renamed over the target and the folder fsynced: a reader or a kill at any moment sees either
the old file whole or the new one whole. A folder (a zarr store) is swapped the same way: the
new store is written and synced under a temporary name, the old one renamed aside, the new
one renamed in, the old one removed. A failure of the operating system (a full disk, ENOSPC)
becomes one :class:`~millvib.errors.MillvibError` line naming the user's path, with the
temporary file removed and the old file kept.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from millvib.errors import MillvibError


def fsync_dir(folder: Path) -> None:
    """Flush a folder's entries (renames) to disk; ignored where a file system cannot."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def fsync_tree(root: Path) -> None:
    """fsync every file and folder below ``root`` (and ``root``)."""
    for here, _dirs, names in os.walk(root):
        for name in names:
            fd = os.open(os.path.join(here, name), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        fsync_dir(Path(here))


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether ``a`` and ``b`` name the same file or folder: the same inode where both exist
    (so a symlink or a hard link to the other counts), else the same resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def refuse_input_as_output(target: str | os.PathLike[str], option: str,
                           inputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse to write ``target`` (given as ``option``) when it is one of ``inputs`` (what
    the user named -> path; ``None`` entries are skipped) by path, symlink or hard link: an
    output never replaces a command's input."""
    for name, path in inputs.items():
        if path is not None and same_file(target, path):
            raise MillvibError(f"{option} = {str(target)!r}: the same file as {name} "
                               f"({str(path)!r}); an output never replaces an input, which is "
                               "left untouched; choose another name")


#: Name of the file in which a folder millvib fills (``reproduce --out DIR``) lists the
#: files millvib wrote there, one path relative to the folder a line.
MANIFEST_NAME = ".millvib-written"


class FolderManifest:
    """The files millvib wrote in a folder it fills, kept in :data:`MANIFEST_NAME`: a file
    there that millvib did not write (a user's ``report.md``) is never overwritten."""

    def __init__(self, folder: str | os.PathLike[str], option: str = "--out",
                 adopt_if: Callable[[Path], bool] | None = None) -> None:
        self.folder = Path(folder)
        self.option = option
        self.path = self.folder / MANIFEST_NAME
        self.names: set[str] = set()
        if self.path.is_file():
            try:
                text = self.path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise MillvibError(f"{option} = {str(self.folder)!r}: its list of the files "
                                   f"millvib wrote ({MANIFEST_NAME}) cannot be read ({exc}); "
                                   "choose another folder") from None
            self.names = {line for line in text.splitlines() if line.strip()}
        self._adopt = adopt_if

    def _key(self, path: str | os.PathLike[str]) -> str:
        p = Path(path)
        return (p.relative_to(self.folder) if p.is_relative_to(self.folder) else p).as_posix()

    def owns(self, path: str | os.PathLike[str]) -> bool:
        """Whether millvib may write ``path`` (relative to the folder, or inside it): it does
        not exist, or millvib wrote it (listed, or recognised by ``adopt_if`` in a folder an
        earlier millvib filled without a list)."""
        target = self.folder / self._key(path)
        if not (target.exists() or target.is_symlink()):
            return True
        if self._key(path) in self.names:
            return not target.is_symlink()
        return self._adopt is not None and not self.path.exists() and self._adopt(target)

    def check(self, paths: list[str | os.PathLike[str]]) -> None:
        """Refuse, naming the first, when any of ``paths`` exists and millvib did not write it."""
        for path in paths:
            if not self.owns(path):
                target = self.folder / self._key(path)
                raise MillvibError(f"{self.option} = {str(self.folder)!r}: {str(target)!r} "
                                   "exists and millvib did not write it; it is left "
                                   "untouched; choose another folder or move it away")

    def record(self, path: str | os.PathLike[str]) -> None:
        """Add ``path`` to the list (written atomically before the file itself is)."""
        key = self._key(path)
        if key in self.names and self.path.exists():
            return
        self.names.add(key)
        text = "".join(f"{n}\n" for n in sorted(self.names))
        with atomic_path(self.path) as tmp:
            tmp.write_text(text, encoding="utf-8")


def _parent(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


class WriteError(MillvibError):
    """A file millvib could not write (full disk, vanished folder, no permission): one line
    naming the user's path; ``errno`` and ``strerror`` come from the OSError."""

    def __init__(self, path: Path | str, exc: OSError) -> None:
        self.path = str(path)
        self.errno = exc.errno
        self.strerror = exc.strerror or str(exc) or type(exc).__name__
        super().__init__(f"cannot write {self.path!r}: {self.strerror}; nothing was changed "
                         "there")


def os_error(path: Path | str, exc: OSError) -> WriteError:
    """One line for a failed write of ``path`` (the user's path, not a temporary one)."""
    return WriteError(path, exc)


def _public_mode(path: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


@contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp",
                durable: bool = True) -> Iterator[Path]:
    """Yield a temporary path in the folder of ``path`` for a writer to fill; on success the
    file is fsynced, renamed over ``path`` and the folder fsynced. On any error or
    interruption the temporary file is removed and ``path`` is left as it was; an OSError
    (ENOSPC included) is raised as one MillvibError line naming ``path``.

    With ``durable=False`` the fsyncs are left out: the rename still makes the file appear
    whole or not at all to every process (a kill at any moment leaves the old or the new
    file), but after a power loss the file may be empty or short. Only for files whose
    reader verifies them (the sweep's part files carry a checksum and are run again when it
    fails)."""
    target = Path(path)
    parent = _parent(target)
    remove_stale_temporaries(target)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f"{_prefix(target)}{os.getpid()}.",
                                        suffix=suffix, dir=parent)
    except OSError as exc:
        raise os_error(target, exc) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if durable:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        _public_mode(tmp)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise os_error(target, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if durable:
        fsync_dir(parent)


def atomic_write(path: str | os.PathLike[str], write: Callable[[Any], None],
                 durable: bool = True) -> Path:
    """Write ``path`` atomically through ``write(binary_file)`` (see :func:`atomic_path`)."""
    target = Path(path)
    with atomic_path(target, durable=durable) as tmp, open(tmp, "wb") as fh:
        write(fh)
        fh.flush()
    return target


def _aside(target: Path) -> Path:
    """Where a swap renames the old store: ``.<name>.<hash>.old`` beside it (the name cut
    to fit the file system's limit, the hash keeping it unique)."""
    tag = hashlib.sha256(target.name.encode()).hexdigest()[:8]
    return target.with_name(f".{target.name[:200]}.{tag}.old")


@contextmanager
def atomic_folder(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary folder beside ``path`` for a writer to fill (a zarr store); on
    success it is fsynced, the old ``path`` (if any) renamed aside, the new one renamed in and
    the old one removed. A kill at any moment leaves the old store whole (under its name or,
    between the two renames, as ``.<name>.<hash>.old``, which :func:`recover_folder` puts back) or
    the new store whole."""
    target = Path(path)
    parent = _parent(target)
    recover_folder(target)
    remove_stale_temporaries(target)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f"{_prefix(target)}{os.getpid()}.", suffix=".tmp",
                                    dir=parent))
    except OSError as exc:
        raise os_error(target, exc) from None
    try:
        yield tmp
        fsync_tree(tmp)
        aside = _aside(target)
        if target.exists():
            os.replace(target, aside)
            fsync_dir(parent)
        os.replace(tmp, target)
        fsync_dir(parent)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise os_error(target, exc) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    shutil.rmtree(aside, ignore_errors=True)
    fsync_dir(parent)


def recover_folder(path: str | os.PathLike[str]) -> None:
    """After a kill between the two renames of :func:`atomic_folder`: put the old store
    back when the target is missing, or remove the leftover old store when the new one is in
    place."""
    target = Path(path)
    aside = _aside(target)
    if not aside.exists():
        return
    if target.exists():
        shutil.rmtree(aside, ignore_errors=True)
    else:
        os.replace(aside, target)
    fsync_dir(_parent(target))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def _prefix(target: Path) -> str:
    return f".{target.name[:200]}."


def remove_stale_temporaries(target: Path) -> None:
    """Remove the temporary files or folders of ``target`` left by a killed write (those of
    processes no longer running; a write in progress elsewhere is left alone)."""
    parent = _parent(target)
    prefix = _prefix(target)
    try:
        names = [n for n in os.listdir(parent) if n.startswith(prefix)]
    except OSError:
        return
    for name in names:
        pid_text = name[len(prefix):].split(".", 1)[0]
        if not pid_text.isdigit() or _alive(int(pid_text)):
            continue
        p = parent / name
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
