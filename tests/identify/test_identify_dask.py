"""Candidates evaluated on a dask cluster give the same misfits as on the local cores."""

from __future__ import annotations

import warnings

import numpy as np
from identify_recordings import DAQ_HZ, recording

import millvib
from millvib.identify import FitWarning


def test_dask_equals_local() -> None:
    from distributed import Client, LocalCluster

    x = recording(3.0, 300.0, 300.0, duration_s=2.4)
    with warnings.catch_warnings():
        # budget 12 cannot converge: the poor-fit warning is expected and not the point
        warnings.simplefilter("ignore", FitWarning)
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            on_dask = millvib.identify(x, DAQ_HZ, 300.0, budget=12, client=client)
        local = millvib.identify(x, DAQ_HZ, 300.0, budget=12)
    assert on_dask.evaluations == local.evaluations
    np.testing.assert_allclose(on_dask.misfits, local.misfits, rtol=1e-12)
