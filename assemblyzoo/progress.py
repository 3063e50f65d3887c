"""Signs of life for long loops (docs/cli.md#progress).

``progress_bar(...)`` is what every long loop of the library uses in place of a bare tqdm:

- on a terminal, a tqdm bar on stderr, as before;
- when stderr is not a terminal (CI, ``nohup``, a notebook, ``make run > log``), plain lines
  on stderr: one when the loop starts, one when it ends (name, elapsed, items done) and one
  at least every ``interval`` seconds in between, from a timer thread, so that a stage stuck
  in compiled code or a solver still says it is alive;
- nothing at all when ``enabled`` is False (``--quiet``).

Lines start with ``[assemblyzoo]`` so that a log can be grepped for them. Progress never
changes a result: it only counts what the caller says is done.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import IO, Any

#: seconds between two lines of a loop that is still running (the issue's "at least every 30 s")
INTERVAL = 30.0
PREFIX = "[assemblyzoo]"


def _stream_is_terminal(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced streams
        return False


def _clock(seconds: float) -> str:
    return f"{seconds:.1f} s" if seconds < 120 else f"{int(seconds // 60)} min {seconds % 60:.0f} s"


class LineProgress:
    """The tqdm methods the library uses (``update``, ``set_postfix_str``, ``close``, context
    manager, iteration), written as lines on a stream that is not a terminal."""

    def __init__(self, iterable: Iterable[Any] | None = None, *, total: int | None = None,
                 desc: str = "", unit: str = "it", stream: IO[str] | None = None,
                 interval: float = INTERVAL) -> None:
        self.iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.total, self.desc, self.unit = total, desc or "working", unit
        self.stream = stream if stream is not None else sys.stderr
        self.interval = float(interval)
        self.n, self.postfix = 0, ""
        self.start = time.perf_counter()
        self._lock = threading.Lock()
        self._last_line = self.start
        self._closed = threading.Event()
        self._say(f"started{self._of_total()}")
        self._timer = threading.Thread(target=self._beat, daemon=True, name=f"progress {desc}")
        self._timer.start()

    def _of_total(self) -> str:
        return f" ({self.total} {self.unit})" if self.total is not None else ""

    def _count(self) -> str:
        """``n/total unit`` (``n unit`` without a total, nothing before the first update)."""
        if self.total is None and self.n == 0:
            return self.postfix
        done = f"{self.n}/{self.total}" if self.total is not None else f"{self.n}"
        return f"{done} {self.unit}" + (f", {self.postfix}" if self.postfix else "")

    def _status(self, head: str) -> str:
        count = self._count()
        return f"{head}, {count}" if count else head

    def _say(self, text: str) -> None:
        with self._lock:
            self._last_line = time.perf_counter()
            try:
                print(f"{PREFIX} {self.desc}: {text}", file=self.stream, flush=True)
            except (ValueError, OSError):  # the stream went away (pytest capture, closed pipe)
                pass

    def _beat(self) -> None:
        while not self._closed.wait(min(self.interval, 1.0)):
            if time.perf_counter() - self._last_line >= self.interval:
                elapsed = time.perf_counter() - self.start
                self._say(self._status(f"running for {_clock(elapsed)}"))

    def update(self, n: int = 1) -> None:
        self.n += int(n)

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = str(text)

    def close(self) -> None:
        if self._closed.is_set():
            return
        self._closed.set()
        self._say(self._status(f"done in {_clock(time.perf_counter() - self.start)}"))

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        if kind is None:
            self.close()
        else:  # the error or the interruption says what happened; no "done" line
            self._closed.set()

    def __iter__(self) -> Iterator[Any]:
        if self.iterable is None:
            raise TypeError("LineProgress was made without an iterable")
        for item in self.iterable:
            yield item
            self.update()
        self.close()


def progress_bar(iterable: Iterable[Any] | None = None, *, enabled: bool = True,
                 total: int | None = None, desc: str = "", unit: str = "it",
                 stream: IO[str] | None = None, interval: float = INTERVAL) -> Any:
    """A tqdm bar on a terminal, a ``LineProgress`` elsewhere, a silent tqdm when not
    ``enabled`` (module docstring). Use it as tqdm: iterate, or ``update(n)`` and ``close()``."""
    from tqdm import tqdm

    stream = stream if stream is not None else sys.stderr
    if not enabled:
        return tqdm(iterable, total=total, desc=desc, unit=unit, disable=True)
    if _stream_is_terminal(stream):
        return tqdm(iterable, total=total, desc=desc, unit=unit, file=stream)
    return LineProgress(iterable, total=total, desc=desc, unit=unit, stream=stream,
                        interval=interval)


__all__ = ["INTERVAL", "LineProgress", "progress_bar"]
