"""Sweeps on a real dask.distributed cluster: a scheduler and two worker processes (no nanny)
on 127.0.0.1, started here as subprocesses with a scheduler file. The cluster's result must
equal the local one, also when a worker is killed in the middle of the sweep."""

from __future__ import annotations

import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dask_cluster import Cluster, local_cluster
from millvib.cli import main
from millvib.errors import MillvibError
from millvib.io import read_dataset
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.sweep import SweepProgress, SweepSpec, connect_dask, make_spec, run_sweep

pytest.importorskip("distributed")

#: As conftest.TINY (module-scoped fixtures cannot take a session fixture's value here).
TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)
SPEEDS = (100.0, 140.0, 180.0, 220.0, 260.0, 300.0)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    with local_cluster(tmp_path_factory.mktemp("dask"), 2) as started:
        client = connect_dask(scheduler_file=started.scheduler_file)
        try:
            client.wait_for_workers(2, timeout=60)
        finally:
            client.close()
        yield started


@pytest.fixture(scope="module")
def spec() -> SweepSpec:
    base = Parameters().with_fault(CompoundFault.preset("de2"))
    return make_spec(base, TINY, {"speed_rpm": SPEEDS}, 300.0, kind="waterfall",
                     duration_s=0.2, settle_s=0.1)


@pytest.fixture(scope="module")
def local(spec: SweepSpec) -> xr.Dataset:
    return run_sweep(spec, workers=1)


def test_cli_on_cluster_equals_local(cluster: Cluster, local: xr.Dataset, tmp_path: Path
                                     ) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text('[run]\nbackend = "reference"\nsteps_per_period = 8\n'
                      "steps_per_event = 4\n", encoding="utf-8")
    out = tmp_path / "cluster.nc"
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from millvib.cli import main; sys.exit(main())",
         "waterfall", "--severity", "de2", "--speeds", "100:300:40", "--config", str(config),
         "--duration", "0.2", "--settle", "0.1", "--max-frequency", "300",
         "--scheduler-file", str(cluster.scheduler_file), "--out", str(out)],
        cwd=tmp_path, capture_output=True, text=True, timeout=180, check=False)
    assert proc.returncode == 0, proc.stderr
    xr.testing.assert_identical(read_dataset(out).load(), local)


def test_worker_killed_mid_sweep(cluster: Cluster, local: xr.Dataset, spec: SweepSpec,
                                 tmp_path: Path) -> None:
    victim = cluster.workers[0]
    killed: list[SweepProgress] = []

    def kill_first_worker(p: SweepProgress) -> None:
        if p.done >= 1 and not killed:
            victim.send_signal(signal.SIGKILL)
            killed.append(p)

    client = connect_dask(scheduler_file=cluster.scheduler_file)
    try:
        ds = run_sweep(spec, client=client, parts=tmp_path / "k.parts",
                       progress=kill_first_worker)
    finally:
        client.close()
    assert killed and killed[0].done < killed[0].total  # killed while runs were left
    assert victim.wait(timeout=20) == -signal.SIGKILL
    for name in ("amplitude", "x2_p2p", "x2_mean", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis"):
        np.testing.assert_array_equal(ds[name].values, local[name].values, err_msg=name)
    xr.testing.assert_identical(ds, local)


def test_unreachable_scheduler_is_one_line() -> None:
    with pytest.raises(MillvibError, match=r"^scheduler = 'tcp://127.0.0.1:9': cannot "
                                           r"connect to the dask scheduler"):
        connect_dask("tcp://127.0.0.1:9", timeout_s=1.0)


def test_missing_scheduler_file_is_refused_before_computing(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]
                                                            ) -> None:
    code = main(["waterfall", "--speeds", "100", "--out", str(tmp_path / "x.nc"),
                 "--scheduler-file", str(tmp_path / "nope.json")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: --scheduler-file = ") and "no such file" in err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "x.nc.parts").exists()
