"""The exported wing schedule file (docs/formats.md#schedule-file) and an independent checker of
such files.

Format ``assemblyzoo.wing_schedule/2`` (JSON; strict: no NaN or infinity, null where a value
is undefined):

- ``cell``: ``name``, ``robots`` (name, base [x, y] ft, reach ft, side), ``d_ee`` ft,
  ``alpha``, ``holes`` (id, x, y ft, service_time s, tool) — every hole of the case.
- ``tasks``: what the timelines refer to — nominal holes (id = hole id) and leftover cities
  (id = 100000 + city index) with x, y (centroid) ft, radius (hole extent, 0 for one hole) ft,
  service_time s, tool and the ``holes`` they drill.
- ``robots``: per robot ``name`` and ``timeline``, its intervals in time order, each with
  ``kind`` (task | wait | tool_change | repair | idle), ``task`` (id or null), ``start``,
  ``end`` (s) and ``x``, ``y``, ``radius`` (ft): the disc the end effector occupies, or all
  three null when the robot is out of the way (pulled out of the cell: under repair, at the
  tool changer, retracted).
- ``metrics``: efficiency (eq. 3.4), makespan s, tool_changes, busy_time and repair_time per
  robot, and the method's own statistics (null where undefined, e.g. eq. 5.3 of an empty
  leftover stage, ``planners/scheduling/metrics.py``).

Where every robot is, at every instant (new in version 2): each robot's intervals cover
[0, makespan] — the schedule's makespan, the same for every robot — back to back, without gaps.
An ``idle`` interval is time without work: with a position, the robot stands there (a robot
between two tasks stays at its hole); with null, it is out of the way — before its first task,
between its nominal and leftover work, after its last task (seed B §3.2.2 Fig. 3.3: finished
robots "have moved out of the way"; the rule is ``schedule.explicit_timelines``). Version 1
left those stretches as gaps, which said nothing.

``check_schedule_dict`` re-checks a file from its JSON alone, in plain Python: an interval with
a position occupies its disc for all of [start, end), one with null occupies nothing, and a gap
(only in files from elsewhere; version 1) is read as the robot staying where its previous
interval left it — the reading that assumes least. Seed B §3.2.2, §3.3.3: separation is the
centroid distance minus both radii, at least alpha d_ee whenever two intervals coincide.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from assemblyzoo.envs.wing.schedule import (
    CITY_ID_BASE,
    KIND_NAMES_EXPLICIT,
    WingSchedule,
    explicit_timelines,
)
from assemblyzoo.envs.wing.two_stage import NominalPlan
from assemblyzoo.envs.wing.types import TOOLS
from assemblyzoo.errors import CellSchemaError
from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS, TOOL_CHANGE
from assemblyzoo.validation import reject_nonfinite

FORMAT = "assemblyzoo.wing_schedule/2"
#: at most this many violating interval pairs are listed (all are counted)
MAX_LISTED_VIOLATIONS = 100


def _num(v: float) -> float | None:
    """JSON-safe number: null for NaN or infinity."""
    return float(v) if math.isfinite(v) else None


def schedule_to_dict(plan: NominalPlan, sched: WingSchedule, meta: dict[str, Any] | None = None
                     ) -> dict[str, Any]:
    """The schedule file of docs/formats.md#schedule-file for ``sched`` (module docstring)."""
    cell = plan.cell
    index = {int(h): i for i, h in enumerate(cell.hole_id)}
    tasks = [{"id": int(h), "x": float(cell.x[i]), "y": float(cell.y[i]), "radius": 0.0,
              "service_time": float(cell.service_time[i]), "tool": TOOLS[cell.tool[i]],
              "holes": [int(h)]} for i, h in enumerate(cell.hole_id)
             if not plan.relegated[i]]
    c = sched.cities
    for j, holes in enumerate(c.holes):
        tasks.append({"id": CITY_ID_BASE + j, "x": float(c.x[j]), "y": float(c.y[j]),
                      "radius": float(c.radius[j]), "service_time": float(c.service_time[j]),
                      "tool": TOOLS[c.tool[j]], "holes": [int(cell.hole_id[h]) for h in holes]})
    robots = []
    for robot, t in zip(cell.robots, explicit_timelines(sched), strict=True):
        timeline = [{"kind": KIND_NAMES_EXPLICIT[t.kind[k]],
                     "task": int(t.task[k]) if t.task[k] >= 0 else None,
                     "start": float(t.start[k]), "end": float(t.end[k]),
                     **({"x": None, "y": None, "radius": None} if math.isnan(t.x[k]) else
                        {"x": float(t.x[k]), "y": float(t.y[k]), "radius": float(t.radius[k])})}
                    for k in range(len(t))]
        robots.append({"name": robot.name, "timeline": timeline})
    busy = {r.name: t.busy_time() for r, t in zip(cell.robots, sched.timelines, strict=True)}
    return {
        "format": FORMAT,
        "meta": {"method": sched.method, **(meta or {})},
        "cell": {
            "name": cell.name,
            "robots": [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
                       for r in cell.robots],
            "d_ee": cell.d_ee, "alpha": cell.alpha,
            "holes": [{"id": int(h), "x": float(cell.x[index[int(h)]]),
                       "y": float(cell.y[index[int(h)]]),
                       "service_time": float(cell.service_time[index[int(h)]]),
                       "tool": TOOLS[cell.tool[index[int(h)]]]} for h in cell.hole_id],
        },
        "tasks": tasks,
        "robots": robots,
        "metrics": {
            "efficiency": _num(sched.efficiency), "makespan": sched.makespan,
            "tool_changes": int(sum(int(np.sum(t.kind == TOOL_CHANGE)) for t in sched.timelines)),
            "busy_time": busy,
            "repair_time": {r.name: float(v) for r, v in zip(cell.robots, sched.repair_time,
                                                           strict=True)},
            **{k: _num(float(v)) for k, v in sched.stats.items()},
        },
    }


