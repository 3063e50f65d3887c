"""The relaxed bound and the exact optimum of a leftover case
(planners/scheduling/leftover_oracle.py)."""

import dataclasses

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import (
    LeftoverCase,
    baseline_schedule,
    efficiency_eq_5_3,
    generate_case,
)
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.leftover_oracle import (
    OptimumResult,
    leftover_optimum,
    orders_of,
    relaxed_bound,
)
from assemblyzoo.planners.scheduling.leftover_oracle_model import feasible_ticks
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import SpiaProblem, spia
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE


def test_relaxed_bound__hand_built_case_with_a_known_optimum():
    """Robot 0 alone reaches a (100 s, tool 0) and b (100 s, tool 1): 620 s with its change.
    Shared c (300 s, tool 0) and d (50 s, tool 1): c on robot 0 gives 920 s, c and d on robot
    1 give 300 + 50 + 420 = 770 s, c on robot 1 and d on robot 0 give 670 s: the optimum."""
    p = SpiaProblem(CitySet.of([100.0, 100.0, 300.0, 50.0], np.zeros(4), np.arange(4.0) * 10,
                               np.zeros(4), [0, 1, 0, 1]),
                    ability=np.array([[1, 1, 1, 1], [0, 0, 1, 1]], dtype=bool),
                    current_tool=np.array([0, 0]), t0=0.0, threshold=3.0)
    b = relaxed_bound(p)
    assert b.proven and b.makespan == pytest.approx(670.0)
    assert b.lower_bound == pytest.approx(670.0)
    assert b.assignment.tolist() == [0, 0, 1, 0] and b.tool_changes.tolist() == [1, 0]


@pytest.mark.parametrize("seed", range(6))
def test_relaxed_bound__no_schedule_finishes_before_it(seed):
    case = generate_case("ch5-1", seed, tool_layout="bands")
    b = relaxed_bound(case.problem)
    assert b.proven
    assert baseline_schedule(case).makespan.max() >= b.lower_bound - 1e-6
    for k in (0, 3, 27):
        assert spia(case.problem, k).makespan.max() >= b.lower_bound - 1e-6


# -- the exact optimum (leftover_optimum) ---------------------------------------------------

def _sub_case(case: LeftoverCase, n: int) -> LeftoverCase:
    """The first ``n`` tasks of ``case``: a small case the oracle proves within a second."""
    keep = np.arange(min(n, len(case.cities)))
    p, c = case.problem, case.cities
    sites = c.sites.take(keep)
    problem = dataclasses.replace(p, cities=sites, ability=p.ability[:, keep])
    cities = dataclasses.replace(c, holes=tuple(c.holes[k] for k in keep), sites=sites,
                                 owner=c.owner[keep])
    return dataclasses.replace(case, problem=problem, cities=cities)


def _assert_well_formed(p: SpiaProblem, r: OptimumResult) -> None:
    """Every task drilled once by a robot that reaches it, separation kept, a tool change
    right before every task of another tool than the robot's previous one, each robot's
    intervals back to back from t0 and its makespan their end."""
    assert separation_violations(r.timelines, p.threshold) == 0
    drilled = []
    for j, t in enumerate(r.timelines):
        t.validate()
        tasks = t.task[t.kind == TASK]
        drilled.extend(tasks.tolist())
        assert p.ability[j, tasks].all()
        if len(t):
            assert t.start[0] == pytest.approx(p.t0)
            np.testing.assert_allclose(t.start[1:], t.end[:-1])
            assert r.makespan[j] == pytest.approx(t.finish - p.t0)
        tool = -1
        for i in np.flatnonzero(t.kind == TASK):
            k = int(t.task[i])
            if tool >= 0 and int(p.cities.tool[k]) != tool:
                assert t.kind[i - 1] == TOOL_CHANGE
                assert t.end[i - 1] - t.start[i - 1] == pytest.approx(p.tool_change_time)
            tool = int(p.cities.tool[k])
        assert r.tool_changes[j] == int(np.sum(t.kind == TOOL_CHANGE))
    assert sorted(drilled) == list(range(len(p.cities)))
    assert r.lower_bound <= r.makespan.max() + 1e-9
    assert r.proven == (r.makespan.max() <= r.lower_bound + 1e-6)


