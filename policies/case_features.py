"""Extended characteristic variables of a leftover case, beyond seed B Table 5.3.

Table 5.3's seven variables describe the failures and the leftovers' geometry; they say
nothing about the robots' installed tools, although SPIA's first decision (d_1: start on the
layer of the robot's current tool) and eq. 5.3's ideal tool changes turn on them. These
variables add the tool and reach structure of the case, all computed before any scheduling
(from ``SpiaProblem``'s arrays); work is service time in s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.metrics import ideal_tool_changes
from assemblyzoo.planners.scheduling.spia_types import SpiaProblem

EXTENDED: tuple[str, ...] = (
    "n_tasks",
    "total_work",
    "n_tools_needed",
    "n_tools_installed",
    "tools_missing",  # needed tool types installed on no robot (eq. 5.3's n*_ts)
    "work_on_installed_tool",  # share of work some robot that reaches it holds the tool for
    "robot_work_max_share",  # max over robots of reachable work / total work
    "robot_work_min_share",
    "own_tool_work_min_share",  # min over robots of the share of its reach on its own tool
    "own_tool_work_mean_share",
    "exclusive_work_share",  # work only one robot reaches
    "tools_in_reach_mean",
    "top_tool_work_share",
    "task_x_spread",  # ft
    "task_y_spread",  # ft
    "mean_service_time",  # s
    "tools_on_no_robot",  # n*: of the cell's N_TOOLS tools, those installed on no robot
    "ideal_tool_changes",  # eq. 5.2's n*_ts, free-first-tool rule (scheduling/metrics.py)
)
N_TOOLS = 4  # seed B §5.5.1: 7/16, 3/8, 5/16, 1/4 in


def extended_feature_names() -> list[str]:
    """Names of ``extended_features``' columns, in order."""
    return list(EXTENDED)


def extended_features(problem: SpiaProblem) -> NDArray[np.float64]:
    """(len(EXTENDED),) variables of a ``SpiaProblem`` (its cities' service times, tools and
    centroids, its ability and current tools)."""
    c = problem.cities
    t = np.asarray(c.service_time, dtype=np.float64)
    tool = np.asarray(c.tool, dtype=np.int64)
    able = np.asarray(problem.ability, dtype=bool)  # (R, n)
    cur = np.asarray(problem.current_tool, dtype=np.int64)  # (R,)
    total = float(t.sum())
    if t.size == 0 or total <= 0:
        return np.zeros(len(EXTENDED))
    needed = np.unique(tool)
    own = able & (tool[None, :] == cur[:, None])  # (R, n) reachable and on the robot's tool
    reach_work = able.astype(float) @ t  # (R,)
    own_work = own.astype(float) @ t
    safe = np.where(reach_work > 0, reach_work, 1.0)
    own_share = np.where(reach_work > 0, own_work / safe, 0.0)
    per_tool = np.array([t[tool == k].sum() for k in needed])
    return np.array([
        float(t.size), total, float(needed.size), float(np.unique(cur).size),
        float(np.setdiff1d(needed, cur).size),
        float(t[own.any(axis=0)].sum() / total),
        float(reach_work.max() / total), float(reach_work.min() / total),
        float(own_share.min()), float(own_share.mean()),
        float(t[able.sum(axis=0) == 1].sum() / total),
        float(np.mean([np.unique(tool[row]).size for row in able])),
        float(per_tool.max() / total),
        float(np.std(c.x)), float(np.std(c.y)), float(t.mean()),
        float(N_TOOLS - np.unique(cur).size),
        float(ideal_tool_changes(tool, int(able.any(axis=1).sum()))),
    ])