def _number(v: Any) -> bool:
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
        if not _number(iv.get(key)):
            raise CellSchemaError(f"{field}.{key}", f"must be a number (s), got {iv.get(key)!r}")
    if iv["end"] < iv["start"]:
        raise CellSchemaError(f"{field}.end", f"{iv['end']} s is before start {iv['start']} s")
    x, y, radius = iv.get("x"), iv.get("y"), iv.get("radius")
    for key, v in (("x", x), ("y", y)):
        if v is not None and not _number(v):
            raise CellSchemaError(f"{field}.{key}", f"must be a number (ft) or null, got {v!r}")
    if (x is None) != (y is None):
        raise CellSchemaError(f"{field}.{'y' if y is None else 'x'}",
                              "x and y are both numbers (ft) or both null (out of the cell)")
    if radius is not None and not (_number(radius) and radius >= 0):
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


def separation_report(doc: dict[str, Any], intervals: list[list[dict[str, Any]]]
                      ) -> dict[str, Any]:
    """Every coincident pair of intervals of two robots closer than alpha d_ee.

    Returns ``separation_violations`` (their number), ``violations`` (the first
    ``MAX_LISTED_VIOLATIONS`` by time: robots, start, end, separation_ft, kinds, tasks),
    ``min_separation`` (ft, inf when no two robots are ever in the cell together) and
    ``alpha_d_ee`` (ft).
    """
    cell = doc.get("cell")
    if not isinstance(cell, dict):
        raise CellSchemaError("cell", "missing: robots, d_ee, alpha and holes")
    for key in ("alpha", "d_ee"):
        if not _number(cell.get(key)) or cell[key] <= 0:
            raise CellSchemaError(f"cell.{key}", "must be a positive number")
    threshold = float(cell["alpha"]) * float(cell["d_ee"])
    names = [r["name"] for r in doc["robots"]]
    present = [[iv for iv in ivs if iv["x"] is not None] for ivs in intervals]
    found, best = [], math.inf
    for a in range(len(present)):
        for b in range(a + 1, len(present)):
            for p in present[a]:
                for q in present[b]:
                    if (p["start"] < q["end"] - OVERLAP_EPS
                            and q["start"] < p["end"] - OVERLAP_EPS):
                        d = math.hypot(p["x"] - q["x"], p["y"] - q["y"]) - p["radius"] \
                            - q["radius"]
                        best = min(best, d)
                        if d < threshold - 1e-9:
                            found.append({"robots": [names[a], names[b]],
                                          "start": max(p["start"], q["start"]),
                                          "end": min(p["end"], q["end"]), "separation_ft": d,
                                          "kinds": [p["kind"], q["kind"]],
                                          "tasks": [p["task"], q["task"]]})
    found.sort(key=lambda v: (v["start"], v["robots"]))
    return {"separation_violations": len(found), "violations": found[:MAX_LISTED_VIOLATIONS],
            "min_separation": best, "alpha_d_ee": threshold}


def check_schedule_dict(doc: dict[str, Any]) -> dict[str, Any]:
    """Re-check an exported schedule from its JSON alone, in plain Python (module docstring).

    Returns ``holes_missing``, ``holes_repeated`` (hole ids drilled not exactly once across the
    task intervals), ``separation_violations`` (coincident interval pairs of two robots closer
    than alpha d_ee) with the first of them in ``violations``, ``min_separation`` (ft, inf when
    no two robots are ever in the cell together), ``gaps`` (stretches a timeline leaves
    unsaid, read as the robot staying put; 0 in a version-2 file) and ``passed`` (every hole
    once, no violation). Raises ``CellSchemaError`` (a ``ScenarioError``) naming the field of a
    malformed file, NaN and infinite numbers included.
    """
    intervals, gaps = robot_intervals(doc)
    if not isinstance(doc.get("tasks"), list):
        raise CellSchemaError("tasks", "missing: a list of tasks with id and holes")
    if not isinstance(doc.get("cell"), dict) or not isinstance(doc["cell"].get("holes"), list):
        raise CellSchemaError("cell.holes", "missing: a list of holes with id")
    tasks = {t.get("id"): t for t in doc["tasks"] if isinstance(t, dict)}
    count: dict[int, int] = {}
    for k, h in enumerate(doc["cell"]["holes"]):
        if not isinstance(h, dict) or not isinstance(h.get("id"), int):
            raise CellSchemaError(f"cell.holes[{k}].id", "must be a hole id (integer)")
        count[h["id"]] = 0
    for i, ivs in enumerate(intervals):
        for iv in ivs:
            if iv["kind"] == "task":
                if iv["task"] not in tasks:
                    raise CellSchemaError(f"robots[{i}].timeline", f"task {iv['task']!r} is "
                                                                   f"not in tasks")
                holes = tasks[iv["task"]].get("holes")
                if not isinstance(holes, list) or not all(isinstance(h, int) for h in holes):
                    raise CellSchemaError("tasks", f"task {iv['task']!r} needs 'holes', a "
                                                   f"list of hole ids")
                for h in holes:
                    count[h] = count.get(h, 0) + 1
    sep = separation_report(doc, intervals)
    report = {
        "holes_missing": sorted(h for h, n in count.items() if n == 0),
        "holes_repeated": sorted(h for h, n in count.items() if n > 1),
        "separation_violations": sep["separation_violations"],
        "violations": sep["violations"],
        "min_separation": sep["min_separation"],
        "gaps": gaps,
    }
    report["passed"] = not (report["holes_missing"] or report["holes_repeated"]
                            or report["separation_violations"])
    return report

