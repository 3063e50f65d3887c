"""One model of a leftover city (planners/scheduling/city_set.py, seed B §3.3)."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.schedule import run_two_stage
from assemblyzoo.envs.wing.spia_case import generate_case
from assemblyzoo.planners.scheduling.city_set import CitySet
from tests.conftest import plan_for


def test_city_set__of_converts_and_puts_every_city_on_tool_0() -> None:
    c = CitySet.of([100, 50], [0, 3], [1, 2], [0.0, 0.5])
    assert len(c) == 2 and c.service_time.dtype == np.float64 and c.x.dtype == np.float64
    assert c.tool.dtype == np.int64 and c.tool.tolist() == [0, 0]
    assert CitySet.of([1.0], [0.0], [0.0], [0.0], [3]).tool.tolist() == [3]


@pytest.mark.parametrize("field", ["x", "y", "radius", "tool"])
def test_city_set__rejects_an_array_of_another_length(field: str) -> None:
    arrays = {"service_time": np.ones(3), "x": np.zeros(3), "y": np.zeros(3),
              "radius": np.zeros(3), "tool": np.zeros(3, np.int64)}
    arrays[field] = arrays[field][:2]
    with pytest.raises(ValueError, match=f"CitySet.{field}"):
        CitySet(**arrays)


def test_city_set__take_keeps_every_array_in_step() -> None:
    c = CitySet.of([10, 20, 30], [1, 2, 3], [4, 5, 6], [0.1, 0.2, 0.3], [0, 1, 2])
    t = c.take([2, 0])
    assert t.service_time.tolist() == [30, 10] and t.x.tolist() == [3, 1]
    assert t.y.tolist() == [6, 4] and t.radius.tolist() == [0.3, 0.1] and t.tool.tolist() == [2, 0]
    assert len(c.take(np.array([True, False, True]))) == 2


def test_one_city_model__the_spia_case_and_the_wing_s_cities_share_one_city_set() -> None:
    case = generate_case("ch5-1", 0)
    assert case.problem.cities is case.cities.sites
    assert len(case.cities) == len(case.cities.sites) == case.problem.ability.shape[1]


def test_one_city_model__a_schedule_s_cities_hold_their_holes_work() -> None:
    plan = plan_for(1)
    sched = run_two_stage(plan, sample_failures("ch4-1", 4, np.random.default_rng(1)))
    c = sched.cities
    assert len(c) > 0
    np.testing.assert_allclose(c.sites.service_time,
                               [plan.cell.service_time[h].sum() for h in c.holes])
    np.testing.assert_allclose(c.sites.x, [plan.cell.x[h].mean() for h in c.holes])
