"""``ingest --size``: the fit of ``identify`` is stored with the recording and ``trend``
gives it with its range (a model run of known sizes, as in the identification tests)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "identify"))

from identify_recordings import DAQ_HZ, recording


@pytest.mark.slow
def test_size_is_stored_and_trended(tmp_path, millvib_main):
    path = tmp_path / "sized.npy"
    np.save(path, recording(3.0, 300.0, 1000.0, duration_s=1.6))
    dbfile = tmp_path / "m.db"
    r = millvib_main(["monitor", "ingest", path, "--machine", "R1", "--position", "WR",
                      "--fs", DAQ_HZ, "--speed", 1000, "--size", "--budget", 12, "--db",
                      dbfile, "--time", "2026-01-01T00:00:00"])
    assert r.code == 0, r.stderr
    t = millvib_main(["monitor", "trend", "--machine", "R1", "--position", "WR", "--feature",
                      "size", "--db", dbfile, "--json"])
    assert t.code == 0, t.stderr
    (rec,) = json.loads(t.stdout)["recordings"]
    size = rec["size"]
    assert set(size) == {"outer_width_mm", "inner_area_mm2"}
    for v in size.values():
        assert v["low"] <= v["value"] <= v["high"]
    # What is stored is what 'millvib identify' gives for the same recording and budget.
    ident = millvib_main(["identify", path, "--fs", DAQ_HZ, "--speed", 1000, "--budget", 12,
                          "--json"])
    assert ident.code == 0, ident.stderr
    assert json.loads(ident.stdout)["estimate"] == size