#: Two robots, all tasks of one tool. a (300 s) only robot 0 reaches, b (300 s) only robot 1,
#: 1 ft apart: a separation conflict (threshold 3 ft). c (100 s) only robot 0, d (200 s) both.
#: Without separation d goes to robot 1: max(300 + 100, 300 + 200) = 500 s. With it, a and b
#: never run together, so 600 s at least, and robot 0: a, c; robot 1: d, wait, b reach it.
SEPARATION_CASE = SpiaProblem(
    CitySet.of([300.0, 300.0, 100.0, 200.0], [0.0, 1.0, 30.0, 60.0], np.zeros(4), np.zeros(4)),
    ability=np.array([[1, 0, 1, 1], [0, 1, 0, 1]], dtype=bool), current_tool=np.array([0, 0]),
    t0=1000.0, threshold=3.0)


def test_leftover_optimum__proves_the_known_optimum_that_separation_raises():
    p = SEPARATION_CASE
    assert relaxed_bound(p).lower_bound == pytest.approx(500.0)
    r = leftover_optimum(p, time_limit=10.0)
    assert r.found_by == "search"  # no schedule at the relaxed bound: the search proves 600 s
    assert r.proven and r.makespan.max() == pytest.approx(600.0)
    assert r.lower_bound == pytest.approx(600.0) and r.relaxed_bound == pytest.approx(500.0)
    _assert_well_formed(p, r)
    a, b = (r.timelines[j] for j in (0, 1))
    span = {int(t.task[i]): (t.start[i], t.end[i]) for t in (a, b)
            for i in np.flatnonzero(t.kind == TASK)}
    assert span[0][1] <= span[1][0] + 1e-9 or span[1][1] <= span[0][0] + 1e-9


def test_leftover_optimum__counts_tool_changes_and_the_first_tool_is_free():
    """The relaxed bound's hand-built case (tasks far apart): its optimum is the relaxed one,
    670 s, with robot 0's one change (a, b, d on robot 0 start with tool 0 or 1 freely)."""
    p = SpiaProblem(CitySet.of([100.0, 100.0, 300.0, 50.0], np.zeros(4), np.arange(4.0) * 10,
                               np.zeros(4), [0, 1, 0, 1]),
                    ability=np.array([[1, 1, 1, 1], [0, 0, 1, 1]], dtype=bool),
                    current_tool=np.array([1, 1]), t0=0.0, threshold=3.0)
    r = leftover_optimum(p, time_limit=10.0)
    assert r.proven and r.makespan.max() == pytest.approx(670.0)
    assert r.tool_changes.tolist() == [1, 0]
    _assert_well_formed(p, r)


def test_leftover_optimum__is_deterministic():
    case = _sub_case(generate_case("ch5-1", 3), 20)  # proven by a CP-SAT probe
    a, b = (leftover_optimum(case.problem, time_limit=5.0) for _ in range(2))
    assert a.proven and b.proven and a.found_by == b.found_by == "probe"
    for ta, tb in zip(a.timelines, b.timelines, strict=True):
        np.testing.assert_array_equal(ta.task, tb.task)
        np.testing.assert_array_equal(ta.start, tb.start)


def test_leftover_optimum__never_worse_than_its_hint_and_checks_it():
    case = generate_case("ch5-1", 2)
    p = case.problem
    best = min((spia(p, k) for k in range(32)), key=lambda r: r.makespan.max())
    r = leftover_optimum(p, time_limit=2.0, hint=best.timelines)  # SPIA's own times
    assert r.hint_makespan <= best.makespan.max() + 1e-6
    assert r.makespan.max() <= best.makespan.max() + 1e-6
    _assert_well_formed(p, r)
    orders = orders_of(best.timelines)
    r = leftover_optimum(p, time_limit=2.0, hint=orders)  # orders, run as early as they can
    assert r.makespan.max() <= r.hint_makespan + 1e-6
    with pytest.raises(ValueError, match="exactly once"):
        leftover_optimum(p, hint=[o[1:] if j == 0 else o for j, o in enumerate(orders)])
    unreachable = int(np.flatnonzero(~p.ability[0])[0])
    moved = [[k for k in o if k != unreachable] for o in orders]
    moved[0].append(unreachable)
    with pytest.raises(ValueError, match="does not reach"):
        leftover_optimum(p, hint=moved)


