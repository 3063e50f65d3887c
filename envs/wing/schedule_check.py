"""The checker of exported wing schedule files (docs/formats.md#checking-a-schedule).

``check_schedule_dict`` re-checks a file from its JSON alone, in plain Python (versions 1 to
3; docs/formats.md#checking-a-schedule):

- coverage: every hole of ``cell.holes`` drilled exactly once over the task intervals, and
  no task drills a hole the cell does not have;
- task references: every task interval names a task of ``tasks``;
- service times: a task interval lasts at least its task's service_time, and a task's
  service_time is at least its holes' sum (``SERVICE_TIME_TOL``);
- separation: an interval with a position occupies its disc for all of [start, end), one with
  null occupies nothing, and a gap (only in files from elsewhere; version 1) is read as the
  robot staying where its previous interval left it — the reading that assumes least. Seed B
  §3.2.2, §3.3.3: the centroid distance minus both radii, at least alpha d_ee whenever two
  intervals coincide;
- tools: every task's and hole's tool is one of ``TOOLS``, and a task's tool is that of each of
  its holes (a task needs one tool, seed B §5.5.1). In a stage whose ``model`` has tool
  changes, a robot holds a tool: its first task of the stage picks it (the first tool is
  free), a tool_change interval mounts the tool of the robot's next task (intervals name no
  tool: the only reading the format allows), and a task that needs another tool than the one
  held, without a tool_change since the previous task, is a violation; so is a tool_change
  shorter than ``model.tool_change_time``. The leftover stage is what starts at or after
  ``metrics.leftover.start``. A file without ``model`` (versions 1, 2) gets the first check.
"""

from __future__ import annotations

import math
from typing import Any

from assemblyzoo.envs.wing.schedule_check_intervals import is_number, robot_intervals
from assemblyzoo.envs.wing.types import TOOLS
from assemblyzoo.errors import CellSchemaError
from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS

FORMAT = "assemblyzoo.wing_schedule/3"
#: The versions ``check_schedule_dict`` and ``schedule_cell`` read (module docstring).
READ_FORMATS: tuple[str, ...] = tuple(f"assemblyzoo.wing_schedule/{v}" for v in (1, 2, 3))
#: at most this many violating interval pairs are listed (all are counted)
MAX_LISTED_VIOLATIONS = 100
#: s: a task interval may fall short of its task's service_time by this much (float rounding
#: of start + service_time in the writer; the same as timeline.OVERLAP_EPS)
SERVICE_TIME_TOL = OVERLAP_EPS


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
        if not is_number(cell.get(key)) or cell[key] <= 0:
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


def format_version(doc: dict[str, Any]) -> int:
    """The file's format version (1 to 3); a file without ``format`` is read as version 1
    (gaps allowed, no elements, no model). ``CellSchemaError`` for another format."""
    fmt = doc.get("format")
    if fmt is None:
        return 1
    if fmt not in READ_FORMATS:
        raise CellSchemaError("format", f"{fmt!r} is not a wing schedule this version reads "
                                        f"({', '.join(READ_FORMATS)})")
    return int(str(fmt).rpartition("/")[2])


def require_field(obj: dict[str, Any], key: str, field: str, kind: str) -> Any:
    """``obj[key]``, checked to be a number (``kind`` "number", >= 0), an integer id or a
    string; ``CellSchemaError`` naming ``field`` otherwise."""
    v: Any = obj.get(key)
    ok = {"number": is_number(v) and v >= 0, "id": isinstance(v, int) and not isinstance(v, bool),
          "string": isinstance(v, str)}[kind]
    if not ok:
        what = {"number": "a number >= 0", "id": "an integer id", "string": "a string"}[kind]
        raise CellSchemaError(field, f"must be {what}, got {v!r}")
    return v


def _cell_holes(doc: dict[str, Any]) -> dict[int, dict[str, Any]]:
    """``cell.holes`` by id, each with an integer ``id``, ``service_time`` and ``tool``."""
    cell = doc.get("cell")
    if not isinstance(cell, dict) or not isinstance(cell.get("holes"), list):
        raise CellSchemaError("cell.holes", "missing: a list of holes with id")
    out: dict[int, dict[str, Any]] = {}
    for k, h in enumerate(cell["holes"]):
        if not isinstance(h, dict):
            raise CellSchemaError(f"cell.holes[{k}]", "a hole is a JSON object")
        hid = require_field(h, "id", f"cell.holes[{k}].id", "id")
        require_field(h, "service_time", f"cell.holes[{k}].service_time", "number")
        require_field(h, "tool", f"cell.holes[{k}].tool", "string")
        if hid in out:
            raise CellSchemaError(f"cell.holes[{k}].id", f"duplicate hole id {hid}")
        out[hid] = h
    return out


