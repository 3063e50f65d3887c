"""Which assemblyzoo wrote a result: the package version and, when it runs from a git
checkout, the commit (docs/formats.md#provenance: every ``--json`` result, dataset manifest and
report names them). No CLI import here: library code that writes files calls :func:`provenance`
too."""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path
from typing import Any

#: the key under which :func:`stamp` files the provenance into a result
PROVENANCE_KEY = "assemblyzoo"


@functools.cache
def git_commit() -> str | None:
    """HEAD of the git checkout this package runs from, or None (an installed wheel, no git).

    Only a checkout whose ``assemblyzoo/`` folder *is* this package counts, so that a
    non-editable install in a virtual environment inside some repository does not report that
    repository's commit."""
    package = Path(__file__).resolve().parent
    try:
        top = subprocess.run(["git", "-C", str(package), "rev-parse", "--show-toplevel", "HEAD"],
                             capture_output=True, text=True, timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    lines = top.stdout.split()
    if len(lines) != 2 or Path(lines[0]).resolve() / "assemblyzoo" != package:
        return None
    return lines[1]


def provenance() -> dict[str, Any]:
    """``{"version": "0.1.0", "commit": "<40 hex digits>" | None}``."""
    from assemblyzoo import __version__

    return {"version": __version__, "commit": git_commit()}


def stamp(result: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``result`` with ``"assemblyzoo": provenance()`` added (last), unless it already
    names one (a result read back from a file keeps the version that computed it)."""
    if PROVENANCE_KEY in result:
        return dict(result)
    return {**result, PROVENANCE_KEY: provenance()}