def test_feasible_ticks__accepts_spia_times_and_rejects_a_conflict():
    p = SEPARATION_CASE
    orders = [[0, 2], [3, 1]]
    assert feasible_ticks(p, orders, np.array([0, 600, 600, 0]))  # b after a ends
    assert not feasible_ticks(p, orders, np.array([0, 400, 600, 0]))  # a and b together
    assert not feasible_ticks(p, orders, np.array([0, 600, 500, 0]))  # c before a ends
    case = generate_case("ch5-1", 5)
    r = spia(case.problem, 27)
    ticks = np.zeros(len(case.problem.cities), np.int64)
    for t in r.timelines:
        m = t.kind == TASK
        ticks[t.task[m]] = np.round((t.start[m] - case.problem.t0) * 2).astype(np.int64)
    assert feasible_ticks(case.problem, orders_of(r.timelines), ticks)


@pytest.mark.slow
def test_leftover_optimum__no_method_beats_it_on_100_small_cases():
    """SPIA with every heuristic and the baseline never finish before the oracle's lower
    bound, nor before its makespan when it is proven (no hint: the oracle's own search)."""
    proven = 0
    for seed in range(100):
        case = _sub_case(generate_case("ch5-1", seed), 12)
        p = case.problem
        r = leftover_optimum(p, time_limit=3.0)
        _assert_well_formed(p, r)
        proven += r.proven
        floor = r.makespan.max() if r.proven else r.lower_bound
        for k in range(32):
            s = spia(p, k)
            if s.complete:
                assert s.makespan.max() >= floor - 1e-6, (seed, k)
        assert baseline_schedule(case).makespan.max() >= floor - 1e-6, seed
    assert proven >= 90  # a test that could pass with nothing proven would test little


@pytest.mark.parametrize("seed", range(4))
def test_leftover_optimum__full_cases_keep_every_rule_and_bound_every_method(seed):
    case = generate_case("ch5-1", seed)
    p = case.problem
    r = leftover_optimum(p, time_limit=2.0)
    _assert_well_formed(p, r)
    floor = r.makespan.max() if r.proven else r.lower_bound
    assert floor >= relaxed_bound(p).lower_bound - 1e-6
    assert min(spia(p, k).makespan.max() for k in range(32)) >= floor - 1e-6
    assert baseline_schedule(case).makespan.max() >= floor - 1e-6


def test_schedule_optimum_export__passes_the_checker(tmp_path):
    from tests.conftest import exported_schedule

    doc = exported_schedule(tmp_path / "optimum.json", "--method", "optimum", "--time-limit",
                            "3", "--profile", "ch5-1", "--seed", "1")
    assert doc["meta"]["method"] == "optimum" and doc["meta"]["time_limit"] == 3.0
    changes = sum(iv["kind"] == "tool_change" for r in doc["robots"] for iv in r["timeline"])
    assert changes == doc["metrics"]["tool_changes"]
    case = generate_case("ch5-1", 1)
    vbs = max(efficiency_eq_5_3(case, s.makespan, s.tool_changes)
              for s in (spia(case.problem, k) for k in range(32)))
    assert doc["metrics"]["efficiency_eq_5_3"] >= vbs - 1e-9
    assert doc["metrics"]["leftover_lower_bound"] <= doc["metrics"]["leftover_makespan"]


def test_relaxed_bound__without_an_assignment_in_time_falls_back_on_lpt() -> None:
    """A limit too short for CP-SAT to find any assignment (a loaded machine, a large case)
    gives LPT's assignment and a bound below its makespan, not an error; leftover_optimum then
    still returns a schedule (issue 22: CP-SAT at 1 s on rung M)."""
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.planners.scheduling.leftover_oracle import relaxed_bound

    p = rung_case("M", "ch5-1", 0).problem
    r = relaxed_bound(p, time_limit=1e-6)
    assert r.lower_bound <= r.makespan
    assert all(p.ability[j, k] for k, j in enumerate(r.assignment))
    assert r.lower_bound >= float(p.cities.service_time.max()) - 1e-9