def _doc_tasks(doc: dict[str, Any]) -> dict[int, dict[str, Any]]:
    """``tasks`` by id, each with an integer ``id``, ``holes`` (hole ids), ``service_time``
    and ``tool``."""
    if not isinstance(doc.get("tasks"), list):
        raise CellSchemaError("tasks", "missing: a list of tasks with id and holes")
    out: dict[int, dict[str, Any]] = {}
    for k, t in enumerate(doc["tasks"]):
        if not isinstance(t, dict):
            raise CellSchemaError(f"tasks[{k}]", "a task is a JSON object")
        tid = require_field(t, "id", f"tasks[{k}].id", "id")
        holes = t.get("holes")
        if not isinstance(holes, list) or not all(isinstance(h, int) and not isinstance(h, bool)
                                                  for h in holes):
            raise CellSchemaError(f"tasks[{k}].holes", "must be a list of hole ids")
        require_field(t, "service_time", f"tasks[{k}].service_time", "number")
        require_field(t, "tool", f"tasks[{k}].tool", "string")
        if tid in out:
            raise CellSchemaError(f"tasks[{k}].id", f"duplicate task id {tid}")
        out[tid] = t
    return out


def _model(doc: dict[str, Any], version: int) -> dict[str, Any] | None:
    """The file's tool model (module docstring): ``tool_change_time`` s, ``leftover_start``
    s, and per stage whether it models tool changes; None for a file without one (version
    1, 2). ``CellSchemaError`` naming the field of a malformed one."""
    model = doc.get("model")
    if model is None and version < 3:
        return None
    if not isinstance(model, dict):
        raise CellSchemaError("model", "missing: which stages model tool changes (format 3)")
    out: dict[str, Any] = {"tool_change_time": require_field(model, "tool_change_time",
                                                        "model.tool_change_time", "number")}
    for stage in ("nominal", "leftover"):
        on = model.get(stage, {}).get("tool_changes") if isinstance(model.get(stage),
                                                                    dict) else None
        if not isinstance(on, bool):
            raise CellSchemaError(f"model.{stage}.tool_changes", f"must be true or false, got "
                                                                 f"{on!r}")
        out[stage] = on
    left = doc.get("metrics", {}).get("leftover") if isinstance(doc.get("metrics"),
                                                                dict) else None
    if not isinstance(left, dict):
        raise CellSchemaError("metrics.leftover", "missing: the leftover stage's start (s)")
    out["leftover_start"] = require_field(left, "start", "metrics.leftover.start", "number")
    return out


def _task_intervals(doc: dict[str, Any], intervals: list[list[dict[str, Any]]]
                    ) -> list[tuple[str, dict[str, Any]]]:
    """(robot name, interval) of every task interval, robot by robot, in time order."""
    names = [r["name"] for r in doc["robots"]]
    return [(names[i], iv) for i, ivs in enumerate(intervals) for iv in ivs
            if iv["kind"] == "task"]


def _where(robot: str, iv: dict[str, Any]) -> str:
    return f"{robot} at {iv['start']:.0f} s"


def _coverage(holes: dict[int, dict[str, Any]], tasks: dict[int, dict[str, Any]],
              drilled: list[tuple[str, dict[str, Any]]]) -> tuple[dict[str, Any], list[str]]:
    """Every hole drilled exactly once; the report's coverage keys and its problems."""
    count = dict.fromkeys(holes, 0)
    unknown: dict[int, int] = {}  # hole id -> the first task drilling it
    for _, iv in drilled:
        for h in tasks[iv["task"]]["holes"] if iv["task"] in tasks else []:
            if h in count:
                count[h] += 1
            else:
                unknown.setdefault(h, iv["task"])
    missing = sorted(h for h, n in count.items() if n == 0)
    repeated = sorted(h for h, n in count.items() if n > 1)
    problems = []
    if missing:
        problems.append(f"hole {missing[0]} is never drilled ({len(missing)} holes missing)")
    if repeated:
        problems.append(f"hole {repeated[0]} is drilled {count[repeated[0]]} times "
                        f"({len(repeated)} holes drilled more than once)")
    if unknown:
        h = min(unknown)
        problems.append(f"task {unknown[h]} drills hole {h}, which is not in cell.holes "
                        f"({len(unknown)} such holes)")
    return ({"holes_missing": missing, "holes_repeated": repeated,
             "holes_unknown": sorted(unknown)}, problems)


