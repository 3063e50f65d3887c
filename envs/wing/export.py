"""The exported wing schedule file (docs/formats.md#schedule-file): its writer.

such files.

Format ``assemblyzoo.wing_schedule/3`` (JSON; strict: no NaN or infinity, null where a value
is undefined):

- ``cell``: ``name``, ``robots`` (name, base [x, y] ft, reach ft, side), ``d_ee`` ft,
  ``alpha``, ``holes`` (id, x, y ft, service_time s, tool, ``element``: the rib or spar bay
  the hole lies on, new in 3) — every hole of the case.
- ``model`` (new in 3): which stages model tool changes, ``{"tool_change_time": s,
  "nominal": {"tool_changes": false}, "leftover": {"tool_changes": B}}``. The nominal stage
  never does (seed B Ch. 3); the leftover stage does for spia, rollout and optimum (Ch. 5)
  and not for two-stage, no-optimisation and greedy (Ch. 3; ``schedule.TOOL_MODEL_METHODS``).
- ``tasks``: what the timelines refer to — nominal holes (id = hole id) and leftover cities
  (id = 100000 + city index) with x, y (centroid) ft, radius (hole extent, 0 for one hole) ft,
  service_time s, tool and the ``holes`` they drill.
- ``robots``: per robot ``name`` and ``timeline``, its intervals in time order, each with
  ``kind`` (task | wait | tool_change | repair | idle), ``task`` (id or null), ``start``,
  ``end`` (s) and ``x``, ``y``, ``radius`` (ft): the disc the end effector occupies, or all
  three null when the robot is out of the way (pulled out of the cell: under repair, at the
  tool changer, retracted).
- ``metrics``: efficiency (eq. 3.4), makespan s, tool_changes (the file's tool_change
  intervals), busy_time and repair_time per robot, ``nominal`` (``end`` s, ``tool_changes``)
  and ``leftover`` (``start`` s, ``tasks``, ``holes``, ``makespan`` s, ``tool_changes``,
  ``makespan_tool_model`` s; new in 3, ``schedule.leftover_figures``), and the method's own
  statistics (null where undefined, e.g. eq. 5.3 of an empty leftover stage,
  ``planners/scheduling/metrics.py``). Counts are integers.

Comparing methods (new in 3): ``makespan`` and ``efficiency`` are each method's own model, and
a stage without tools switches tools for free. A stage's ``tool_changes`` are the changes its
task sequences need (a robot's next task needs another tool; the first tool is free,
``spia_case``): its tool_change intervals where it models tools, the changes it leaves
unmodelled where it does not. ``metrics.leftover.makespan_tool_model`` puts every method's
leftover stage on the tool model of Ch. 5 (a method without it is re-timed with a tool change
at each change, as Table 5.4's baseline is), so two-stage and optimum compare like with like.

Where every robot is, at every instant (new in version 2): each robot's intervals cover
[0, makespan] — the schedule's makespan, the same for every robot — back to back, without gaps.
An ``idle`` interval is time without work: with a position, the robot stands there (a robot
between two tasks stays at its hole); with null, it is out of the way — before its first task,
between its nominal and leftover work, after its last task (seed B §3.2.2 Fig. 3.3: finished
robots "have moved out of the way"; the rule is ``schedule.explicit_timelines``). Version 1
left those stretches as gaps, which said nothing.

The file's checker is ``envs/wing/schedule_check.py`` and its 3D cell
``envs/wing/schedule_cell.py``; both are re-exported here.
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
    leftover_figures,
    nominal_figures,
    stage_models,
)
from assemblyzoo.envs.wing.schedule_cell import schedule_cell
from assemblyzoo.envs.wing.schedule_check import (
    FORMAT,
    MAX_LISTED_VIOLATIONS,
    READ_FORMATS,
    SERVICE_TIME_TOL,
    check_schedule_dict,
    robot_intervals,
    separation_report,
)
from assemblyzoo.envs.wing.two_stage import NominalPlan
from assemblyzoo.envs.wing.types import TOOL_CHANGE_TIME, TOOLS, WingCell
from assemblyzoo.planners.scheduling.timeline import TOOL_CHANGE

__all__ = ["FORMAT", "MAX_LISTED_VIOLATIONS", "READ_FORMATS", "SERVICE_TIME_TOL",
           "check_schedule_dict", "robot_intervals", "schedule_cell", "schedule_to_dict",
           "separation_report"]


def _num(v: float) -> float | None:
    """JSON-safe number: null for NaN or infinity."""
    return float(v) if math.isfinite(v) else None


def _stat(v: Any) -> int | float | None:
    """A method statistic as JSON: a count stays an integer (never 3.0), a number is finite
    or null."""
    if isinstance(v, bool | np.bool_ | int | np.integer):
        return int(v)
    return _num(float(v))


def _holes(cell: WingCell) -> list[dict[str, Any]]:
    """``cell.holes`` of the file: every hole with its element (format 3)."""
    return [{"id": int(cell.hole_id[i]), "x": float(cell.x[i]), "y": float(cell.y[i]),
             "service_time": float(cell.service_time[i]), "tool": TOOLS[cell.tool[i]],
             "element": cell.element_names[cell.element[i]]} for i in range(cell.n_holes)]


def _tasks(plan: NominalPlan, sched: WingSchedule) -> list[dict[str, Any]]:
    """``tasks`` of the file: the nominal holes, then the leftover cities."""
    cell = plan.cell
    tasks = [{"id": int(h), "x": float(cell.x[i]), "y": float(cell.y[i]), "radius": 0.0,
              "service_time": float(cell.service_time[i]), "tool": TOOLS[cell.tool[i]],
              "holes": [int(h)]} for i, h in enumerate(cell.hole_id)
             if not plan.relegated[i]]
    c, s = sched.cities, sched.cities.sites
    for j, holes in enumerate(c.holes):
        tasks.append({"id": CITY_ID_BASE + j, "x": float(s.x[j]), "y": float(s.y[j]),
                      "radius": float(s.radius[j]), "service_time": float(s.service_time[j]),
                      "tool": TOOLS[s.tool[j]], "holes": [int(cell.hole_id[h]) for h in holes]})
    return tasks


def _robots(cell: WingCell, sched: WingSchedule) -> list[dict[str, Any]]:
    """``robots`` of the file: each robot's explicit timeline (module docstring)."""
    robots = []
    for robot, t in zip(cell.robots, explicit_timelines(sched), strict=True):
        timeline = [{"kind": KIND_NAMES_EXPLICIT[t.kind[k]],
                     "task": int(t.task[k]) if t.task[k] >= 0 else None,
                     "start": float(t.start[k]), "end": float(t.end[k]),
                     **({"x": None, "y": None, "radius": None} if math.isnan(t.x[k]) else
                        {"x": float(t.x[k]), "y": float(t.y[k]), "radius": float(t.radius[k])})}
                    for k in range(len(t))]
        robots.append({"name": robot.name, "timeline": timeline})
    return robots


