"""Where a sweep's chunks run: in this process, a local process pool, or a dask cluster.

Each executor yields ``(chunk, results)`` as chunks finish. The process pool's workers ignore
Ctrl-C and exit when the parent dies (a watchdog thread). On dask, a sweep stops with a
one-line :class:`~millvib.errors.MillvibError` when no chunk finishes for
:data:`DASK_IDLE_TIMEOUT_S` seconds while no worker is connected (the last worker died), so it
never waits forever; finished runs are kept. A run that diverges is reported as a
:class:`SweepDivergedError` naming the sweep point.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import threading
import time
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from millvib.errors import IntegrationError, MillvibError
from millvib.integrate.engines import engine
from millvib.parameters import Parameters, SolverSettings
from millvib.simulate import PointResult, ResolutionWarning, RunPlan, run_many

#: Seconds a dask sweep waits with no worker connected before it gives up (the default of
#: ``dask_timeout_s``); finished runs stay in the parts folder.
DASK_IDLE_TIMEOUT_S = 120.0
#: Seconds to wait for a dask scheduler to answer when connecting (the TCP connection and the
#: scheduler's first message, then dask's own handshake): a scheduler on a working network
#: answers within milliseconds.
DASK_CONNECT_TIMEOUT_S = 5.0

Chunks = list[list[int]]
Runner = Iterator[tuple[list[int], list[PointResult]]]


@dataclass(frozen=True)
class SweepProgress:
    """How far a sweep is: runs done of total, and the same weighted by time steps."""

    done: int
    total: int
    done_steps: int
    total_steps: int
    resumed: int  #: runs that were already finished when this execution started


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by the user; ``kept`` finished runs are stored in ``folder``."""

    def __init__(self, kept: int, total: int, folder: Path | None) -> None:
        super().__init__(f"{kept} of {total} runs kept")
        self.kept, self.total, self.folder = kept, total, folder


class SweepDivergedError(IntegrationError):
    """The integration of one sweep point diverged; ``index`` is the point (C order) and
    ``detail`` the integrator's message without its advice."""

    def __init__(self, index: int, detail: str, point: str = "") -> None:
        self.index, self.detail, self.point = index, detail, point
        where = f"sweep point {index}" + (f" ({point})" if point else "")
        super().__init__(f"{where}: {detail}; use a smaller time step (settings dt_s, or a "
                         "larger steps_per_period / steps_per_event)")

    def __reduce__(self) -> tuple[Any, ...]:  # raised in worker processes: must pickle
        return (type(self), (self.index, self.detail, self.point))


def _detail(exc: IntegrationError) -> str:
    text = str(exc)
    for advice in ("; try a smaller dt_s",):
        text = text.replace(advice, "")
    return text


def _run_chunk(points: list[Parameters], settings: SolverSettings, max_frequency_hz: float,
               threads: int | None = None, indices: list[int] | None = None
               ) -> list[PointResult]:
    """Run one chunk of points (in a worker process, on a dask worker, or here); ``threads``
    bounds the fast backend's threads (1 on dask, whose workers run tasks side by side).
    A divergence is raised as :class:`SweepDivergedError` naming the point that diverged."""
    with warnings.catch_warnings():
        # Reported once for the whole sweep by plan_sweep.
        warnings.simplefilter("ignore", ResolutionWarning)
        try:
            return run_many(points, settings, max_frequency_hz, threads=threads)
        except IntegrationError as exc:
            if isinstance(exc, SweepDivergedError):
                raise
            raise _named(exc, list(range(len(points))) if indices is None else indices
                         ) from None


def _named(exc: IntegrationError, indices: Sequence[int]) -> SweepDivergedError:
    """The divergence of run ``exc.run_index`` of a batch (run_many names it) as the sweep
    point ``indices[run_index]``."""
    if exc.run_index is None:  # pragma: no cover - run_many names the run on both backends
        raise exc
    return SweepDivergedError(indices[exc.run_index], _detail(exc))


def chunks_of(todo: list[int], steps: Sequence[int], size: int) -> Chunks:
    """Pending points, longest runs first, in chunks of ``size``."""
    order = sorted(todo, key=lambda i: (-steps[i], i))
    return [order[k : k + size] for k in range(0, len(order), size)]


