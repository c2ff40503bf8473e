"""Resume: finished runs survive Ctrl-C and SIGKILL, the same command picks them up, and the
result is bit-identical to an uninterrupted run; parts of another spec are never reused."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib.errors import MillvibError
from millvib.io import read_dataset
from millvib.parameters import Parameters, SolverSettings
from millvib.sweep import (
    PartStore,
    SweepInterrupted,
    SweepProgress,
    SweepSpec,
    make_spec,
    parts_folder,
    plan_sweep,
    run_sweep,
    run_to_file,
)
from progress_lines import message_lines

VARIABLES = ("amplitude", "x2_p2p", "x2_mean", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis",
             "dt_s", "n_steps")


def assert_bit_identical(a: xr.Dataset, b: xr.Dataset) -> None:
    for name in VARIABLES:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in a.coords:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=str(name))
    xr.testing.assert_identical(a, b)


def _spec(tiny: SolverSettings, max_frequency_hz: float = 300.0) -> SweepSpec:
    return make_spec(Parameters(), tiny, {"speed_rpm": [100, 150, 200, 250]},
                     max_frequency_hz, duration_s=0.2, settle_s=0.1)


class StopAfter:
    """A progress callback that presses Ctrl-C once ``count`` new runs are stored."""

    def __init__(self, count: int) -> None:
        self.count = count
        self.first: SweepProgress | None = None

    def __call__(self, p: SweepProgress) -> None:
        if self.first is None:
            self.first = p
        elif p.done - self.first.done >= self.count:
            raise KeyboardInterrupt


def test_interrupt_keeps_runs_and_resume_is_identical(tmp_path: Path,
                                                      tiny: SolverSettings) -> None:
    spec = _spec(tiny)
    whole = run_sweep(spec, workers=1)
    parts = tmp_path / "r.nc.parts"
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(spec, parts=parts, workers=1, progress=StopAfter(2))
    assert (info.value.kept, info.value.total, info.value.folder) == (2, 4, parts)
    assert sum(1 for p in parts.glob("*.npz") if not p.name.startswith(".")) == 2

    messages: list[str] = []
    progress = StopAfter(10**6)
    ds, path = run_to_file(spec, tmp_path / "r.nc", workers=1, progress=progress,
                           notify=messages.append)
    assert progress.first is not None and progress.first.resumed == 2
    assert any(m.startswith("resuming: 2 of 4 runs") for m in messages)
    assert not parts.exists()  # removed once the result is written
    assert_bit_identical(ds, whole)
    assert_bit_identical(read_dataset(path).load(), whole)


def test_fast_backend_interrupt_keeps_runs_and_resume_is_identical(tmp_path: Path) -> None:
    """The fast backend runs a local sweep as one streamed batch: Ctrl-C after the 3rd stored
    run keeps exactly the stored runs, no run starts after the interrupt returns, and the
    resumed sweep equals an uninterrupted one bit for bit."""
    fast = SolverSettings(backend="fast", steps_per_period=8, steps_per_event=4)
    spec = make_spec(Parameters(), fast, {"speed_rpm": [100, 125, 150, 175, 200, 225, 250]},
                     300.0, duration_s=0.2, settle_s=0.1)
    whole = run_sweep(spec)
    parts = tmp_path / "f.nc.parts"
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(spec, parts=parts, progress=StopAfter(3))
    stored = sorted(p.name for p in parts.glob("*.npz") if not p.name.startswith("."))
    assert info.value.kept == len(stored) == 3
    # the batch has ended with the interrupt: no sweep thread or run thread is left
    import threading

    assert not [t.name for t in threading.enumerate()
                if t.name == "millvib-sweep" or t.name.startswith("millvib-run")]
    progress = StopAfter(10**6)
    ds = run_sweep(spec, parts=parts, progress=progress)
    assert progress.first is not None and progress.first.resumed == 3
    assert_bit_identical(ds, whole)


def test_changed_spec_does_not_reuse_parts(tmp_path: Path, tiny: SolverSettings) -> None:
    parts = tmp_path / "c.nc.parts"
    with pytest.raises(SweepInterrupted):
        run_sweep(_spec(tiny), parts=parts, workers=1, progress=StopAfter(2))
    changed = _spec(tiny, max_frequency_hz=200.0)
    messages: list[str] = []
    progress = StopAfter(10**6)
    ds = run_sweep(changed, parts=parts, workers=1, progress=progress, notify=messages.append)
    assert progress.first is not None and progress.first.resumed == 0
    assert any("discarded 2 finished runs of a different sweep" in m for m in messages)
    assert ds.sizes["frequency"] == 21  # 10 Hz bins to 200 Hz, not the old 300 Hz
    manifest = json.loads((parts / PartStore.MANIFEST).read_text())
    assert manifest["digest"] == changed.digest
    assert len(list(parts.glob("*.npz"))) == 4
    assert all(p.name.startswith(changed.digest[:16]) for p in parts.glob("*.npz"))


def test_unreadable_part_is_recomputed(tmp_path: Path, tiny: SolverSettings) -> None:
    spec = make_spec(Parameters(), tiny, {"speed_rpm": [100, 150]}, 300.0, duration_s=0.2,
                     settle_s=0.1)
    parts = tmp_path / "u.parts"
    whole = run_sweep(spec, parts=parts, workers=1)
    victim = sorted(parts.glob("*.npz"))[0]
    victim.write_bytes(b"not an npz file")
    leftover = parts / f".{victim.name}.123.tmp"  # as left by a kill while writing
    leftover.write_bytes(b"half written")
    messages: list[str] = []
    again = run_sweep(spec, parts=parts, workers=1, notify=messages.append)
    assert any("removed 1 unreadable part file" in m for m in messages)
    assert not leftover.exists()
    assert_bit_identical(again, whole)


def test_one_sweep_at_a_time_per_folder(tmp_path: Path, tiny: SolverSettings) -> None:
    spec = _spec(tiny)
    n_bins = plan_sweep(spec).n_bins
    first = PartStore(tmp_path / "l.parts", spec, n_bins)
    first.open()
    try:
        with pytest.raises(MillvibError, match="in use by another running millvib sweep"):
            PartStore(tmp_path / "l.parts", spec, n_bins).open()
    finally:
        first.close()
    again = PartStore(tmp_path / "l.parts", spec, n_bins)
    again.open()  # free again
    again.close()


NO_DISTRIBUTED = """
import sys
from millvib.parameters import Parameters, SolverSettings
from millvib.sweep import make_spec, run_sweep
if __name__ == "__main__":
    s = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)
    spec = make_spec(Parameters(), s, {"speed_rpm": [100, 150]}, 300, duration_s=0.2,
                     settle_s=0.1)
    run_sweep(spec, parts="p.parts", workers=2)
    assert "distributed" not in sys.modules, "the local path imported distributed"
