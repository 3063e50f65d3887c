"""Seed A Alg. 1, the public impose step, the naive CSP and the CP-SAT oracle."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.chair.assembly_core import load_problem
from assemblyzoo.planners.csp.anytime import (
    AnytimeRegrasp,
    UnsatisfiableError,
    anytime_regrasp,
    fallback_combinations,
    impose_transfers,
)
from assemblyzoo.planners.csp.backtracking import solve_groups
from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps
from assemblyzoo.planners.csp.model import (
    Transfer,
    make_csp,
    regrasp_count,
    satisfied_transfers,
    violated_constraints,
)
from assemblyzoo.planners.csp.naive import exhaustive_min_regrasps, naive_csp
from assemblyzoo.planners.csp.toy import random_sequential_csp


def toy_known_optimum():
    """Two grasp ops feeding one 2-robot op: labels force exactly one regrasp.

    Grasp op 0 can only use grasp label 0, grasp op 1 only label 1; in the assembly op the
    two robots collide unless they use the same label, so one of the two transfers fails.
    """
    same = np.array([[True, False], [False, True]])
    return make_csp([1, 1, 2, 2], [(2, 3, same)],
                    labels=[np.array([0]), np.array([1]), np.array([0, 1]), np.array([0, 1])],
                    groups=[0, 1, 2, 2],
                    transfers=[Transfer("a", ((0, 2),)), Transfer("b", ((1, 3),))])


def small(seed, n_ops=2):
    return random_sequential_csp(np.random.default_rng(seed), n_ops=n_ops, robots=2, domain=3,
                                 n_labels=3, density=0.75)


def test_toy__every_method_finds_the_known_optimum_of_one_regrasp():
    csp = toy_known_optimum()
    assert exhaustive_min_regrasps(csp)[0] == 1
    assert cpsat_min_regrasps(csp).regrasps == 1
    assert naive_csp(csp).regrasps == 1
    reports = list(anytime_regrasp(csp, np.random.default_rng(0), method="backtracking"))
    assert reports[-1].regrasps == 1


def _check_reports(csp, reports):
    assert reports and reports[0].n == 0
    for prev, cur in zip(reports, reports[1:], strict=False):
        assert cur.regrasps < prev.regrasps
        assert cur.stats.work >= prev.stats.work
    for r in reports:
        assert violated_constraints(csp, r.assignment, r.imposed) == []
        assert regrasp_count(csp, r.assignment) == r.regrasps
        assert set(r.imposed) <= {(e, k) for e, t in enumerate(csp.transfers)
                                  for k, (x, y) in enumerate(t.alternatives)
                                  if csp.labels[x][r.assignment[x]]
                                  == csp.labels[y][r.assignment[y]]}


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=25, deadline=None)
def test_alg1__reports_strictly_fewer_regrasps_and_every_plan_is_valid(seed):
    csp = small(seed)
    if not solve_groups(csp).solved:
        with pytest.raises(UnsatisfiableError):
            list(anytime_regrasp(csp, np.random.default_rng(seed)))
        return
    reports = list(anytime_regrasp(csp, np.random.default_rng(seed)))
    _check_reports(csp, reports)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=20, deadline=None)
def test_alg1_with_complete_local_search__reaches_the_exhaustive_optimum(seed):
    """Seed A Prop. 4.2: backtracking in the neighbourhood makes Alg. 1 optimal."""
    csp = small(seed)
    best, _ = exhaustive_min_regrasps(csp)
    if best is None:
        return
    reports = list(anytime_regrasp(csp, np.random.default_rng(seed), method="backtracking"))
    _check_reports(csp, reports)
    assert reports[-1].regrasps == best


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=20, deadline=None)
def test_cpsat_and_naive__agree_with_exhaustive_search(seed):
    csp = small(seed)
    best, _ = exhaustive_min_regrasps(csp)
    cp = cpsat_min_regrasps(csp, time_limit=20)
    naive = naive_csp(csp)
    if best is None:
        assert cp.status == "unsat" and naive.status == "unsat"
        return
    assert cp.status == "optimal" and cp.regrasps == best and cp.bound == best
    assert violated_constraints(csp, cp.assignment) == []
    assert regrasp_count(csp, cp.assignment) == best
    assert naive.status == "optimal" and naive.regrasps == best
    assert violated_constraints(csp, naive.assignment, naive.imposed) == []


def test_alg1__same_seed_gives_identical_reports():
    csp = small(7, n_ops=5)
    if not solve_groups(csp).solved:
        pytest.skip("instance infeasible")
    a = list(anytime_regrasp(csp, np.random.default_rng(5)))
    b = list(anytime_regrasp(csp, np.random.default_rng(5)))
    assert [r.regrasps for r in a] == [r.regrasps for r in b]
    assert all(np.array_equal(x.assignment, y.assignment) for x, y in zip(a, b, strict=True))
    assert [r.stats.as_dict() for r in a] == [r.stats.as_dict() for r in b]


def test_alg1__budget_stops_the_generator_and_counts_work():
    csp = small(11, n_ops=5)
    if not solve_groups(csp).solved:
        pytest.skip("instance infeasible")
    reports = list(anytime_regrasp(csp, np.random.default_rng(0), budget=1))
    assert len(reports) <= 1


def test_impose_transfers__keeps_the_transfers_and_the_collision_constraints():
    csp = toy_known_optimum()
    seed = solve_groups(csp).assignment
    res = impose_transfers(csp, seed, [(0, 0)], rng=np.random.default_rng(0), budget=100)
    assert res.solved and violated_constraints(csp, res.assignment, [(0, 0)]) == []
    both = impose_transfers(csp, seed, [(0, 0), (1, 0)], rng=np.random.default_rng(0),
                            budget=1000, method="backtracking")
    assert both.status == "failed" and both.assignment is None
    assert both.stats.assignments > 0
    tiny = impose_transfers(csp, seed, [(0, 0), (1, 0)], rng=np.random.default_rng(0),
                            budget=1)
    assert tiny.status in ("budget", "failed") and tiny.stats.work <= 1


def test_satisfied_transfers__any_alternative_removes_the_regrasp():
    csp = make_csp([1, 1, 1], [], labels=[np.array([4]), np.array([5]), np.array([5])],
                   groups=[0, 0, 1], transfers=[Transfer("s", ((0, 2), (1, 2)))])
    assert satisfied_transfers(csp, [0, 0, 0]) == ((0, 1),)
    assert regrasp_count(csp, [0, 0, 0]) == 0


@pytest.mark.parametrize("kept", [[], [(0, 0)], [(0, 0), (1, 1)], [(1, 0), (3, 2), (2, 0)],
                                  [(0, 0), (1, 0), (2, 0), (3, 1)]])
def test_alg1_fallback_phases__partition_every_combination_by_overlap(kept):
    tr = [Transfer("a", ((0, 1),)), Transfer("b", ((0, 2), (1, 2))), Transfer("c", ((2, 3),)),
          Transfer("d", ((1, 3), (0, 3), (2, 3))), Transfer("e", ((0, 1),))]
    csp = make_csp([2] * 4, [], transfers=tr)
    n = len(kept) + 1
    every = {frozenset(zip(sub, ks, strict=True))
             for sub in itertools.combinations(range(len(tr)), n)
             for ks in itertools.product(*(range(len(tr[e].alternatives)) for e in sub))}
    order = [3, 1, 4, 0, 2]
    phases = [list(fallback_combinations(csp, kept, order, j)) for j in range(len(kept) + 1)]
    flat = [frozenset(c) for phase in phases for c in phase]
    assert len(flat) == len(set(flat)) and set(flat) == every
    assert {frozenset(c) for c in phases[0]} == {frozenset((*kept, c)) for c in csp.choices()
                                                 if c[0] not in {e for e, _ in kept}}
    for j, phase in enumerate(phases):  # phase j drops exactly j kept constraints
        assert all(len(set(kept) - set(c)) == j for c in phase)


REFERENCE = Path(__file__).parent / "data" / "anytime_reference.json"


def _key(r):
    return (r.regrasps, r.n, r.h, r.imposed, r.kept, r.assignment.tolist(), r.stats.as_dict())


def _drive_by_hand(csp, seed, budget):
    """Seed A Alg. 1 stepped through AnytimeRegrasp: its own next_choice, then fallback."""
    state = AnytimeRegrasp(csp, np.random.default_rng(seed), budget=budget)
    reports = [state.report()]
    while state.end in ("", "exhausted"):
        if state.end == "exhausted":
            res = state.fallback()
            if res is None:
                break
        else:
            choice = state.next_choice()
            assert choice in state.available()
            assert state.tries[choice] == min(state.tries[c] for c in state.available())
            res = state.impose(choice)
            if not res.solved:
                continue
        assert state.improvements == len(reports)
        reports.append(state.report())
    assert state.end in ("budget", "failed", "all kept")
    return reports


@pytest.mark.parametrize("problem, seed, budget", [("chair", 0, 20000), ("chair", 2, 20000),
                                                   ("grid-2", 3, 200000),
                                                   ("stairs-4", 1, 3000)])
def test_alg1_state__driven_by_hand_yields_the_reports_of_anytime_regrasp(problem, seed,
                                                                          budget):
    csp = load_problem(problem).csp
    by_hand = _drive_by_hand(csp, seed, budget)
    reports = list(anytime_regrasp(csp, np.random.default_rng(seed), budget=budget))
    assert [_key(r) for r in by_hand] == [_key(r) for r in reports]


def test_alg1_state__epoch_and_budget_too_small():
    csp = load_problem("chair").csp
    state = AnytimeRegrasp(csp, np.random.default_rng(1), budget=20000)
    assert state.kept == satisfied_transfers(csp, state.plan)
    assert {c[0] for c in state.prioritised}.isdisjoint({e for e, _ in state.kept})
    assert sorted(state.prioritised) == [c for c in csp.choices()
                                         if c[0] not in {e for e, _ in state.kept}]
    assert state.available() == list(state.prioritised)  # every h = 0 grows
    assert state.next_choice() == state.prioritised[0]
    with pytest.raises(RuntimeError):
        state.fallback()  # only once the prioritised phase is exhausted
    tiny = AnytimeRegrasp(csp, np.random.default_rng(1), budget=1)
    assert tiny.plan is None and tiny.end == "no plan"
    assert list(anytime_regrasp(csp, np.random.default_rng(1), budget=1)) == []


def test_alg1__reports_match_the_recorded_reference():
    """anytime_regrasp as recorded before Alg. 1 became a steppable state (same RNG stream)."""
    doc = json.loads(REFERENCE.read_text())
    assert len(doc["cases"]) == 6
    for case in doc["cases"]:
        csp = load_problem(case["problem"]).csp
        got = [[r.regrasps, r.n, r.h, [list(c) for c in r.imposed], r.stats.work]
               for r in anytime_regrasp(csp, np.random.default_rng(case["seed"]),
                                        budget=case["budget"])]
        assert got == case["reports"], (case["problem"], case["seed"])


def test_anytime_backtracking__the_wall_clock_cap_reaches_inside_a_search():
    """Issue 17: with ``--method backtracking`` the cap was only asked between local
    searches, so one long search ran past it; ``stop()`` now reaches the search itself
    (``impose_transfers`` reports "stopped"), and Alg. 1 ends within the cap."""
    import time

    from assemblyzoo.planners.csp.anytime import impose_transfers, local_sources

    csp = load_problem("grid-2").csp
    seed = solve_groups(csp, rng=np.random.default_rng(0)).assignment
    choice = next(c for c in csp.choices() if local_sources(csp, seed, [c]))
    res = impose_transfers(csp, seed, [choice], rng=np.random.default_rng(1), budget=10**9,
                           method="backtracking", stop=lambda: True)
    assert res.status == "stopped" and not res.solved
    t0 = time.perf_counter()
    reports = list(anytime_regrasp(csp, np.random.default_rng(0), budget=10**9,
                                   method="backtracking",
                                   stop=lambda: time.perf_counter() - t0 > 1.0))
    assert reports and time.perf_counter() - t0 < 2.0
