"""The local backend: a fork-based process pool, or this process when ``workers`` is 1."""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the pool and exits 130
    with one line); a worker that took it too would print a traceback of its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: queued tasks cancelled, running ones killed (``shutdown`` alone
    would wait for them)."""
    workers = list((getattr(pool, "_processes", None) or {}).values())  # pid -> Process
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        if proc.is_alive():
            proc.terminate()
    for proc in workers:
        proc.join(timeout=5)


class LocalBackend:
    """Tasks on this machine's cores.

    ``workers`` > 1 forks a process pool (fork, as ``spia_dataset.generate`` does, so the
    numba caches and the cached nominal plans are inherited); at most ``2 * workers`` tasks are
    queued at once so that a long list does not hold every result in flight.
    """

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]
                       ) -> Iterator[tuple[int, Any]]:
        """``(i, fn(items[i]))`` in completion order; an exception in a task is raised here."""
        if self.workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                yield i, fn(item)
            return
        pool = ProcessPoolExecutor(self.workers, mp_context=get_context("fork"),
                                   initializer=_ignore_sigint)
        try:
            pending: dict[Future[Any], int] = {}
            nxt = 0
            while nxt < len(items) or pending:
                while nxt < len(items) and len(pending) < 2 * self.workers:
                    pending[pool.submit(fn, items[nxt])] = nxt
                    nxt += 1
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=pending.__getitem__):
                    yield pending.pop(fut), fut.result()
        except BaseException:
            _stop(pool)  # Ctrl-C, a failed task, a consumer that stopped: no task finishes late
            raise
        pool.shutdown()

    def close(self) -> None:
        """Nothing outlives ``imap_unordered``'s pool."""

    def describe(self) -> dict[str, Any]:
        return {"backend": self.name, "workers": self.workers}
