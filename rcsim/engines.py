"""Where a sweep's independent tasks run: this machine, or a Ray cluster.

An engine maps a pure function over task tuples and yields (task, result) as each
finishes, so a sweep writes results as they come and an interruption loses little.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator


class LocalEngine:
    """Tasks one after another in this process (the MCMC kernel spreads each over the cores)."""

    def __init__(self, fn: Callable):
        self.fn = fn

    def map(self, tasks: Iterable[tuple]) -> Iterator[tuple[tuple, object]]:
        for task in tasks:
            yield task, self.fn(*task)


class RayEngine:
    """Tasks as Ray tasks on a cluster (`address`), or on a local Ray instance."""

    def __init__(self, fn: Callable, address: str | None = None):
        try:
            import ray
        except ImportError:
            raise RuntimeError("the ray engine needs Ray: pip install 'rcsim[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        self.remote = ray.remote(fn)

    def map(self, tasks: Iterable[tuple]) -> Iterator[tuple[tuple, object]]:
        pending = {self.remote.remote(*t): t for t in tasks}
        while pending:
            done, _ = self.ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), self.ray.get(ref)


def engine(kind: str, fn: Callable, address: str | None = None):
    """The engine a `--engine` option names."""
    return RayEngine(fn, address) if kind == "ray" else LocalEngine(fn)