"""


def test_local_path_does_not_touch_dask_distributed(tmp_path: Path) -> None:
    # (xarray itself imports dask when it builds a Dataset and distributed when it writes a
    # file; the sweep's local execution must not need either.)
    script = tmp_path / "local_only.py"
    script.write_text(NO_DISTRIBUTED, encoding="utf-8")
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr


# --------------------------------------------------------------------------- the CLI


PART = re.compile(r"[0-9a-f]{16}-[0-9]+\.npz")


def _parts(out: Path) -> int:
    """Finished runs stored for ``out`` (not temporary files being written)."""
    return sum(1 for p in parts_folder(out).glob("*") if PART.fullmatch(p.name))


def _wait_for_parts(proc: subprocess.Popen[str], out: Path, count: int,
                    timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while _parts(out) < count:
        if proc.poll() is not None:
            raise AssertionError(f"sweep ended early ({proc.returncode}): "
                                 f"{proc.communicate()[1]}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"no {count} parts after {timeout} s")
        time.sleep(0.02)


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def test_cli_survives_ctrl_c_and_sigkill(tmp_path: Path, tiny_config: Path, cli) -> None:  # type: ignore[no-untyped-def]
    args = ["waterfall", "--severity", "de2", "--speeds", "100:300:40", "--config",
            str(tiny_config), "--duration", "0.2", "--settle", "0.1", "--max-frequency", "300"]
    out = tmp_path / "kill.nc"

    # Ctrl-C: one line saying how many runs are kept, status 130.
    proc = cli.start([*args, "--out", str(out), "--workers", "1"], tmp_path)
    _wait_for_parts(proc, out, 1)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    kept = _parts(out)
    assert 1 <= kept < 6 and not out.exists()
    lines = message_lines(stderr)  # the plain progress lines aside
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"interrupted: {kept} of 6 runs kept in ")
    assert "run the same command again to resume" in lines[0]

    # SIGKILL in the middle, with a pool of worker processes.
    proc = cli.start([*args, "--out", str(out), "--workers", "2"], tmp_path)
    _wait_for_parts(proc, out, kept + 1)
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    kept_after_kill = _parts(out)
    completed = out.exists()  # the last runs finished before the kill landed
    # Observed progress only: at least one more part than before (the resume below counts
    # what is on disk).
    assert completed or kept < kept_after_kill <= 6
    deadline = time.monotonic() + 120  # a guard against a hang, not a measurement
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers), "worker processes outlived the sweep"

    # The same command finishes the rest.
    done = cli.run([*args, "--out", str(out), "--workers", "1"], tmp_path)
    assert done.returncode == 0, done.stderr
    if not completed:
        assert f"resuming: {kept_after_kill} of 6 runs already finished" in done.stderr
    assert not parts_folder(out).exists()

    # An uninterrupted run gives bit-identical arrays.
    whole = tmp_path / "whole.nc"
    ref = cli.run([*args, "--out", str(whole), "--workers", "2"], tmp_path)
    assert ref.returncode == 0, ref.stderr
    assert "resuming" not in ref.stderr
    assert_bit_identical(read_dataset(out).load(), read_dataset(whole).load())
