"""Where a sweep's independent tasks run: this machine, or a Ray cluster.

An engine maps a pure function over task tuples and yields (task, result) as each
finishes, so a sweep writes results as they come and an interruption loses little.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed


class LocalEngine:
    """Tasks one after another in this process (the MCMC kernel spreads each over the cores)."""

    def __init__(self, fn: Callable):
        self.fn = fn

    def map(self, tasks: Iterable[tuple]) -> Iterator[tuple[tuple, object]]:
        for task in tasks:
            yield task, self.fn(*task)


class RayEngine:
    """Tasks as Ray tasks on a cluster (`address`), or on a local Ray instance.

    A task takes one CPU and its compiled kernel one thread (NUMBA_NUM_THREADS=1 in the
    job's environment): Ray fills a node with as many tasks as it has cores, where
    tasks that each spread over every core would oversubscribe it."""

    def __init__(self, fn: Callable, address: str | None = None):
        try:
            import ray
        except ImportError:
            raise RuntimeError("the ray engine needs Ray: pip install 'rcsim[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            ray.init(
                address=address,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"NUMBA_NUM_THREADS": "1"}},
            )
        self.remote = ray.remote(num_cpus=1)(fn)

    def map(self, tasks: Iterable[tuple]) -> Iterator[tuple[tuple, object]]:
        pending = {self.remote.remote(*t): t for t in tasks}
        while pending:
            done, _ = self.ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), self.ray.get(ref)


class ProcessEngine:
    """Tasks in worker processes of this machine, one per core: a bed run is one thread,
    so a sweep of them uses the other cores only this way. Workers are spawned (not
    forked) so none inherits a GL context or the parent's signal handlers; an
    interruption stops them without waiting for their runs."""

    def __init__(self, fn: Callable, workers: int | None = None):
        self.fn = fn
        self.workers = workers or os.cpu_count() or 1

    def map(self, tasks: Iterable[tuple]) -> Iterator[tuple[tuple, object]]:
        tasks = list(tasks)
        if not tasks:
            return
        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(min(self.workers, len(tasks)), mp_context=ctx)
        try:
            futures = {pool.submit(self.fn, *t): t for t in tasks}
            for f in as_completed(futures):
                yield futures[f], f.result()
        except BaseException:
            for p in list(getattr(pool, "_processes", {}).values()):
                p.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


def engine(kind: str, fn: Callable, address: str | None = None):
    """The engine a `--engine` option names."""
    if kind == "ray":
        return RayEngine(fn, address)
    return ProcessEngine(fn) if kind == "processes" else LocalEngine(fn)
