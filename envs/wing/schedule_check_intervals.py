"""The timelines of a wing schedule file as the checker reads them
(docs/formats.md#checking-a-schedule): ``robot_intervals`` validates every robot's timeline
of a schedule document (NaN and infinite numbers, missing or mistyped fields, unknown kinds,
intervals out of order: a ``CellSchemaError`` naming the field) and returns its intervals,
each gap of a version-1 file filled by an ``idle`` interval at the previous interval's
position (out before the first); ``is_number`` is the test of a JSON number that every check
shares. ``envs/wing/schedule_check.py`` re-exports both.
"""

from __future__ import annotations

from typing import Any

from assemblyzoo.envs.wing.schedule import KIND_NAMES_EXPLICIT
from assemblyzoo.errors import CellSchemaError
from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS
from assemblyzoo.validation import reject_nonfinite


def is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def robot_intervals(doc: Any) -> tuple[list[list[dict[str, Any]]], int]:
    """Validate the timelines of a schedule document and read them (module docstring).

    Returns per robot its intervals as dicts with ``start``, ``end`` (s), ``x``, ``y``,
    ``radius`` (ft, x None when out), ``kind`` and ``task``, gaps filled with ``idle`` intervals
    at the previous interval's position (out before the first one); and the number of gaps
    filled (0 for a version-2 file). Raises ``CellSchemaError`` naming the field at fault for a
    NaN or infinite number anywhere, a missing or mistyped field, an unknown kind, x without y,
    or intervals out of order.
    """
    if not isinstance(doc, dict):
        raise CellSchemaError("(root)", "a schedule is a JSON object")
    reject_nonfinite(doc)
    if not isinstance(doc.get("robots"), list):
        raise CellSchemaError("robots", "missing: a list of robots with name and timeline")
    raw = []
    for i, r in enumerate(doc["robots"]):
        if not isinstance(r, dict) or not isinstance(r.get("name"), str):
            raise CellSchemaError(f"robots[{i}]", "needs a 'name' (string) and a 'timeline'")
        if not isinstance(r.get("timeline"), list):
            raise CellSchemaError(f"robots[{i}].timeline", "missing: a list of intervals")
        raw.append([_interval(iv, f"robots[{i}].timeline[{j}]")
                    for j, iv in enumerate(r["timeline"])])
    end = max((iv["end"] for ivs in raw for iv in ivs), default=0.0)
    out, gaps = [], 0
    for i, ivs in enumerate(raw):
        filled: list[dict[str, Any]] = []
        cur, here = 0.0, (None, None, 0.0)
        for j, iv in enumerate(ivs):
            if iv["start"] < cur - OVERLAP_EPS:
                raise CellSchemaError(f"robots[{i}].timeline[{j}].start",
                                      f"{iv['start']} s is before the previous interval ends "
                                      f"({cur} s): intervals must be in time order, disjoint")
            if iv["start"] > cur + OVERLAP_EPS:
                gaps += 1
                filled.append(_idle(cur, iv["start"], here if filled else (None, None, 0.0)))
            filled.append(iv)
            cur, here = iv["end"], (iv["x"], iv["y"], iv["radius"])
        if end > cur + OVERLAP_EPS:
            gaps += 1
            filled.append(_idle(cur, end, here if filled else (None, None, 0.0)))
        out.append(filled)
    return out, gaps


def _idle(start: float, end: float, where: tuple[Any, Any, float]) -> dict[str, Any]:
    return {"kind": "idle", "task": None, "start": start, "end": end, "x": where[0],
            "y": where[1], "radius": where[2]}


def _interval(iv: Any, field: str) -> dict[str, Any]:
    if not isinstance(iv, dict):
        raise CellSchemaError(field, "an interval is a JSON object")
    for key in ("start", "end"):
        if not is_number(iv.get(key)):
            raise CellSchemaError(f"{field}.{key}", f"must be a number (s), got {iv.get(key)!r}")
    if iv["end"] < iv["start"]:
        raise CellSchemaError(f"{field}.end", f"{iv['end']} s is before start {iv['start']} s")
    x, y, radius = iv.get("x"), iv.get("y"), iv.get("radius")
    for key, v in (("x", x), ("y", y)):
        if v is not None and not is_number(v):
            raise CellSchemaError(f"{field}.{key}", f"must be a number (ft) or null, got {v!r}")
    if (x is None) != (y is None):
        raise CellSchemaError(f"{field}.{'y' if y is None else 'x'}",
                              "x and y are both numbers (ft) or both null (out of the cell)")
    if radius is not None and not (is_number(radius) and radius >= 0):
        raise CellSchemaError(f"{field}.radius", f"must be a number >= 0 (ft) or null, got "
                                                 f"{radius!r}")
    task = iv.get("task")
    if task is not None and not (isinstance(task, int) and not isinstance(task, bool)):
        raise CellSchemaError(f"{field}.task", f"must be a task id or null, got {task!r}")
    kind = iv.get("kind")
    if kind not in KIND_NAMES_EXPLICIT:
        raise CellSchemaError(f"{field}.kind", f"must be one of {list(KIND_NAMES_EXPLICIT)}, "
                                               f"got {kind!r}")
    return {"kind": kind, "task": task, "start": float(iv["start"]),
            "end": float(iv["end"]), "x": None if x is None else float(x),
            "y": None if y is None else float(y),
            "radius": 0.0 if x is None or radius is None else float(radius)}