def _references(tasks: dict[int, dict[str, Any]], drilled: list[tuple[str, dict[str, Any]]]
                ) -> tuple[dict[str, Any], list[str]]:
    """Every task interval names a task of ``tasks``."""
    bad = [(robot, iv) for robot, iv in drilled if iv["task"] not in tasks]
    ids = list(dict.fromkeys(iv["task"] for _, iv in bad))  # in order of first use
    problems = [f"{_where(*bad[0])}: task {bad[0][1]['task']} is not in tasks ({len(ids)} "
                f"unknown task ids)"] if bad else []
    return {"unknown_tasks": ids}, problems


def _service_times(holes: dict[int, dict[str, Any]], tasks: dict[int, dict[str, Any]],
                   drilled: list[tuple[str, dict[str, Any]]]) -> tuple[dict[str, Any], list[str]]:
    """A task interval lasts at least its task's service_time, which is at least the sum of
    its holes' (``SERVICE_TIME_TOL``)."""
    found: list[dict[str, Any]] = []
    for t in tasks.values():
        need = sum(float(holes[h]["service_time"]) for h in t["holes"] if h in holes)
        if float(t["service_time"]) < need - SERVICE_TIME_TOL:
            found.append({"robot": None, "task": t["id"], "start": None, "end": None,
                          "lasts": float(t["service_time"]), "needs": need,
                          "what": f"task {t['id']}: service_time {t['service_time']} s is less "
                                  f"than its holes' {need:g} s"})
    for robot, iv in drilled:
        task = tasks.get(iv["task"])
        lasts = iv["end"] - iv["start"]
        if task is not None and lasts < float(task["service_time"]) - SERVICE_TIME_TOL:
            found.append({"robot": robot, "task": iv["task"], "start": iv["start"],
                          "end": iv["end"], "lasts": lasts, "needs": float(task["service_time"]),
                          "what": f"{_where(robot, iv)}: task {iv['task']} lasts {lasts:g} s, "
                                  f"less than its service_time {task['service_time']} s"})
    problems = [f"{found[0]['what']} ({len(found)} service-time violations)"] if found else []
    listed = [{k: v for k, v in f.items() if k != "what"} for f in found[:MAX_LISTED_VIOLATIONS]]
    return {"service_time_violations": len(found), "service_time_first": listed}, problems


def _tool_names(holes: dict[int, dict[str, Any]], tasks: dict[int, dict[str, Any]]
                ) -> list[str]:
    """Every tool one of ``TOOLS``; a task's tool that of each of its holes."""
    found = [f"hole {h['id']}: tool {h['tool']!r} is not one of {', '.join(TOOLS)}"
             for h in holes.values() if h["tool"] not in TOOLS]
    for t in tasks.values():
        if t["tool"] not in TOOLS:
            found.append(f"task {t['id']}: tool {t['tool']!r} is not one of {', '.join(TOOLS)}")
            continue
        other = [h for h in t["holes"] if h in holes and holes[h]["tool"] != t["tool"]]
        if other:
            found.append(f"task {t['id']} needs tool {t['tool']} but its hole {other[0]} needs "
                         f"{holes[other[0]]['tool']}")
    return found


