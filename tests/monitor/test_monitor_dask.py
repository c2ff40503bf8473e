"""``ingest --scheduler``: the analyses of a folder run on a real dask cluster (a scheduler
and a worker process on 127.0.0.1) and store the same as the local ingest."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from monitor_history import write_week

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dask_cluster import local_cluster


def _trend(main, dbfile):
    r = main(["monitor", "trend", "--machine", "F1", "--position", "A", "--db", dbfile,
              "--json"])
    assert r.code == 0, r.stderr
    return [{k: v for k, v in x.items() if k != "id"} for x in json.loads(r.stdout)
            ["recordings"]]


@pytest.mark.slow  # starting the cluster's processes takes most of its 20-40 s
def test_a_folder_on_a_dask_cluster_stores_what_the_local_ingest_does(tmp_path,
                                                                      millvib_main):
    folder = tmp_path / "rec"
    for w in range(3):
        write_week(folder, w, -4.0 if w == 2 else None, 1200.0)
    args = ["monitor", "ingest", folder, "--machine", "F1", "--position", "A", "--fs", 25600,
            "--speed", 1200]
    with local_cluster(tmp_path, 1) as cluster:
        address = json.loads(cluster.scheduler_file.read_text())["address"]
        r = millvib_main([*args, "--scheduler", address, "--db", tmp_path / "dask.db"])
    assert r.code == 0, r.stderr
    assert "3 stored" in r.stdout
    local = millvib_main([*args, "--workers", "1", "--db", tmp_path / "local.db"])
    assert local.code == 0, local.stderr
    assert _trend(millvib_main, tmp_path / "dask.db") == _trend(millvib_main,
                                                               tmp_path / "local.db")
