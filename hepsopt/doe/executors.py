"""Where tasks run: in this process, a pool of spawned processes or a Dask cluster."""

from __future__ import annotations

import collections
import itertools
import multiprocessing as mp
import re
import sys
import types
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from .. import interrupt
from ..errors import InputError


def require_dask() -> None:
    """Raise an :class:`InputError` when dask.distributed is not installed."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise InputError("--scheduler/--dask-local need dask.distributed: pip install 'hepsopt[dask]'") from None


class _WorkerProcess(mp.context.SpawnProcess):
    """A spawned worker that does not re-run the parent's ``__main__``: the tasks are functions of this
    module, so a script calling :func:`run_sweep` needs no ``if __name__ == "__main__"`` guard, and its
    top level is not executed again in every worker."""

    @staticmethod
    def _Popen(process_obj: Any) -> Any:  # noqa: N802 (multiprocessing's name)
        main = sys.modules["__main__"]
        sys.modules["__main__"] = types.ModuleType("__main__")
        try:
            return mp.context.SpawnProcess._Popen(process_obj)
        finally:
            sys.modules["__main__"] = main


class _WorkerContext(mp.context.SpawnContext):
    Process = _WorkerProcess


#: what a Dask scheduler's address looks like: PROTOCOL://HOST:PORT (or HOST:PORT)
_SCHEDULER = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):\d{1,5}$")


def check_executor_flags(workers: int | None, scheduler: str | None, dask_local: int | None) -> None:
    """One line, before any work, for flags that contradict each other or a scheduler address that is not
    one: ``--workers`` (local processes), ``--scheduler`` (a running Dask cluster, whose workers are its
    own) and ``--dask-local`` (a Dask cluster of that many workers started here) choose how points run,
    one of them."""
    given = [f for f, v in (("--workers", workers), ("--scheduler", scheduler), ("--dask-local", dask_local))
             if v is not None]
    if len(given) > 1:
        raise InputError(f"{' and '.join(given)}: give one (--workers runs local processes, --scheduler a running "
                         "Dask cluster's workers, --dask-local a Dask cluster of that many workers here)")
    if scheduler is not None and not _SCHEDULER.match(scheduler.strip()):
        raise InputError(f"--scheduler {scheduler}: allowed a Dask scheduler's address, tcp://HOST:PORT")


def execute(fn: Callable[..., Any], tasks: list[tuple], workers: int = 1, scheduler: str | None = None,
            dask_local: int | None = None, chains: bool = False) -> Iterator[Any]:
    """``fn(*task)`` for every task, results in the order they finish: in this process, in a pool of
    ``workers`` processes or on a Dask cluster. ``chains``: the tasks are a path (each a neighbour of the one
    before): each worker process runs a contiguous stretch of it in order (:func:`_process_chains`; a Dask
    cluster schedules as it likes). Closing the iterator (or Ctrl-C while it runs) stops the workers;
    unfinished tasks are dropped, never reported."""
    if scheduler or dask_local:
        return _dask(fn, tasks, scheduler, dask_local)
    if workers > 1 and len(tasks) > 1:
        if chains:
            return _process_chains(fn, tasks, workers)
        return _process_pool(fn, tasks, workers)
    return (fn(*task) for task in tasks)


def drain(fn: Callable[..., Any], tasks: list[tuple], each: Callable[[Any], None], workers: int = 1,
          scheduler: str | None = None, dask_local: int | None = None, chains: bool = False) -> bool:
    """Run the tasks (:func:`execute`) and hand every result to ``each`` as it finishes (to store it).
    Returns whether Ctrl-C stopped the run: then the tasks in flight are dropped and the workers stopped."""
    results = execute(fn, tasks, workers, scheduler, dask_local, chains)
    try:
        for result in results:
            each(result)
    except KeyboardInterrupt:
        return True
    finally:
        results.close()
    return False


def _pool(workers: int) -> ProcessPoolExecutor:
    # the workers ignore SIGINT: the parent alone decides, and terminates them with their half-done tasks
    return ProcessPoolExecutor(max_workers=workers, mp_context=_WorkerContext(), initializer=interrupt.ignore_in_worker)


def _stop(pools: list[ProcessPoolExecutor], pending: Any) -> None:
    """Shut the pools down; with tasks still ``pending``, terminate their processes (the tasks are abandoned)."""
    processes = [p for pool in pools for p in getattr(pool, "_processes", {}).values()] if pending else []
    for fut in pending:
        fut.cancel()
    for pool in pools:
        pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:  # stopped, not waited for: their tasks are abandoned
        proc.terminate()
    for proc in processes:
        proc.join(5)


def _process_chains(fn: Callable[..., Any], tasks: list[tuple], workers: int) -> Iterator[Any]:
    """The path ``tasks`` cut into ``workers`` contiguous stretches, each run in order by its own process (one
    task in flight each), so that every task follows its neighbour in the same process. A process whose stretch
    is done takes the last task of the longest stretch left, and so walks that one backwards from its end."""
    n = min(workers, len(tasks))
    bounds = [round(i * len(tasks) / n) for i in range(n + 1)]
    stretches = [collections.deque(tasks[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    pools = [_pool(1) for _ in range(n)]
    pending: dict[Future, int] = {}

    def submit(i: int) -> None:
        own = stretches[i]
        longest = max(stretches, key=len)
        task = own.popleft() if own else (longest.pop() if longest else None)
        if task is not None:
            pending[pools[i].submit(fn, *task)] = i

    try:
        for i in range(n):
            submit(i)
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i = pending.pop(fut)
                yield fut.result()
                submit(i)
    finally:
        _stop(pools, pending)


def _process_pool(fn: Callable[..., Any], tasks: list[tuple], workers: int) -> Iterator[Any]:
    pool = _pool(min(workers, len(tasks)))
    pending: set[Future] = set()
    it = iter(tasks)
    try:
        for task in itertools.islice(it, 2 * workers):
            pending.add(pool.submit(fn, *task))
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(fn, *nxt))
    finally:
        _stop([pool], pending)


def _dask(fn: Callable[..., Any], tasks: list[tuple], scheduler: str | None, local_workers: int | None
          ) -> Iterator[Any]:
    require_dask()
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=int(local_workers or 1), threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=":0")
        client = Client(cluster)
    futures = []
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or int(local_workers or 1))
        it = iter(tasks)
        futures = [client.submit(fn, *t, pure=False) for t in itertools.islice(it, 2 * n_workers)]
        queue = as_completed(futures)
        for fut in queue:
            yield fut.result()
            nxt = next(it, None)
            if nxt is not None:
                futures.append(client.submit(fn, *nxt, pure=False))
                queue.add(futures[-1])
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()