def _metrics(plan: NominalPlan, sched: WingSchedule) -> dict[str, Any]:
    """``metrics`` of the file: the schedule's figures, both stages', the method's own."""
    cell = plan.cell
    return {
        "efficiency": _num(sched.efficiency), "makespan": float(sched.makespan),
        "tool_changes": int(sum(int(np.sum(t.kind == TOOL_CHANGE)) for t in sched.timelines)),
        "busy_time": {r.name: t.busy_time() for r, t in zip(cell.robots, sched.timelines,
                                                            strict=True)},
        "repair_time": {r.name: float(v) for r, v in zip(cell.robots, sched.repair_time,
                                                       strict=True)},
        "nominal": nominal_figures(plan, sched),
        "leftover": leftover_figures(plan, sched, TOOL_CHANGE_TIME),
        **{k: _stat(v) for k, v in sched.stats.items()},
    }


def schedule_to_dict(plan: NominalPlan, sched: WingSchedule, meta: dict[str, Any] | None = None
                     ) -> dict[str, Any]:
    """The schedule file of docs/formats.md#schedule-file for ``sched`` (module docstring)."""
    cell = plan.cell
    models = stage_models(sched)
    return {
        "format": FORMAT,
        "meta": {"method": sched.method, **(meta or {})},
        "cell": {
            "name": cell.name,
            "robots": [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
                       for r in cell.robots],
            "d_ee": cell.d_ee, "alpha": cell.alpha,
            "holes": _holes(cell),
        },
        "model": {"tool_change_time": TOOL_CHANGE_TIME,
                  **{stage: {"tool_changes": on} for stage, on in models.items()}},
        "tasks": _tasks(plan, sched),
        "robots": _robots(cell, sched),
        "metrics": _metrics(plan, sched),
    }
