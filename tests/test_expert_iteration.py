"""Expert iteration and the fortified rollout over a policy (policies/expert_iteration.py)."""

import inspect

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import generate_case
from assemblyzoo.planners.scheduling.heuristics import Heuristic
from assemblyzoo.planners.scheduling.rollout import (
    RolloutParams,
    completion_cost,
    cost_of,
    replay,
    rollout,
)
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import SpiaAuction, spia
from assemblyzoo.planners.scheduling.timeline import TASK
from assemblyzoo.policies.expert_iteration import (
    HeuristicPolicy,
    expert_iteration,
    fortified_rollout,
    iteration_curve,
    policy_completion_cost,
    policy_process,
)
from assemblyzoo.policies.per_decision import (
    DecisionRows,
    PerDecisionPolicy,
    collect,
    spia_process,
)

SBS = 5
#: whether ``PerDecisionPolicy.fit`` takes the decision groups yet (self, x, y, group)
_TAKES_GROUP = len(inspect.signature(PerDecisionPolicy.fit).parameters) > 3


class _Learner(PerDecisionPolicy):
    """A small extra-trees policy whose ``fit`` takes ``group`` whatever the base class does."""

    def fit(self, x, y, group=None):
        if _TAKES_GROUP:
            return super().fit(x, y, group)  # type: ignore[call-arg]
        return super().fit(x, y)


def _make():
    return _Learner(base=SBS, n_estimators=5)


def _cases(*seeds):
    return [generate_case("ch5-1", s) for s in seeds]


def _drills_every_task_once(result, p):
    assert result.complete and separation_violations(result.timelines, p.threshold) == 0
    done = sorted(int(t) for tl in result.timelines for t in tl.task[tl.kind == TASK])
    assert done == list(range(len(p.cities)))


@pytest.fixture(scope="module")
def trained():
    """Two expert iterations on two cases (pi_1 from the SBS rollout, pi_2 from pi_1's)."""
    return expert_iteration([c.problem for c in _cases(500, 501)], _make, SBS, iterations=2)


def test_policy_completion_cost__of_a_heuristic_equals_completion_cost():
    p = _cases(510)[0].problem
    a, h = SpiaAuction(p), Heuristic.from_id(SBS)
    for _ in range(6):  # a few decisions in, with other heuristics
        a.step(Heuristic.from_id(19))
    for k in (SBS, 0, 27):
        assert policy_completion_cost(a, HeuristicPolicy(k)) == completion_cost(
            a, Heuristic.from_id(k))
    # the step-by-step choose path agrees with the in-place fast path
    slow = type("Slow", (), {"choose": HeuristicPolicy(SBS).choose})()
    assert policy_completion_cost(a, slow) == completion_cost(a, h)
    assert policy_completion_cost(SpiaAuction(p), HeuristicPolicy(SBS)) == cost_of(spia(p, SBS))


@pytest.mark.parametrize("seed", [520, 521, 522, 523])
def test_fortified_rollout__of_a_heuristic_is_the_rollout_and_never_worse(seed):
    p = generate_case("ch5-1" if seed % 2 else "ch5-2", seed).problem
    result, choices, stats = fortified_rollout(p, HeuristicPolicy(SBS))
    assert cost_of(result) <= cost_of(spia(p, SBS)) == stats.base_cost
    _drills_every_task_once(result, p)
    ro = rollout(p, RolloutParams(base=SBS))
    assert choices == ro.choices and cost_of(result) == cost_of(ro.result)
    assert np.array_equal(replay(p, choices).makespan, result.makespan)


def test_fortified_rollout__of_a_learned_policy_is_never_worse_and_reuse_is_exact(trained):
    for case in _cases(530, 531):
        p = case.problem
        for pi in trained.apprentices:
            own, _ = pi.play(p)
            result, choices, stats = fortified_rollout(p, pi)
            assert stats.base_cost == cost_of(own) and cost_of(result) <= cost_of(own)
            _drills_every_task_once(result, p)
            assert np.array_equal(replay(p, choices).makespan, result.makespan)
            # the base's whole run, then one completion or reuse per outcome of a real choice
            assert 1 <= stats.completions + stats.reused <= stats.distinct_outcomes + 1
    p = _cases(530)[0].problem
    fast = fortified_rollout(p, trained.final)
    slow = fortified_rollout(p, trained.final, reuse=False)
    assert fast[1] == slow[1] and slow[2].reused == 0
    assert fast[2].completions + fast[2].reused == slow[2].completions


def test_policy_process__of_a_heuristic_labels_like_spia_process():
    problems = [c.problem for c in _cases(540)]
    a, b = DecisionRows(), DecisionRows()
    collect(spia_process(problems, SBS), [0], a)
    collect(policy_process(problems, HeuristicPolicy(SBS)), [0], b)
    assert np.array_equal(a.arrays()[0], b.arrays()[0]) and a.y == b.y and a.group == b.group


def test_expert_iteration__two_apprentices_rows_grow_and_deterministic(trained):
    assert len(trained.apprentices) == 2 and len(trained.seconds) == 2
    assert all(n > 0 for n in trained.rows_added)
    assert len(trained.rows.y) == sum(trained.rows_added)
    assert trained.apprentices[1].n_rows_ > trained.apprentices[0].n_rows_
    assert min(trained.rows.y) == 0.0  # regret to each decision's best
    again = expert_iteration([c.problem for c in _cases(500, 501)], _make, SBS, iterations=2)
    assert again.rows_added == trained.rows_added
    x, _ = trained.rows.arrays()
    for a, b in zip(trained.apprentices, again.apprentices, strict=True):
        assert np.array_equal(a.predict(x), b.predict(x))
    with pytest.raises(ValueError, match="iterations"):
        expert_iteration([], _make, SBS, iterations=0)


def test_iteration_curve__one_row_per_iteration_expert_never_below_apprentice(trained):
    held = _cases(550)
    curve = iteration_curve(trained, held, SBS)
    assert [r["iteration"] for r in curve] == [0, 1, 2]
    assert [r["rows"] for r in curve] == [0, trained.rows_added[0], len(trained.rows.y)]
    for r in curve:
        assert 0 < r["apprentice_efficiency_mean"] <= r["expert_efficiency_mean"] + 1e-12 <= 1
        assert r["apprentice_ms_per_case"] > 0 and r["expert_completions_per_case"] >= 1
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    sbs = spia(held[0].problem, SBS)
    assert curve[0]["apprentice_efficiency_mean"] == pytest.approx(
        efficiency_eq_5_3(held[0], sbs.makespan, sbs.tool_changes))
