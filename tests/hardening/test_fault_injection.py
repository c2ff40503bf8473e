"""Fault injection: SIGKILL after the k-th finished run, a full disk and a vanished output folder in
the middle of a sweep. Finished runs are never lost and the final result is bit-identical to
an uninterrupted run."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib import sweep
from millvib.cli import main
from millvib.io import read_dataset
from progress_lines import error_lines

TINY_TOML = '[run]\nbackend = "reference"\nsteps_per_period = 8\nsteps_per_event = 4\n'
#: 18 speeds of a coarse, quick-to-integrate sweep (a run takes a few tenths of a second).
ARGS = ["waterfall", "--severity", "de2", "--speeds", "100:440:20", "--duration", "0.2",
        "--settle", "0.1", "--max-frequency", "300", "--workers", "1"]
CLI = [sys.executable, "-c", "import sys; from millvib.cli import main; sys.exit(main())"]


@pytest.fixture
def config(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_TOML)
    return path


def _args(config: Path, out: Path) -> list[str]:
    return [*ARGS, "--config", str(config), "--out", str(out)]


def _parts(out: Path) -> set[str]:
    folder = sweep.parts_folder(out)
    return {p.name for p in folder.glob("*.npz")} if folder.is_dir() else set()


def _identical(a: xr.Dataset, b: xr.Dataset) -> None:
    for name in ("amplitude", "x2_p2p", "x2_mean", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis"):
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> xr.Dataset:
    """The same sweep, run once without faults (in a subprocess, as the user would)."""
    folder = tmp_path_factory.mktemp("clean")
    config = folder / "tiny.toml"
    config.write_text(TINY_TOML)
    out = folder / "w.nc"
    done = subprocess.run([*CLI, *_args(config, out)], cwd=folder, capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    return read_dataset(out).load()


def _kill_after_parts(proc: subprocess.Popen[bytes], out: Path, count: int) -> None:
    """SIGKILL the CLI (and any worker it started) once ``count`` part files exist; polls
    the parts folder (the deadline only guards against a hang)."""
    deadline = time.monotonic() + 300
    while len(_parts(out)) < count and proc.poll() is None:
        assert time.monotonic() < deadline, f"no {count} parts in 300 s"
        time.sleep(0.01)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def test_sigkill_after_the_kth_part_loses_nothing(tmp_path: Path, config: Path,
                                                  uninterrupted: xr.Dataset) -> None:
    out = tmp_path / "killed.nc"
    seen: set[str] = set()
    # Kill after the 1st, 4th, 8th, 12th and 15th finished run of the 18 (each restart
    # resumes from the parts already there).
    for k in (1, 4, 8, 12, 15):
        proc = subprocess.Popen([*CLI, *_args(config, out)], cwd=tmp_path,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        _kill_after_parts(proc, out, k)
        now = _parts(out)
        assert seen <= now, "a finished run was lost"
        assert len(now) >= k  # the kill came after the k-th part was observed
        seen = now
        if out.exists():  # the sweep completed between observing the parts and the kill
            break
    completed = out.exists()
    done = subprocess.run([*CLI, *_args(config, out)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    if not completed:
        assert f"resuming: {len(seen)} of 18 runs already finished" in done.stderr
    _identical(read_dataset(out).load(), uninterrupted)
    assert not sweep.parts_folder(out).exists()


def test_full_disk_is_reported_and_resumed(tmp_path: Path, config: Path,
                                           uninterrupted: xr.Dataset,
                                           monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "full.nc"
    real_save = sweep.PartStore.save
    calls = {"n": 0}

    def save_until_full(self: sweep.PartStore, index: int, result: object) -> None:
        calls["n"] += 1
        if calls["n"] > 4:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_save(self, index, result)  # type: ignore[arg-type]

    monkeypatch.setattr(sweep.PartStore, "save", save_until_full)
    assert main(_args(config, out)) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "No space left on device" in err[0]
    assert "4 of 18 runs are kept" in err[0]
    assert len(_parts(out)) == 4 and not out.exists()

    monkeypatch.setattr(sweep.PartStore, "save", real_save)
    assert main(_args(config, out)) == 0
    assert "4 of 18 runs already finished" in capsys.readouterr().err
    _identical(read_dataset(out).load(), uninterrupted)


def test_vanished_output_folder_is_recreated(tmp_path: Path, config: Path,
                                            uninterrupted: xr.Dataset,
                                            monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "results"
    folder.mkdir()
    out = folder / "w.nc"
    real_save = sweep.PartStore.save
    calls = {"n": 0}

    def save_then_vanish(self: sweep.PartStore, index: int, result: object) -> None:
        calls["n"] += 1
        if calls["n"] == 5:
            shutil.rmtree(folder)  # someone removes the output folder mid-sweep
        real_save(self, index, result)  # type: ignore[arg-type]

    monkeypatch.setattr(sweep.PartStore, "save", save_then_vanish)
    assert main(_args(config, out)) == 0
    assert "vanished during the sweep; recreated it and stored the 5 finished runs again" \
        in capsys.readouterr().err
    _identical(read_dataset(out).load(), uninterrupted)
