"""Rollout over SPIA's per-decision heuristic choices (planners/scheduling/rollout.py)."""

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import generate_case
from assemblyzoo.planners.scheduling.rollout import RolloutParams, cost_of, replay, rollout
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import spia
from assemblyzoo.planners.scheduling.timeline import TASK


@pytest.mark.parametrize("seed", range(50))
def test_rollout__never_worse_than_its_base_and_a_valid_schedule(seed):
    p = generate_case("ch5-1" if seed % 2 else "ch5-2", seed).problem
    base = RolloutParams().base
    ro = rollout(p)
    assert cost_of(ro.result) <= cost_of(spia(p, base))
    assert ro.result.complete
    assert separation_violations(ro.result.timelines, p.threshold) == 0
    done = sorted(int(t) for tl in ro.result.timelines for t in tl.task[tl.kind == TASK])
    assert done == list(range(len(p.cities)))
    again = replay(p, ro.choices)  # the choices reproduce the schedule
    assert np.array_equal(again.makespan, ro.result.makespan)


def test_rollout__deterministic_and_beats_every_fixed_heuristic_somewhere():
    """Same case, same result; and per-decision choice does better than the best of the 32
    fixed heuristics on some case (what makes it worth learning)."""
    better = 0
    for seed in range(6):
        p = generate_case("ch5-1", 100 + seed).problem
        a, b = rollout(p), rollout(p)
        assert a.choices == b.choices and np.array_equal(a.result.makespan, b.result.makespan)
        vbs = min(cost_of(spia(p, k)) for k in range(32))
        better += cost_of(a.result) < vbs
    assert better >= 1


def test_rollout__budget_and_depth_two():
    p = generate_case("ch5-2", 7).problem
    base = cost_of(spia(p, 5))
    tight = rollout(p, RolloutParams(budget=1))
    assert tight.stats.completions <= 32  # one decision's candidates at most, then the base
    assert cost_of(tight.result) <= base
    deep = rollout(p, RolloutParams(depth=2, candidates=(1, 3, 5, 19, 27), budget=400))
    assert cost_of(deep.result) <= base
    with pytest.raises(ValueError, match="depth"):
        rollout(p, RolloutParams(depth=3))


@pytest.mark.parametrize("seed", range(8))
def test_distinct_outcomes__equal_the_brute_force_enumeration(seed):
    from assemblyzoo.planners.scheduling.heuristics import ALL_HEURISTICS, Heuristic
    from assemblyzoo.planners.scheduling.rollout import (
        _state_key,
        brute_force_outcomes,
        distinct_outcomes,
    )
    from assemblyzoo.planners.scheduling.spia import SpiaAuction

    p = generate_case("ch5-2", 40 + seed).problem
    rng = np.random.default_rng(seed)
    a = SpiaAuction(p)
    order = list(ALL_HEURISTICS)
    while not a.done:
        actor = a.next_bidder()
        fast, slow = distinct_outcomes(a, order), brute_force_outcomes(a, order)
        assert [k for _, k in fast] == [k for _, k in slow]
        assert [_state_key(x, actor) for x, _ in fast] == [_state_key(x, actor) for x, _ in slow]
        a.step(Heuristic.from_id(int(rng.integers(32))))


def test_schedule_rollout_export__passes_the_checker_and_matches_the_planner(tmp_path):
    from assemblyzoo.cli import main
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3
    from tests.conftest import exported_schedule

    doc = exported_schedule(tmp_path / "rollout.json", "--method", "rollout", "--base", "7",
                            "--profile", "ch5-2", "--seed", "2")
    assert doc["meta"]["base_heuristic"] == 7
    case = generate_case("ch5-2", 2)
    ro = rollout(case.problem, RolloutParams(base=7))
    assert doc["metrics"]["efficiency_eq_5_3"] == pytest.approx(
        efficiency_eq_5_3(case, ro.result.makespan, ro.result.tool_changes))
    assert main(["schedule", "wing", "--method", "rollout", "--base", "40", "--out",
                 str(tmp_path / "x.json")]) == 2  # error: ... --base ... (cli.main)
    assert not (tmp_path / "x.json").exists()


def _plain_rollout(p, params):
    """The one-step fortified rollout with every completion played (no reuse; the
    reference): (choices, cost, completions)."""
    from assemblyzoo.planners.scheduling.rollout import (
        _finish,
        _limit,
        candidate_order,
        distinct_outcomes,
    )
    from assemblyzoo.planners.scheduling.spia import SpiaAuction, result_of

    base, order, limit = (candidate_order(params.base, params.candidates)[0],
                          candidate_order(params.base, params.candidates), _limit(p))
    best, completions, choices = None, 0, []

    def record(a, played):
        nonlocal best
        cost = cost_of(result_of(a))
        if best is None or cost < best[0]:
            best = (cost, played)
        return cost

    a = SpiaAuction(p)
    while not a.done and len(choices) < limit:
        if params.budget is not None and completions >= params.budget:
            choices += _finish(a, base, limit - len(choices))
            break
        outcomes = distinct_outcomes(a, order)
        chosen, chosen_cost = outcomes[0], None
        if len(outcomes) > 1:
            for nxt, k in outcomes:
                done = nxt.copy()
                completions += 1
                cost = record(done, choices + [k] + _finish(done, base, limit))
                if chosen_cost is None or cost < chosen_cost:
                    chosen, chosen_cost = (nxt, k), cost
        a.__dict__.update(chosen[0].__dict__)
        choices.append(chosen[1])
    own = record(a, choices)
    return best[1], best[0], completions, best[0] < own


@pytest.mark.parametrize("seed", range(6))
def test_rollout__reusing_played_completions_equals_playing_every_one(seed):
    p = generate_case("ch5-2" if seed % 2 else "ch5-1", 200 + seed).problem
    for params in (RolloutParams(base=7), RolloutParams(base=5, budget=9),
                   RolloutParams(base=27, candidates=(3, 27, 9, 16))):
        ro = rollout(p, params)
        choices, cost, completions, fortified = _plain_rollout(p, params)
        assert list(ro.choices) == choices and cost_of(ro.result) == cost
        assert ro.stats.completions == completions
        assert ro.stats.improved_by_fortification == fortified
