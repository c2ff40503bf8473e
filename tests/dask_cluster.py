"""A real dask.distributed cluster for the tests: a scheduler and worker processes (no nanny)
on 127.0.0.1, started as subprocesses with a scheduler file, stopped (and their log closed)
when the context ends."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Cluster:
    scheduler_file: Path
    scheduler: subprocess.Popen[bytes]
    workers: list[subprocess.Popen[bytes]]


@contextmanager
def local_cluster(folder: Path, n_workers: int) -> Iterator[Cluster]:
    """Start the scheduler, wait for its file (the deadline only guards against a hang),
    start ``n_workers`` single-threaded workers named worker-0, worker-1, ..."""
    scheduler_file = folder / "scheduler.json"
    log = open(folder / "cluster.log", "wb")  # closed below
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file)],
            stdout=log, stderr=log, cwd=folder))
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline, "the dask scheduler did not start"
            time.sleep(0.05)
        for i in range(n_workers):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                 str(scheduler_file), "--nworkers", "1", "--nthreads", "1", "--no-nanny",
                 "--no-dashboard", "--host", "127.0.0.1", "--name", f"worker-{i}",
                 "--local-directory", str(folder)],
                stdout=log, stderr=log, cwd=folder))
        yield Cluster(scheduler_file, procs[0], procs[1:])
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        log.close()
