"""The seven characteristic variables of seed B Table 5.3, computed from a leftover case.

Seed B names them only; the formulas (DECISIONS) are:

1. ``c1_total_failure_duration``: sum of every repair time of the nominal stage (s).
2. ``c2_mean_failure_x``: mean over failures of the centroid x of the holes each failure made
   the robot skip (ft); 0 when no failure skipped work.
3. ``c3_tool_duration_spread``: standard deviation, over the tool types the leftover tasks need,
   of the total service time of each type's tasks (s).
4. ``c4_tool_overlap_spread``: standard deviation, over those tool types, of the mean reach
   overlap (number of robots that reach a task) of each type's tasks.
5. ``c5_mean_failure_overlap``: mean reach overlap of all leftover tasks.
6. ``c6_mean_task_distance``: mean distance between the centroids of all pairs of leftover
   tasks (ft); 0 with fewer than two tasks.
7. ``c7_failure_density``: failures per robot-hour of the nominal stage.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.columns import FEATURES  # the names, in the datasets' column order
from assemblyzoo.envs.wing.spia_case import LeftoverCase

__all__ = ["FEATURES", "characteristic_variables"]


def characteristic_variables(case: LeftoverCase) -> NDArray[np.float64]:
    """(7,) the Table 5.3 variables of ``case``, in ``FEATURES`` order."""
    p = case.problem
    c = p.cities
    overlap = p.overlap.astype(float)
    tools = np.unique(c.tool)
    if len(c):
        per_tool_time = np.array([c.service_time[c.tool == t].sum() for t in tools])
        per_tool_overlap = np.array([overlap[c.tool == t].mean() for t in tools])
    else:
        per_tool_time = per_tool_overlap = np.zeros(1)
    n = len(c)
    if n >= 2:
        i, j = np.triu_indices(n, 1)
        mean_dist = float(np.hypot(c.x[i] - c.x[j], c.y[i] - c.y[j]).mean())
    else:
        mean_dist = 0.0
    n_robots = p.n_robots
    hours = n_robots * case.nominal_end / 3600.0
    return np.array([
        float(case.failure_durations.sum()),
        float(case.failure_x.mean()) if len(case.failure_x) else 0.0,
        float(per_tool_time.std()),
        float(per_tool_overlap.std()),
        float(overlap.mean()) if n else 0.0,
        mean_dist,
        len(case.failure_durations) / hours if hours > 0 else 0.0,
    ])
