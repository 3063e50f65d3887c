"""Read-only views of cached objects: a plan or a CSP cached for a process is shared by every
caller, so its arrays are made read-only (a caller that writes to one gets a ``ValueError``
instead of silently changing everyone else's results)."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import numpy as np

__all__ = ["read_only"]
T = TypeVar("T")


def read_only(obj: T) -> T:
    """``obj`` with every NumPy array inside it (through dataclass fields, tuples, lists and
    dict values) marked read-only, in place; returns ``obj``."""
    seen: set[int] = set()

    def walk(o: Any) -> None:
        if id(o) in seen:
            return
        seen.add(id(o))
        if isinstance(o, np.ndarray):
            o.flags.writeable = False
        elif dataclasses.is_dataclass(o) and not isinstance(o, type):
            for f in dataclasses.fields(o):
                walk(getattr(o, f.name))
        elif isinstance(o, tuple | list):
            for v in o:
                walk(v)
        elif isinstance(o, dict):
            for v in o.values():
                walk(v)

    walk(obj)
    return obj
