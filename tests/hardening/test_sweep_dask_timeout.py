"""A dask sweep whose last worker dies stops with one line and keeps its finished runs, instead
of waiting forever. The worker is killed once the first run is stored (observed progress)."""

from __future__ import annotations

import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from dask_cluster import local_cluster
from millvib.errors import MillvibError
from millvib.parameters import Parameters, SolverSettings
from millvib.sweep import SweepProgress, connect_dask, make_spec, run_sweep

pytest.importorskip("distributed")

TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)


@pytest.fixture
def one_worker(tmp_path: Path) -> Iterator[tuple[Path, subprocess.Popen[bytes]]]:
    with local_cluster(tmp_path, 1) as cluster:
        yield cluster.scheduler_file, cluster.workers[0]


def test_last_worker_dying_stops_the_sweep_and_keeps_runs(
        one_worker: tuple[Path, subprocess.Popen[bytes]], tmp_path: Path) -> None:
    scheduler_file, worker = one_worker
    spec = make_spec(Parameters(), TINY, {"speed_rpm": [100, 150, 200, 250]}, 300.0,
                     duration_s=0.2, settle_s=0.1)
    killed: list[SweepProgress] = []

    def kill_the_worker(p: SweepProgress) -> None:
        if p.done >= 1 and not killed:
            worker.send_signal(signal.SIGKILL)
            worker.wait(timeout=20)
            killed.append(p)

    client = connect_dask(scheduler_file=scheduler_file)
    try:
        client.wait_for_workers(1, timeout=60)
        with pytest.raises(MillvibError) as info:
            run_sweep(spec, client=client, parts=tmp_path / "k.parts",
                      progress=kill_the_worker, dask_timeout_s=0.5)
    finally:
        client.close()
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("no dask worker has been connected for 0.5 s")
    assert "finished runs are kept" in message and "raise dask_timeout_s" in message
    assert killed and killed[0].done < killed[0].total
    assert len(list((tmp_path / "k.parts").glob("*.npz"))) >= killed[0].done
