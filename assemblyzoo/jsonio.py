"""Strict JSON output (docs/formats.md#json-conventions): no ``NaN`` / ``Infinity`` tokens, which
are not JSON.

A non-finite float is written as ``null`` (the value is undefined: a mean of no cases, a
ratio over a zero gap); numpy scalars and arrays become plain numbers and lists. Files are
written whole or not at all (a temporary file renamed over the target), so an interrupted
write never leaves half a file."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any


def finite_json(obj: Any) -> Any:
    """``obj`` with every NaN / infinite float replaced by None, recursively (dicts, lists,
    tuples), numpy scalars and arrays turned into Python numbers and lists."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    if type(obj).__module__ == "numpy" and hasattr(obj, "tolist"):
        return finite_json(obj.tolist())  # numpy scalar or array, without importing numpy
    return obj


def dumps(obj: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj`` (:func:`finite_json` first; ``allow_nan=False`` after)."""
    return json.dumps(finite_json(obj), indent=indent, allow_nan=False)


def write_json_file(path: str | Path, obj: Any, indent: int | None = 2) -> Path:
    """Write ``obj`` as strict JSON to ``path`` atomically (parents created); returns it."""
    path = Path(path)
    text = dumps(obj, indent) + "\n"  # serialise first: a bad value leaves no file at all
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
