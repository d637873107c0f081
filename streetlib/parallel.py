"""Independent jobs (the tiles of a dataset) on a local process pool or a Dask cluster.

:func:`map_ordered` calls ``func(*shared, item)`` for every item and yields the
results in input order, whatever order the workers finish in, so a parallel
build writes exactly what a serial one writes. ``shared`` (the recipe and one
area's sources) is sent to each worker once, not with every job: a process
pool passes it to the worker initialiser (on Linux the forked workers inherit
it without pickling), a Dask cluster receives it once per worker
(``scatter(broadcast=True)``). Jobs are submitted a few per worker ahead of
the results being consumed, so memory stays bounded on large builds.

Dask is optional (``pip install 'streetlib[dask]'``); the process pool is the
standard library's.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from tqdm.auto import tqdm

from streetlib.errors import StreetlibError

#: with ``workers=None``, each worker gets at least this many jobs: starting a worker and
#: shipping it an area's sources costs about as much as rasterizing a dozen small tiles
MIN_JOBS_PER_WORKER = 16

#: jobs in flight per worker
AHEAD_PER_WORKER = 4

#: how long to try reaching a Dask scheduler
DASK_CONNECT_TIMEOUT = "30s"


def default_workers() -> int:
    """The number of CPU cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def resolve_workers(workers: int | None, n_jobs: int) -> int:
    """How many local worker processes to use for ``n_jobs`` jobs.

    ``None`` means all cores, but no more than ``n_jobs / MIN_JOBS_PER_WORKER``
    (a handful of jobs runs fastest in this process); an explicit number is
    taken as given, capped at ``n_jobs``. 1 means serial, in this process.
    """
    if workers is None:
        return max(1, min(default_workers(), n_jobs // MIN_JOBS_PER_WORKER))
    if workers < 1:
        raise StreetlibError(f"workers must be at least 1, got {workers}")
    return max(1, min(workers, n_jobs))


def map_ordered(
    func: Callable[..., Any],
    items: Sequence[Any],
    *,
    shared: tuple = (),
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "",
) -> Iterator[Any]:
    """``func(*shared, item)`` for each item, yielded in input order.

    Parameters
    ----------
    func : a module-level function (workers import it by name)
    items : the jobs' arguments
    shared : arguments common to every job, sent to each worker once
    workers : local processes (1: run here, serially); ignored with ``scheduler``
    scheduler : address of a Dask distributed scheduler (``tcp://host:8786``)
    progress : show a tqdm bar of finished jobs
    desc : the bar's label

    Raises
    ------
    StreetlibError
        When the Dask extra is missing or the scheduler cannot be reached; an
        exception raised by ``func`` is re-raised here as it is.
    """
    bar = tqdm(total=len(items), desc=desc, unit="tile", disable=not progress)
    results: Iterator[Any] = iter(())
    try:
        if scheduler is not None:
            results = _dask_map(func, items, shared, scheduler)
        elif workers > 1:
            results = _pool_map(func, items, shared, workers)
        else:
            results = (func(*shared, item) for item in items)
        for result in results:
            bar.update(1)
            yield result
    finally:
        # stop the workers now, not when the generator is garbage-collected
        close = getattr(results, "close", None)
        if close is not None:
            close()
        bar.close()


# --------------------------------------------------------------------------- process pool

_FUNC: Callable[..., Any] | None = None
_SHARED: tuple = ()


def _init_worker(func: Callable[..., Any], shared: tuple, parent: int) -> None:
    global _FUNC, _SHARED
    _end_with_parent(parent)
    _FUNC, _SHARED = func, shared


def _end_with_parent(parent: int) -> None:
    """Have the kernel end this worker when the process that started it dies (Linux ``PR_SET_PDEATHSIG``).

    A pool's workers wait for jobs on a pipe; when their parent is killed (SIGKILL, out of
    memory) nobody closes it, and they would sleep on as orphans holding their memory.
    """
    import ctypes
    import signal
    import sys

    if sys.platform != "linux":
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _run_in_worker(item: Any) -> Any:
    assert _FUNC is not None
    return _FUNC(*_SHARED, item)


def _pool_map(func, items, shared, workers) -> Iterator[Any]:
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(func, shared, os.getpid()))
    try:
        yield from _in_order(lambda item: pool.submit(_run_in_worker, item), items, AHEAD_PER_WORKER * workers,
                             cancel=lambda futures: [f.cancel() for f in futures])
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _in_order(submit, items: Iterable[Any], ahead: int, *, cancel) -> Iterator[Any]:
    """Submit jobs ``ahead`` at a time and yield their results in submission order."""
    pending: deque = deque()
    iterator = iter(items)
    try:
        for item in iterator:
            pending.append(submit(item))
            if len(pending) >= ahead:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        if pending:
            cancel(list(pending))


# --------------------------------------------------------------------------- dask


def _run_with_shared(func: Callable[..., Any], shared: tuple, item: Any) -> Any:
    return func(*shared, item)


def _dask_map(func, items, shared, scheduler: str) -> Iterator[Any]:
    try:
        from distributed import Client
    except ImportError:
        raise StreetlibError(
            "--scheduler needs the optional Dask dependencies: pip install 'streetlib[dask]'"
        ) from None
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise StreetlibError(f"cannot connect to the Dask scheduler at {scheduler}: {error}") from None
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        # one copy of the area's sources per worker, instead of one per job
        (shared_future,) = client.scatter([shared], broadcast=True, hash=False)
        yield from _in_order(
            lambda item: client.submit(_run_with_shared, func, shared_future, item, pure=False),
            items,
            AHEAD_PER_WORKER * n_workers,
            cancel=client.cancel,
        )
    finally:
        client.close()