def _worker_init(parent_pid: int, abort: Any) -> None:
    """Worker processes ignore Ctrl-C (the parent handles it) and exit when the parent
    dies or asks them to stop."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            if abort.wait(0.2) or os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="millvib-watchdog", daemon=True).start()


def stream_local(todo: Sequence[int], points: Sequence[Parameters],
                 plans: Sequence[RunPlan], settings: SolverSettings, max_hz: float) -> Runner:
    """The fast backend in this process: every pending run in one batch on all cores (no
    chunk boundaries to idle at), each yielded as ``([index], [result])`` the moment it
    finishes. ``plans`` are the sweep's plans (not computed again). When the consumer stops
    (Ctrl-C, an error), runs not yet started are skipped, and this returns once the runs in
    progress have ended."""
    if not todo:
        return
    done: queue.Queue[tuple[int, PointResult] | BaseException | None] = queue.Queue()
    cancel = threading.Event()
    subset = [points[i] for i in todo]

    def batch() -> None:
        try:  # with the plans given, run_many plans nothing and so warns of nothing
            run_many(subset, settings, max_hz, plans=[plans[i] for i in todo],
                     on_result=lambda k, r: done.put((k, r)), cancel=cancel)
        except BaseException as exc:  # handed to the consumer's thread
            done.put(exc)
        else:
            done.put(None)

    worker = threading.Thread(target=batch, name="millvib-sweep", daemon=True)
    worker.start()
    try:
        while True:
            try:
                item = done.get(timeout=0.2)  # a timeout keeps Ctrl-C responsive
            except queue.Empty:
                continue
            if item is None:
                return
            if isinstance(item, IntegrationError):
                raise _named(item, todo) from None
            if isinstance(item, BaseException):
                raise item
            k, result = item
            yield [todo[k]], [result]
    finally:
        cancel.set()
        worker.join()  # the runs in progress finish; none starts after this


def run_local(chunks: Chunks, points: Sequence[Parameters], settings: SolverSettings,
              max_hz: float, workers: int) -> Runner:
    """Chunks in this process (one worker or one chunk), else in a spawned process pool."""
    if workers <= 1 or len(chunks) <= 1:
        for chunk in chunks:
            yield chunk, _run_chunk([points[i] for i in chunk], settings, max_hz,
                                    indices=chunk)
        return
    ctx = multiprocessing.get_context("spawn")
    abort = ctx.Event()
    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=ctx,
                               initializer=_worker_init, initargs=(os.getpid(), abort))
    try:
        pending: dict[Future[list[PointResult]], list[int]] = {
            pool.submit(_run_chunk, [points[i] for i in chunk], settings, max_hz, None,
                        chunk): chunk
            for chunk in chunks
        }
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: pending[f][0]):
                chunk = pending.pop(fut)
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    raise MillvibError(
                        "a worker process ended abruptly (out of memory, or killed); finished "
                        "runs are kept, run the same command again to resume") from None
                yield chunk, result
    except BaseException:
        abort.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _check_address(scheduler: str) -> None:
    """Refuse an address whose port cannot exist, at once (before any connection attempt)."""
    from urllib.parse import urlsplit

    try:
        port = urlsplit(scheduler if "://" in scheduler else f"tcp://{scheduler}").port
    except ValueError:
        raise MillvibError(f"scheduler = {scheduler!r}: not an address with a port in "
                           "0..65535, e.g. tcp://10.0.0.5:8786") from None
    if port is None:
        raise MillvibError(f"scheduler = {scheduler!r}: no port; give an address such as "
                           "tcp://10.0.0.5:8786")


def probe_scheduler(address: str, timeout_s: float, which: str) -> None:
    """Refuse, within ``timeout_s`` [s], a ``tcp://`` address where no dask scheduler
    answers: nothing listening, or something that accepts the connection and says nothing
    (a dask scheduler sends its handshake as soon as a connection is accepted). Other
    protocols (tls://, inproc://) are left to dask's own timeout."""
    import select
    import socket
    from urllib.parse import urlsplit

    url = urlsplit(address if "://" in address else f"tcp://{address}")
    if url.scheme != "tcp" or url.hostname is None or url.port is None:
        return
    try:
        with socket.create_connection((url.hostname, url.port), timeout=timeout_s) as sock:
            ready, _, _ = select.select([sock], [], [], timeout_s)
    except OSError as exc:
        why = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise MillvibError(f"{which}: cannot connect to the dask scheduler: {why} (waited at "
                           f"most {timeout_s:g} s)") from None
    if not ready:
        raise MillvibError(f"{which}: the address accepts connections but no dask scheduler "
                           f"answers there within {timeout_s:g} s; check the address and "
                           "port")


def connect_dask(scheduler: str | None = None, scheduler_file: str | os.PathLike[str] | None
                 = None, timeout_s: float = DASK_CONNECT_TIMEOUT_S) -> Any:
    """A dask.distributed Client of an existing cluster (address or scheduler file).
    Errors are one line naming ``scheduler`` or ``scheduler_file``; a scheduler that does
    not answer is refused after ``timeout_s`` [s] (:data:`DASK_CONNECT_TIMEOUT_S`, 5 s)."""
    if (scheduler is None) == (scheduler_file is None):
        raise MillvibError("give exactly one of scheduler (an address) and scheduler_file")
    import json

    from distributed import Client

    if scheduler is not None:
        _check_address(scheduler)
    which = (f"scheduler = {scheduler!r}" if scheduler is not None
             else f"scheduler_file = {os.fspath(scheduler_file or '')!r}")
    if scheduler_file is not None:
        path = Path(scheduler_file)
        if not path.is_file():
            raise MillvibError(f"{which}: no such file (written by 'dask scheduler "
                               "--scheduler-file FILE')")
        try:
            info = json.loads(path.read_text(encoding="utf-8"))
            address = info["address"]
            if not isinstance(address, str):
                raise TypeError(address)
        except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError):
            raise MillvibError(f"{which}: not a dask scheduler file (JSON with an "
                               "\"address\", written by 'dask scheduler --scheduler-file "
                               "FILE')") from None
        _check_address(address)
    probe_scheduler(scheduler if scheduler is not None else address, timeout_s, which)
    try:
        if scheduler_file is not None:
            return Client(scheduler_file=os.fspath(scheduler_file), timeout=timeout_s)
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError, TypeError, KeyError) as exc:
        if isinstance(exc, MillvibError):
            raise
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise MillvibError(f"{which}: cannot connect to the dask scheduler: {first}") from None