def _tools_held(doc: dict[str, Any], intervals: list[list[dict[str, Any]]],
                tasks: dict[int, dict[str, Any]], model: dict[str, Any]) -> list[str]:
    """In each stage that models tool changes, every task drilled with the tool the robot
    holds, and every tool_change long enough (module docstring)."""
    found = []
    names = [r["name"] for r in doc["robots"]]
    t_l = float(model["leftover_start"])
    for i, ivs in enumerate(intervals):
        held: dict[bool, Any] = {}  # stage (leftover?) -> tool held
        changed = False
        for iv in ivs:
            late = iv["start"] >= t_l - OVERLAP_EPS
            if not model["leftover" if late else "nominal"]:
                continue
            if iv["kind"] == "tool_change":
                changed = True
                if iv["end"] - iv["start"] < model["tool_change_time"] - SERVICE_TIME_TOL:
                    found.append(f"{_where(names[i], iv)}: a tool change of "
                                 f"{iv['end'] - iv['start']:g} s, less than "
                                 f"model.tool_change_time {model['tool_change_time']} s")
            elif iv["kind"] == "task" and iv["task"] in tasks:
                need = tasks[iv["task"]]["tool"]
                if held.get(late, need) != need and not changed:
                    found.append(f"{_where(names[i], iv)}: task {iv['task']} needs tool {need} "
                                 f"but the robot holds {held[late]} (no tool_change since its "
                                 f"previous task)")
                held[late], changed = need, False
    return found


def _tools(doc: dict[str, Any], intervals: list[list[dict[str, Any]]],
           holes: dict[int, dict[str, Any]], tasks: dict[int, dict[str, Any]],
           model: dict[str, Any] | None) -> tuple[dict[str, Any], list[str]]:
    """The tool checks of the module docstring; without a model, the tool names only."""
    found = _tool_names(holes, tasks)
    if model is not None:
        found += _tools_held(doc, intervals, tasks, model)
    problems = [f"{found[0]} ({len(found)} tool violations)"] if found else []
    return {"tool_violations": len(found), "tool_first": found[:MAX_LISTED_VIOLATIONS],
            "tool_model": None if model is None else
            {"nominal": model["nominal"], "leftover": model["leftover"]}}, problems


def _separation(doc: dict[str, Any], intervals: list[list[dict[str, Any]]]
                ) -> tuple[dict[str, Any], list[str]]:
    sep = separation_report(doc, intervals)
    problems = []
    if sep["separation_violations"]:
        v = sep["violations"][0]
        problems.append(f"{sep['separation_violations']} separation violations (rule: >= "
                        f"{sep['alpha_d_ee']} ft); first: {v['robots'][0]} and "
                        f"{v['robots'][1]} {v['separation_ft']:.2f} ft apart at "
                        f"{v['start']:.0f} s")
    return {"separation_violations": sep["separation_violations"],
            "violations": sep["violations"], "min_separation": sep["min_separation"],
            "alpha_d_ee": sep["alpha_d_ee"]}, problems


def check_schedule_dict(doc: dict[str, Any]) -> dict[str, Any]:
    """Re-check an exported schedule from its JSON alone, in plain Python (module docstring:
    coverage, task references, service times, separation, tools).

    Returns ``holes_missing``, ``holes_repeated`` (hole ids drilled not exactly once across the
    task intervals), ``holes_unknown`` (drilled, not in ``cell.holes``), ``unknown_tasks``
    (task ids of task intervals missing from ``tasks``), ``service_time_violations`` (the
    first in ``service_time_first``), ``separation_violations`` (coincident interval pairs of
    two robots closer than alpha d_ee) with the first of them in ``violations``,
    ``min_separation`` (ft, inf when no two robots are ever in the cell together),
    ``alpha_d_ee`` (ft), ``tool_violations`` (the first in ``tool_first``), ``tool_model``
    (which stages the file says model tools; None without a model), ``gaps`` (stretches a
    timeline leaves unsaid, read as the robot staying put; 0 from version 2 on),
    ``problems`` (one line per failed check, the first problem of each, in that order) and
    ``passed`` (no problem). Raises ``CellSchemaError`` (a ``ScenarioError``) naming the
    field of a malformed file, NaN and infinite numbers included.
    """
    intervals, gaps = robot_intervals(doc)
    version = format_version(doc)
    holes, tasks = _cell_holes(doc), _doc_tasks(doc)
    model = _model(doc, version)
    drilled = _task_intervals(doc, intervals)
    report: dict[str, Any] = {}
    problems: list[str] = []
    for part, found in (_coverage(holes, tasks, drilled), _references(tasks, drilled),
                        _service_times(holes, tasks, drilled), _separation(doc, intervals),
                        _tools(doc, intervals, holes, tasks, model)):
        report.update(part)
        problems += found
    report.update(gaps=gaps, problems=problems, passed=not problems)
    return report
