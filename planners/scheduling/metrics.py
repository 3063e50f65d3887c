"""Schedule efficiency metrics of seed B: eq. 3.4 (two-stage) and eq. 5.3 (tool switching).

Both are ratios of work to elapsed robot time. DECISION: where there is no time to divide by
(a leftover stage without tasks, as on a custom cell whose failures skip nothing and which
relegates no hole; a cell without work) the ratio 0/0 is undefined and the value is NaN — not
1.0, which would count an empty stage as a perfect one in averages over cases; exported
schedule files and ``--json`` write it as null.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def two_stage_efficiency(total_service_time: float, repair_time: ArrayLike,
                         finish_time: ArrayLike) -> float:
    """Seed B eq. 3.4: (sum t_s,j + sum t_f^i) / (2m max_i (t_s^i + t_f^i)).

    ``repair_time`` and ``finish_time`` are per robot (s); a robot's finish time is the end of
    its last interval, so it already holds its repairs and any idle time.
    """
    repair = np.asarray(repair_time, dtype=float)
    finish = np.asarray(finish_time, dtype=float)
    denominator = len(finish) * float(finish.max()) if len(finish) else 0.0
    if denominator <= 0.0:
        return math.nan  # no work at all: undefined (module docstring)
    return float((total_service_time + repair.sum()) / denominator)


def ideal_tool_changes(required_tools: ArrayLike, n_robots: int) -> int:
    """n*_ts of seed B eq. 5.2: n_l - n_c, the tool types required beyond those the robots
    can start with.

    DECISION (docs/wing-cell.md#tools): a robot's first leftover tool is a free choice, for SPIA
    (Alg. 2 line 7 charges no tool change for the initial layer) and the baseline alike, so the
    robots can start with n_c = min(m, n_l) different tools and n*_ts = max(0, n_l - m), a
    lower bound on the tool changes of any schedule (efficiency <= 1 holds).
    ``n_robots`` counts the robots that reach at least one task.
    """
    n_l = len(set(np.asarray(required_tools).tolist()))
    return n_l - min(int(n_robots), n_l)


def tool_switch_efficiency(task_times: ArrayLike, tool_change_time: float, n_ideal_changes: int,
                           robot_task_time: ArrayLike, robot_tool_changes: ArrayLike) -> float:
    """Seed B eq. 5.3: (sum t_task,k + t_ts n*_ts) / (m max_j (t_tasks,j + t_ts n_ts,j)).

    NaN when the denominator is 0 — an empty leftover stage (module docstring).
    """
    busy = np.asarray(robot_task_time, dtype=float)
    changes = np.asarray(robot_tool_changes, dtype=float)
    num = float(np.sum(task_times)) + tool_change_time * n_ideal_changes
    longest = float(np.max(busy + tool_change_time * changes)) if len(busy) else 0.0
    if longest <= 0.0:
        return math.nan
    return num / (len(busy) * longest)
