"""Extended characteristic variables (beyond seed B Table 5.3) on a hand-built case."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.spia_types import SpiaProblem
from assemblyzoo.policies.case_features import extended_feature_names, extended_features


def test_extended_features__hand_built_case() -> None:
    # 4 tasks, 2 robots; robot 0 holds tool 0 and reaches tasks 0-2, robot 1 holds tool 2
    # and reaches tasks 2-3
    problem = SpiaProblem(
        CitySet.of([100.0, 200.0, 300.0, 400.0], [0.0, 2.0, 4.0, 6.0], [1.0, 1.0, 1.0, 1.0],
                   np.zeros(4), [0, 1, 1, 3]),
        ability=np.array([[1, 1, 1, 0], [0, 0, 1, 1]], dtype=bool),
        current_tool=np.array([0, 2]), t0=0.0, threshold=3.0)
    f = dict(zip(extended_feature_names(), extended_features(problem), strict=True))
    assert f["n_tasks"] == 4 and f["total_work"] == 1000.0
    assert f["n_tools_needed"] == 3 and f["n_tools_installed"] == 2
    assert f["tools_missing"] == 2  # tools 1 and 3 are on no robot
    assert f["work_on_installed_tool"] == pytest.approx(0.1)
    assert f["robot_work_max_share"] == pytest.approx(0.7)  # robot 1: tasks 2, 3
    assert f["robot_work_min_share"] == pytest.approx(0.6)  # robot 0: tasks 0-2
    assert f["own_tool_work_min_share"] == 0.0
    assert f["own_tool_work_mean_share"] == pytest.approx((100 / 600) / 2)
    assert f["exclusive_work_share"] == pytest.approx(0.7)
    assert f["tools_in_reach_mean"] == pytest.approx(2.0)
    assert f["top_tool_work_share"] == pytest.approx(0.5)
    assert f["task_x_spread"] == pytest.approx(np.sqrt(5.0))
    assert f["task_y_spread"] == 0.0 and f["mean_service_time"] == 250.0
    assert f["tools_on_no_robot"] == 2  # tools 1 and 3 of the four
    assert f["ideal_tool_changes"] == 1  # three tools needed, two robots start free


def test_extended_features__empty_case_is_all_zero() -> None:
    problem = SpiaProblem(CitySet.of([], [], [], []), ability=np.zeros((4, 0), dtype=bool),
                          current_tool=np.zeros(4, dtype=int), t0=0.0, threshold=3.0)
    assert np.all(extended_features(problem) == 0.0)
