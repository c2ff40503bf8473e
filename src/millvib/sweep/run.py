"""Running a sweep: plan, resume from the part store, execute, assemble, write.

:func:`run_sweep` hands chunks of points to an executor (see
:mod:`millvib.sweep.executors`) and stores each finished run in the part store before
reporting it done, so a sweep killed at any moment resumes where it stopped and gives
bit-identical arrays. :func:`run_to_file` adds the result file (written atomically) and
removes the parts once it is written.
"""

from __future__ import annotations

import dataclasses
import errno
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from millvib.errors import MillvibError
from millvib.files import WriteError
from millvib.integrate.engines import engine
from millvib.simulate import PointResult
from millvib.sweep.assemble import assemble
from millvib.sweep.executors import (
    DASK_IDLE_TIMEOUT_S,
    SweepDivergedError,
    SweepInterrupted,
    SweepProgress,
    chunks_of,
    default_chunk_size,
    run_dask,
    run_local,
    stream_local,
)
from millvib.sweep.plan import SweepPlan, plan_sweep
from millvib.sweep.spec import SweepSpec
from millvib.sweep.store import PartStore, parts_folder

if TYPE_CHECKING:
    import xarray as xr


def conform(result: PointResult, plan: SweepPlan, index: int) -> PointResult:
    """Check run ``index``'s spectrum against the sweep's shared grid and keep its first
    ``n_bins`` bins."""
    n = plan.n_bins
    f = np.asarray(result.frequency_hz)
    if f.size < n or not np.allclose(f[:n], plan.frequency_hz, rtol=1e-9, atol=0.0):
        raise MillvibError(  # pragma: no cover - guarded by plan_sweep
            f"run {index}: its spectrum does not share the sweep's frequency grid")
    return dataclasses.replace(result, frequency_hz=plan.frequency_hz,
                               amplitude=np.asarray(result.amplitude[:n], dtype=float))


def run_sweep(
    spec: SweepSpec,
    *,
    parts: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    client: Any = None,
    progress: Callable[[SweepProgress], None] | None = None,
    notify: Callable[[str], None] | None = None,
    plan: SweepPlan | None = None,
    dask_timeout_s: float = DASK_IDLE_TIMEOUT_S,
) -> xr.Dataset:
    """Run every point of ``spec`` and return the result Dataset.

    ``parts`` is a folder for finished runs (resume; see :class:`PartStore`); ``workers``
    the local processes for the reference backend (default: all cores; they are spawned, so
    a script that calls this needs the ``if __name__ == "__main__":`` guard); ``client`` a
    dask.distributed Client to run the chunks on instead (see :func:`connect_dask`), which
    gives up after ``dask_timeout_s`` seconds without any worker [s].
    ``progress`` is called after each stored run, ``notify`` with one-line messages.
    A KeyboardInterrupt ends as :class:`SweepInterrupted` with the count of kept runs; a
    diverged run as :class:`SweepDivergedError` naming the point's coordinates.
    """
    if not isinstance(spec, SweepSpec):
        raise TypeError(f"spec: expected a millvib.sweep.SweepSpec (from make_spec), got "
                        f"{type(spec).__name__}")
    plan = plan_sweep(spec) if plan is None else plan
    n = spec.size
    steps = plan.steps
    results: list[PointResult | None] = [None] * n
    store = None if parts is None else PartStore(parts, spec, plan.n_bins)
    try:
        if store is not None:
            for index, result in store.open(notify).items():
                results[index] = dataclasses.replace(result, frequency_hz=plan.frequency_hz)
        todo = [i for i in range(n) if results[i] is None]
        resumed = n - len(todo)
        if resumed and notify is not None:
            notify(f"resuming: {resumed} of {n} runs already finished in {parts}")
        done_steps = sum(steps[i] for i in range(n) if results[i] is not None)
        total_steps = sum(steps)
        done = resumed
        if progress is not None:
            progress(SweepProgress(done, n, done_steps, total_steps, resumed))
        if client is None and engine(spec.settings.backend, "settings.backend").batched:
            # one batch over all cores, run by run (the batch orders the runs itself)
            runner = stream_local(todo, plan.points, plan.plans, spec.settings,
                                  plan.request_max_hz)
        else:
            size = chunk_size or default_chunk_size(spec.settings.backend)
            chunks = chunks_of(todo, steps, max(1, size))
            if client is None:
                runner = run_local(chunks, plan.points, spec.settings, plan.request_max_hz,
                                   workers if workers is not None else (os.cpu_count() or 1))
            else:
                runner = run_dask(chunks, plan.points, spec.settings, plan.request_max_hz,
                                  client, spec.digest, idle_timeout_s=dask_timeout_s)
        try:
            for chunk, chunk_results in runner:
                for index, raw in zip(chunk, chunk_results, strict=True):
                    result = conform(raw, plan, index)
                    if store is not None:
                        _store(store, index, result, results, notify)
                    results[index] = result
                    done += 1
                    done_steps += steps[index]
                    if progress is not None:
                        progress(SweepProgress(done, n, done_steps, total_steps, resumed))
        except KeyboardInterrupt:
            # Count what is on disk: the interrupt may land between storing a part and
            # recording it in memory.
            kept = (sum(r is not None for r in results) if store is None
                    else len(store.finished()))
            raise SweepInterrupted(kept, n, None if store is None else store.folder) from None
        except SweepDivergedError as exc:
            raise SweepDivergedError(exc.index, exc.detail, spec.describe_point(exc.index)
                                ) from None
        finally:
            close = getattr(runner, "close", None)
            if close is not None:
                close()
    finally:
        if store is not None:
            store.close()
    return assemble(plan, [r for r in results if r is not None])


def _store(store: PartStore, index: int, result: PointResult,
           results: Sequence[PointResult | None], notify: Callable[[str], None] | None) -> None:
    """Save one finished run. A vanished parts folder (or output folder) is recreated and
    every finished run stored again; any other failure to write (a full disk) stops the
    sweep with one line saying how many runs are kept for the resume."""
    try:
        try:
            store.save(index, result)
        except WriteError as exc:
            if exc.errno != errno.ENOENT or store.folder.exists():
                raise
            store.recreate()
            kept = [(i, r) for i, r in enumerate(results) if r is not None]
            for i, r in kept:
                store.save(i, r)
            store.save(index, result)
            if notify is not None:
                notify(f"{store.folder} vanished during the sweep; recreated it and stored "
                       f"the {len(kept) + 1} finished runs again")
    except (OSError, WriteError) as exc:
        kept_n = len(store.finished()) if store.folder.is_dir() else 0
        raise MillvibError(
            f"cannot store a finished run in {str(store.folder)!r}: "
            f"{exc.strerror or exc}; {kept_n} of {store.spec.size} runs are kept there; "
            "fix the cause and run the same command again to resume") from None


def run_to_file(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    **kwargs: Any,
) -> tuple[xr.Dataset, Path]:
    """:func:`run_sweep` with parts in ``<out>.parts``, then write ``out`` atomically
    (NetCDF .nc or zarr .zarr) and remove the parts. Returns the Dataset and the path.
    The output path is checked (see :func:`millvib.io.check_output_path`) before any run."""
    from millvib.io import check_output_path, write_dataset

    check_output_path(out, "out")
    parts = parts_folder(out)
    ds = run_sweep(spec, parts=parts, **kwargs)
    path = write_dataset(ds, out)
    PartStore(parts, spec, 0).remove()
    return ds, path