def _workers(client: Any) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # a scheduler that cannot answer has no workers for us
        return 0


def run_dask(chunks: Chunks, points: Sequence[Parameters], settings: SolverSettings,
             max_hz: float, client: Any, digest: str,
             idle_timeout_s: float = DASK_IDLE_TIMEOUT_S, poll_s: float = 1.0) -> Runner:
    """Chunks as tasks on a dask cluster; stops when no worker is connected for
    ``idle_timeout_s`` seconds while tasks are pending."""
    from distributed import wait as dask_wait

    futures = {}
    for chunk in chunks:
        key = f"millvib-sweep-{digest[:16]}-{chunk[0]:07d}"
        fut = client.submit(_run_chunk, [points[i] for i in chunk], settings, max_hz, 1,
                            chunk, key=key, pure=False)
        futures[fut.key] = (fut, chunk)
    try:
        pending = [f for f, _ in futures.values()]
        lonely_since: float | None = None
        while pending:
            try:
                done = dask_wait(pending, timeout=poll_s, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            if not done:
                if _workers(client) == 0:
                    lonely_since = lonely_since or time.monotonic()
                    if time.monotonic() - lonely_since > idle_timeout_s:
                        raise MillvibError(
                            f"no dask worker has been connected for {idle_timeout_s:g} s with "
                            f"{len(pending)} chunks left (the workers died?); finished runs "
                            "are kept, start workers and run the same command again to "
                            "resume, or raise dask_timeout_s to wait longer")
                else:
                    lonely_since = None
                continue
            pending = [f for f in pending if f not in done]
            for fut in sorted(done, key=lambda f: futures[f.key][1][0]):
                yield futures[fut.key][1], fut.result()
    except BaseException:
        client.cancel([f for f, _ in futures.values()])
        raise


def default_chunk_size(backend: str) -> int:
    """Points per chunk: 1 for the reference backend (the pool or the cluster spreads the
    points), 8 for the fast backend on dask (it parallelises inside a batch). A local fast
    sweep does not chunk (see :func:`stream_local`)."""
    return 8 if engine(backend).batched else 1
