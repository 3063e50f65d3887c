"""Signs of life (issue 24 item 2): lines on a stream that is not a terminal, a tqdm bar on
one, nothing when disabled; progress never changes what a loop returns."""

from __future__ import annotations

import io
import time

from tqdm import tqdm

from assemblyzoo.progress import PREFIX, LineProgress, progress_bar


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar__off_a_terminal_prints_start_and_end_lines_with_counts() -> None:
    out = io.StringIO()
    with progress_bar(total=5, desc="stage x", unit="cases", stream=out) as bar:
        assert isinstance(bar, LineProgress)
        bar.update(2)
        bar.update(3)
    lines = out.getvalue().splitlines()
    assert lines[0] == f"{PREFIX} stage x: started (5 cases)"
    assert lines[-1].startswith(f"{PREFIX} stage x: done in ") and lines[-1].endswith(
        "5/5 cases")
    assert len(lines) == 2


def test_progress_bar__a_long_stage_says_it_is_alive_between_updates() -> None:
    out = io.StringIO()
    bar = progress_bar(total=None, desc="solver", stream=out, interval=0.2)
    time.sleep(1.5)
    bar.close()
    beats = [x for x in out.getvalue().splitlines() if "running for" in x]
    assert len(beats) >= 2
    assert out.getvalue().splitlines()[-1].startswith(f"{PREFIX} solver: done in ")


def test_progress_bar__iterates_like_tqdm_and_returns_every_item() -> None:
    out = io.StringIO()
    assert list(progress_bar(range(4), desc="loop", unit="items", stream=out)) == [0, 1, 2, 3]
    assert out.getvalue().splitlines()[-1].endswith("4/4 items")


def test_progress_bar__disabled_prints_nothing_and_a_terminal_gets_tqdm() -> None:
    out = io.StringIO()
    with progress_bar(total=3, enabled=False, stream=out) as bar:
        bar.update(3)
    assert out.getvalue() == ""
    term = _Terminal()
    bar = progress_bar(total=3, desc="tty", stream=term)
    assert isinstance(bar, tqdm)
    bar.close()
