"""One executor interface for fanning out independent jobs (dataset shards, episodes).

``make_executor("process", workers=W)`` gives a local process pool (serial in-process when ``workers`` is 1,
which keeps tracebacks and profiling simple); ``make_executor("ray", address=…)`` runs the same jobs on a Ray
cluster (optional extra ``rtg[cluster]``). Jobs are plain top-level functions with picklable arguments; each
job builds its own PyBullet client, so nothing is shared between workers.

Results come back as ``(index, result)`` pairs in completion order, so a caller can write each one as soon as
it is done (nothing is lost when a long run is interrupted) and still know where it belongs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, Protocol

from rtg.errors import ConfigError

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "RayExecutor", "make_executor", "run_all", "BACKENDS"]

BACKENDS = ("process", "ray")


class Executor(Protocol):
    """Runs ``fn(item)`` for every item; yields ``(index, result)`` as jobs finish."""

    workers: int

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]: ...

    def close(self) -> None: ...


def _init_worker() -> None:
    """Keep each worker process to one thread of BLAS / torch so W workers use W cores."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except Exception:  # noqa: BLE001 - torch is optional for some jobs
        pass


class SerialExecutor:
    """Runs the jobs one after the other in this process."""

    workers = 1

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        pass


class ProcessExecutor:
    """A local pool of ``workers`` processes (``spawn`` start method: safe with PyBullet and torch)."""

    def __init__(self, workers: int) -> None:
        import multiprocessing as mp

        if workers < 1:
            raise ConfigError(f"ProcessExecutor.workers: expected >= 1, found {workers}")
        self.workers = workers
        self._pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init_worker)

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        items = list(items)
        pending: dict = {}
        nxt = 0
        # keep at most 2 jobs per worker in flight so an interrupt loses little work
        while nxt < len(items) or pending:
            while nxt < len(items) and len(pending) < 2 * self.workers:
                pending[self._pool.submit(fn, items[nxt])] = nxt
                nxt += 1
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i = pending.pop(fut)
                yield i, fut.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class RayExecutor:
    """The same jobs as Ray tasks (``ray.init(address=…)``; ``address=None`` starts a local Ray)."""

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        try:
            import ray
        except ImportError as exc:
            raise ConfigError("backend 'ray' needs Ray: pip install 'rtg[cluster]'") from exc
        self._ray = ray
        if not ray.is_initialized():
            ray.init(address=address, num_cpus=workers if address is None else None, ignore_reinit_error=True)
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        remote = ray.remote(num_cpus=1)(_ray_call)
        refs = {remote.remote(fn, item): i for i, item in enumerate(items)}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for r in done:
                yield refs.pop(r), ray.get(r)

    def close(self) -> None:
        pass


def _ray_call(fn: Callable[[Any], Any], item: Any) -> Any:
    _init_worker()
    return fn(item)


def make_executor(backend: str = "process", workers: int = 1, address: str | None = None) -> Executor:
    """The executor for ``backend`` (``"process"`` or ``"ray"``) with ``workers`` workers."""
    if backend not in BACKENDS:
        raise ConfigError(f"backend: expected one of {BACKENDS}, found {backend!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers: expected an int >= 1, found {workers!r}")
    if backend == "ray":
        return RayExecutor(address=address, workers=workers)
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)


def run_all(executor: Executor, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
    """All results in item order (convenience over :meth:`Executor.imap_unordered`)."""
    items = list(items)
    out: list[Any] = [None] * len(items)
    for i, r in executor.imap_unordered(fn, items):
        out[i] = r
    return out
