"""The part store of a sweep: one verified ``.npz`` per finished run, for resume.

Each finished run is written atomically (:func:`millvib.files.atomic_write`, without fsync)
as ``<digest16>-<index>.npz`` in ``<out>.parts`` before it is reported done. A part carries the
spec digest, its index and a SHA-256 over its arrays' bytes; one that does not verify (a
flipped byte, a truncated file, another spec's) is discarded with a one-line note and its run
computed again, so a damaged part never blocks a resume.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from millvib.analysis import Indicators
from millvib.errors import MillvibError
from millvib.files import atomic_write
from millvib.simulate import PointResult
from millvib.sweep.spec import SweepSpec

_PART_NAME = re.compile(r"[0-9a-f]{16}-[0-9]{7,}\.npz")
_SCALARS = ("x2_mean", "p2p", "peak", "rms", "crest", "kurtosis", "dt_s")
#: Characters the ``.parts`` suffix adds to the name of an output file.
PARTS_SUFFIX = ".parts"


def parts_folder(out: str | os.PathLike[str]) -> Path:
    """The folder of finished runs beside an output file: ``<out>.parts``."""
    return Path(f"{os.fspath(out)}{PARTS_SUFFIX}")


def _checksum(digest: str, index: int, amplitude: np.ndarray, scalars: np.ndarray,
              n_steps: int) -> str:
    h = hashlib.sha256()
    h.update(digest.encode())
    h.update(np.int64(index).tobytes())
    h.update(np.ascontiguousarray(amplitude, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(scalars, dtype="<f8").tobytes())
    h.update(np.int64(n_steps).tobytes())
    return h.hexdigest()


class PartStore:
    """Finished runs of one sweep, one ``<digest16>-<index>.npz`` each, in ``folder``.

    ``open`` takes an exclusive lock (one sweep writes a folder at a time), removes parts of
    any other spec (reporting how many) and returns the verified finished runs of this one.
    """

    MANIFEST = "sweep.json"
    LOCK = ".lock"

    def __init__(self, folder: str | os.PathLike[str], spec: SweepSpec, n_bins: int) -> None:
        self.folder = Path(folder)
        self.spec = spec
        self.digest = spec.digest
        self.n_bins = n_bins
        self._lock: Any = None

    def _name(self, index: int) -> str:
        return f"{self.digest[:16]}-{index:07d}.npz"

    def finished(self) -> list[Path]:
        """Part files of this spec."""
        prefix = self.digest[:16] + "-"
        return [p for p in self._ours() if p.name.startswith(prefix)]

    def _ours(self) -> list[Path]:
        """Part files of any spec (``<16 hex digits>-<index>.npz``)."""
        return sorted(p for p in self.folder.glob("*.npz") if _PART_NAME.fullmatch(p.name))

    def open(self, notify: Callable[[str], None] | None = None) -> dict[int, PointResult]:
        """Create or lock the folder and load this spec's finished runs."""
        say = notify or (lambda _msg: None)
        if self.folder.exists() and not self.folder.is_dir():
            raise MillvibError(f"parts folder {str(self.folder)!r} exists and is not a folder")
        self.folder.mkdir(exist_ok=True)
        self._acquire()
        for tmp in self.folder.glob(".*.tmp"):  # left by a run killed while writing
            tmp.unlink(missing_ok=True)
        manifest = self.folder / self.MANIFEST
        previous = None
        if manifest.exists():
            try:
                previous = json.loads(manifest.read_text(encoding="utf-8")).get("digest")
            except (OSError, ValueError, AttributeError):
                previous = None
        stale = [p for p in self._ours() if not p.name.startswith(self.digest[:16] + "-")]
        if stale or (previous is not None and previous != self.digest):
            for p in stale:
                p.unlink(missing_ok=True)
            say(f"{self.folder}: discarded {len(stale)} finished run"
                f"{'s' if len(stale) != 1 else ''} of a different sweep (parameters, settings "
                "or grid changed); starting fresh")
        self._write_manifest()
        done: dict[int, PointResult] = {}
        bad: list[str] = []
        for path in self._ours():
            index = int(path.stem.split("-")[1])
            result = self._load(path, index)
            if result is None:
                path.unlink(missing_ok=True)
                bad.append(path.name)
            else:
                done[index] = result
        if bad:
            s = "s" if len(bad) != 1 else ""
            say(f"{self.folder}: removed {len(bad)} unreadable part file{s} (damaged or "
                f"incomplete: {', '.join(bad[:3])}{', ...' if len(bad) > 3 else ''}); "
                f"computing {'their runs' if s else 'its run'} again")
        return done

    def _acquire(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return
        fh = open(self.folder / self.LOCK, "a+b")  # held until close()
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise MillvibError(f"{str(self.folder)!r} is in use by another running millvib "
                               "sweep; wait for it or stop it") from None
        self._lock = fh

    def _load(self, path: Path, index: int) -> PointResult | None:
        """The run stored in ``path``, or None when the part does not verify."""
        try:
            with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
                digest = str(data["digest"])
                stored_index = int(data["index"])
                amplitude = np.array(data["amplitude"], dtype=float)
                scalars = np.array(data["scalars"], dtype=float)
                n_steps = int(data["n_steps"])
                checksum = str(data["sha256"])
        except Exception:  # any damage (BadZipFile, zlib, EOF, ...) is a bad part
            return None
        if digest != self.digest or stored_index != index:
            return None
        if (index >= self.spec.size or amplitude.shape != (self.n_bins,)
                or scalars.shape != (len(_SCALARS),)):
            return None
        if checksum != _checksum(digest, index, amplitude, scalars, n_steps):
            return None
        s = dict(zip(_SCALARS, (float(v) for v in scalars), strict=True))
        return PointResult(
            frequency_hz=np.empty(0), amplitude=amplitude, x2_mean_m=s["x2_mean"],
            x2_p2p_m=s["p2p"],
            indicators=Indicators(peak=s["peak"], rms=s["rms"], crest=s["crest"],
                                  kurtosis=s["kurtosis"]),
            dt_s=s["dt_s"], n_steps=n_steps)

    def save(self, index: int, result: PointResult) -> None:
        """Store one finished run: written whole under a temporary name and renamed in, so a
        kill at any moment leaves it complete or absent. It is not fsynced (one fsync per run
        cost more than a fast run itself): a part that a power loss leaves short fails its
        checksum on :meth:`open` and is run again."""
        ind = result.indicators
        scalars = np.array([result.x2_mean_m, result.x2_p2p_m, ind.peak, ind.rms, ind.crest,
                            ind.kurtosis, result.dt_s], dtype=float)
        amplitude = np.asarray(result.amplitude, dtype=float)
        checksum = _checksum(self.digest, index, amplitude, scalars, result.n_steps)
        atomic_write(self.folder / self._name(index), lambda fh: np.savez(
            fh, digest=np.array(self.digest), index=np.array(index), amplitude=amplitude,
            scalars=scalars, n_steps=np.array(result.n_steps), sha256=np.array(checksum)),
            durable=False)

    def recreate(self) -> None:
        """Make the folder again (with its parents) after it vanished, and lock it."""
        self.close()
        self.folder.mkdir(parents=True, exist_ok=True)
        self._acquire()
        self._write_manifest()

    def _write_manifest(self) -> None:
        atomic_write(self.folder / self.MANIFEST, lambda fh: fh.write(json.dumps(
            {"digest": self.digest, "spec": self.spec.to_dict()}, indent=1).encode()))

    def close(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def remove(self) -> None:
        """Delete this store's files and the folder (after the result is written)."""
        for p in [*self._ours(), self.folder / self.MANIFEST, self.folder / self.LOCK]:
            p.unlink(missing_ok=True)
        self.close()
        with contextlib.suppress(OSError):
            self.folder.rmdir()
