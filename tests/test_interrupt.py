"""Ctrl-C exits 130 with one line, wherever it lands (docs/cli.md#error-contract, issue 26).

``main`` answers Ctrl-C with exit 130 from the first moment (while it builds the parser, too).
A SIGINT that arrives while a numba function returns makes its dispatcher raise
``SystemError: CPUDispatcher(...) returned a result with an exception set`` caused by the
``KeyboardInterrupt``; ``cli.interrupted`` reads that as Ctrl-C too. The real signal is sent
here to this process at ten different moments of a ``train per-decision`` run, most of which
spend their time in compiled SPIA code.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from assemblyzoo.cli import interrupted
from assemblyzoo.progress import PREFIX


def test_interrupted__reads_a_chained_keyboard_interrupt_as_ctrl_c() -> None:
    inner = SystemError("CPUDispatcher(<function best_bid>) returned a result with an "
                        "exception set")
    inner.__cause__ = KeyboardInterrupt()
    outer = RuntimeError("wrapped")
    outer.__context__ = inner
    assert interrupted(KeyboardInterrupt()) and interrupted(inner) and interrupted(outer)
    assert not interrupted(SystemError("a real bug"))
    loop = ValueError("a cycle")
    loop.__context__ = loop
    assert not interrupted(loop)


#: Ten tries in one fresh interpreter (a SIGINT sent to a pytest worker could end the worker,
#: whatever handler an earlier test left behind): one whole run first, so that every module is
#: imported and every kernel compiled (an interrupted import would stay half-done in that
#: interpreter; a real process exits), then ten runs interrupted 0.05 .. 0.95 s in.
TRIES = r"""
import json, os, signal, sys, threading
from assemblyzoo.cli import main
from assemblyzoo.progress import PREFIX
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
folder = sys.argv[1]
argv = ["train", "per-decision", "--cases", "40", "--iterations", "2"]
assert main(argv[:2] + ["--cases", "2", "--iterations", "1", "--quiet",
                        "--out", f"{folder}/warm.json"]) == 0
tries = []
for i in range(10):
    out = f"{folder}/try{i}/p.json"
    timer = threading.Timer(0.05 + 0.1 * i, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        try:
            code = main(argv + ["--out", out])
        finally:
            timer.cancel()
            timer.join()
    except KeyboardInterrupt:
        code = "escaped"
    tries.append({"code": code, "wrote_policy": os.path.exists(out)})
print(json.dumps(tries))
"""


@pytest.mark.slow
def test_train_per_decision__sigint_exits_130_in_ten_of_ten_tries(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-c", TRIES, str(tmp_path)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    tries = json.loads(done.stdout.strip().splitlines()[-1])
    assert [t["code"] for t in tries] == [130] * 10, done.stderr[-3000:]
    assert not any(t["wrote_policy"] for t in tries)
    lines = [ln for ln in done.stderr.splitlines() if ln and not ln.startswith(PREFIX)]
    assert len(lines) == 10 and all(ln.startswith("interrupted;") and "--resume" in ln
                                    for ln in lines), lines
    assert "Traceback" not in done.stderr
