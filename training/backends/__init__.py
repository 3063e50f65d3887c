"""Execution backends (``training/``, docs/architecture.md#layout): where the independent tasks of a
job run.

A backend maps a picklable function over a list of argument tuples and yields
``(index, result)`` pairs *as each task finishes* (completion order, not submission order), so
that a caller can write every finished result at once and lose nothing when a run is cut short.
Callers put results back in index order, so the output never depends on the backend, the number
of workers or the order in which tasks finish.

- ``LocalBackend``: this machine's processes (``workers`` = 1 runs in this process); needs only
  the core dependencies.
- ``RayBackend``: Ray core tasks on a cluster (a local one when no address is given), with
  ``max_retries`` so a task whose worker dies is run again. Ray is the ``[distributed]`` extra
  and is imported only when this backend is built.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

from assemblyzoo.training.backends.local import LocalBackend

BACKENDS: tuple[str, ...] = ("local", "ray")


class Backend(Protocol):
    """What the main job, the dataset generator and the benches need of a backend."""

    name: str
    workers: int

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]
                       ) -> Iterator[tuple[int, Any]]:
        """``(i, fn(items[i]))`` for every i, in completion order."""
        ...

    def close(self) -> None:
        """Release what the backend started (process pool, local Ray cluster)."""
        ...


def make_backend(name: str, workers: int = 1, address: str | None = None,
                 max_retries: int = 3) -> Backend:
    """A backend by CLI name: ``local`` (``workers`` processes) or ``ray`` (``address`` of a
    running cluster, or a fresh local cluster of ``workers`` CPUs when None)."""
    if name == "local":
        if address is not None:
            raise ValueError("--address is for the ray backend; drop it or add --backend ray")
        return LocalBackend(workers)
    if name == "ray":
        from assemblyzoo.training.backends.ray_backend import RayBackend

        return RayBackend(address=address, num_cpus=workers, max_retries=max_retries)
    raise ValueError(f"unknown backend {name!r}; choose one of {BACKENDS}")


__all__ = ["BACKENDS", "Backend", "LocalBackend", "make_backend"]
