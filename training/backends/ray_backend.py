"""The Ray backend: Ray core tasks (not RLlib, docs/architecture.md#dependencies), retried when
their worker dies.

With ``address`` None a local cluster of ``num_cpus`` CPUs is started (and shut down again by
``close``); otherwise the backend joins the running cluster at ``address`` ("auto" or
"ray://host:10001") and leaves it running. A task whose worker process dies (killed, out of
memory, node lost) is run again up to ``max_retries`` times by Ray itself (Ray's task fault
tolerance); an exception raised *by the task's code* is not retried, it is a bug and surfaces
here as the original error.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any


def _apply(fn: Callable[[Any], Any], item: Any) -> Any:
    return fn(item)


def _ray() -> Any:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError("the ray backend needs the [distributed] extra: "
                          "pip install 'assemblyzoo[distributed]'") from exc
    return ray


class RayBackend:
    """Tasks on a Ray cluster; results come back as each task finishes (``ray.wait``)."""

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None,
                 max_retries: int = 3) -> None:
        if max_retries < 0:
            raise ValueError(f"max_retries must be >= 0, got {max_retries}")
        self.address = address
        self.max_retries = int(max_retries)
        ray = _ray()
        self._started = False
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "configure_logging": False}
            if address is None:
                kwargs["num_cpus"] = num_cpus
            ray.init(address=address, **kwargs)
            self._started = True
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def imap_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]
                       ) -> Iterator[tuple[int, Any]]:
        """``(i, fn(items[i]))`` in completion order; a task's own exception is raised here."""
        ray = _ray()
        # one generic remote function; fn travels once in the object store (it may be a
        # functools.partial or a closure, which ray.remote itself would not take)
        remote = ray.remote(max_retries=self.max_retries, retry_exceptions=False)(_apply)
        fn_ref = ray.put(fn)
        index = {}
        for i, item in enumerate(items):
            index[remote.remote(fn_ref, item)] = i
        pending = list(index)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:
                    for other in pending:
                        ray.cancel(other, force=True)
                    raise exc.as_instanceof_cause() from None
                yield index[ref], value

    def close(self) -> None:
        """Shut down the local cluster this backend started; a joined cluster keeps running."""
        if self._started:
            _ray().shutdown()
            self._started = False

    def describe(self) -> dict[str, Any]:
        return {"backend": self.name, "workers": self.workers, "address": self.address,
                "max_retries": self.max_retries}
