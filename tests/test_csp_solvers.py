"""Backtracking (MRV + FC), min-conflicts and the bitset model on CSPs with known answers."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.planners.csp.backtracking import backtracking_search, solve_groups
from assemblyzoo.planners.csp.min_conflicts import (
    arc_consistent_values,
    min_conflicts,
    neighbourhood,
)
from assemblyzoo.planners.csp.model import (
    BitIndex,
    Transfer,
    make_csp,
    pack_rows,
    unpack_rows,
    violated_constraints,
)
from assemblyzoo.planners.csp.naive import exhaustive_min_regrasps
from assemblyzoo.planners.csp.toy import random_sequential_csp


def queens(n):
    cons = []
    for i, j in itertools.combinations(range(n), 2):
        a = np.arange(n)[:, None]
        b = np.arange(n)[None, :]
        cons.append((i, j, (a != b) & (np.abs(a - b) != j - i)))
    return make_csp([n] * n, cons)


def colouring(edges, n_nodes, k):
    ne = ~np.eye(k, dtype=bool)
    return make_csp([k] * n_nodes, [(i, j, ne) for i, j in edges])


@given(st.integers(1, 130), st.integers(1, 5), st.integers(0, 2**32 - 1))
@settings(max_examples=30, deadline=None)
def test_pack_rows__round_trips_any_width(d, r, seed):
    m = np.random.default_rng(seed).random((r, d)) < 0.5
    assert np.array_equal(unpack_rows(pack_rows(m), d), m)


@pytest.mark.parametrize("mrv,fc", [(True, True), (False, False), (True, False), (False, True)])
def test_backtracking__solves_8_queens_with_a_valid_assignment(mrv, fc):
    csp = queens(8)
    res = backtracking_search(csp, mrv=mrv, forward_checking=fc)
    assert res.solved
    assert violated_constraints(csp, res.assignment) == []


@pytest.mark.parametrize("mrv,fc", [(True, True), (False, False)])
def test_backtracking__proves_k4_not_3_colourable_and_3_queens_unsat(mrv, fc):
    k4 = colouring(list(itertools.combinations(range(4), 2)), 4, 3)
    assert backtracking_search(k4, mrv=mrv, forward_checking=fc).status == "unsat"
    assert backtracking_search(queens(3), mrv=mrv, forward_checking=fc).status == "unsat"


def test_backtracking__mrv_and_fc_prune_against_plain_backtracking():
    csp = queens(10)
    plain = backtracking_search(csp, mrv=False, forward_checking=False)
    fc = backtracking_search(csp, mrv=False, forward_checking=True)
    both = backtracking_search(csp, mrv=True, forward_checking=True)
    assert plain.solved and fc.solved and both.solved
    assert fc.stats.assignments < plain.stats.assignments
    assert both.stats.assignments <= fc.stats.assignments
    k5 = colouring(list(itertools.combinations(range(5), 2)), 5, 4)  # unsat: full tree
    p5 = backtracking_search(k5, mrv=False, forward_checking=False)
    f5 = backtracking_search(k5)
    assert p5.status == f5.status == "unsat"
    assert f5.stats.assignments < p5.stats.assignments


def test_backtracking__budget_stops_with_status_budget_and_counts_it():
    res = backtracking_search(queens(12), mrv=False, forward_checking=False, budget=5)
    assert res.status == "budget" and res.stats.assignments == 5 and res.assignment is None


def test_backtracking__honours_unary_masks_and_fixed_values():
    csp = make_csp([3, 3], [(0, 1, ~np.eye(3, dtype=bool))],
                   unary=[np.array([True, False, True]), np.array([False, False, True])])
    res = backtracking_search(csp)
    assert res.solved and list(res.assignment) == [0, 2]
    assert backtracking_search(csp, fixed={0: 2}).status == "unsat"


@given(st.integers(0, 2**32 - 1), st.integers(2, 4), st.floats(0.2, 0.8))
@settings(max_examples=40, deadline=None)
def test_backtracking__agrees_with_exhaustive_search_on_random_csps(seed, d, density):
    rng = np.random.default_rng(seed)
    n = 4
    cons = [(i, j, rng.random((d, d)) < density) for i, j in itertools.combinations(range(n), 2)
            if rng.random() < 0.7]
    csp = make_csp([d] * n, cons)
    best, _ = exhaustive_min_regrasps(csp)
    for mrv, fc in ((True, True), (False, False)):
        res = backtracking_search(csp, mrv=mrv, forward_checking=fc, rng=rng)
        assert res.solved == (best is not None)
        if res.solved:
            assert violated_constraints(csp, res.assignment) == []


def test_backtracking__same_seed_same_plan_and_seeds_differ():
    csp = queens(8)
    a = backtracking_search(csp, rng=np.random.default_rng(3)).assignment
    b = backtracking_search(csp, rng=np.random.default_rng(3)).assignment
    assert np.array_equal(a, b)
    plans = {tuple(backtracking_search(csp, rng=np.random.default_rng(s)).assignment)
             for s in range(6)}
    assert len(plans) > 1


def test_min_conflicts__repairs_8_queens_from_a_random_seed_plan():
    csp = queens(8)
    rng = np.random.default_rng(0)
    res = min_conflicts(BitIndex(csp), rng.integers(0, 8, 8), rng=rng, max_steps=2000)
    assert res.solved and violated_constraints(csp, res.assignment) == []
    assert 0 < res.stats.steps <= 2000


def test_min_conflicts__frozen_conflict_is_unsat_and_frozen_values_stay():
    csp = make_csp([2, 2, 2], [(0, 1, ~np.eye(2, dtype=bool)), (1, 2, ~np.eye(2, dtype=bool))])
    idx = BitIndex(csp)
    assert min_conflicts(idx, np.array([0, 0, 1]), rng=np.random.default_rng(0), max_steps=50,
                         variables=[2]).status == "unsat"
    res = min_conflicts(idx, np.array([0, 0, 0]), rng=np.random.default_rng(0), max_steps=50,
                        variables=[1])
    assert res.solved and list(res.assignment) == [0, 1, 0]


def test_neighbourhood__grows_by_graph_distance():
    chain = make_csp([2] * 5, [(i, i + 1, np.ones((2, 2), bool)) for i in range(4)])
    idx = BitIndex(chain)
    assert neighbourhood(idx, [0], 0) == (0,)
    assert neighbourhood(idx, [0], 2) == (0, 1, 2)
    assert neighbourhood(idx, [2], 10) == (0, 1, 2, 3, 4)


def test_solve_groups__solves_each_operation_alone():
    csp = random_sequential_csp(np.random.default_rng(1), n_ops=3, robots=3, density=0.8)
    res = solve_groups(csp, rng=np.random.default_rng(0))
    if res.solved:
        assert violated_constraints(csp, res.assignment) == []
    else:
        assert res.status == "unsat"


def _chain_csp():
    """Four single-robot operations in a row, each value a grasp label (0..2), the transfers
    t(0, 1), t(1, 2), t(2, 3) imposed; variable 3 collides with a fixed obstacle variable 4
    under labels 0 and 1."""
    blocked = np.array([[False], [False], [True]])  # (d_3 = 3, d_4 = 1)
    transfers = [Transfer(f"t{i}", ((i, i + 1),)) for i in range(3)]
    return make_csp([3, 3, 3, 3, 1], [(3, 4, blocked)], transfers=transfers,
                    groups=[0, 1, 2, 3, 3])


def test_min_conflicts__a_transfer_chain_moves_to_one_free_label_in_one_move():
    csp = _chain_csp()
    idx = BitIndex(csp).with_transfers([(0, 0), (1, 0), (2, 0)])
    seed = np.array([0, 0, 0, 0, 0])  # every transfer kept, the obstacle collides
    res = min_conflicts(idx, seed, rng=np.random.default_rng(0), max_steps=4,
                        variables=[0, 1, 2, 3])
    # One-variable moves would need to break and repair transfers along the chain; the
    # chain move gives all four label 2 at once (one step per member).
    assert res.solved and res.assignment.tolist() == [2, 2, 2, 2, 0]
    assert res.stats.steps == 4


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=60, deadline=None)
def test_min_conflicts__arc_consistency_never_rejects_a_solvable_neighbourhood(seed):
    rng = np.random.default_rng(seed)
    csp = random_sequential_csp(rng, n_ops=3, robots=2, domain=3, density=0.5)
    imposed = csp.choices()[:2]
    idx = BitIndex(csp).with_transfers(imposed)
    plan = rng.integers(0, 3, csp.n_vars)
    free = sorted(rng.choice(csp.n_vars, size=3, replace=False).tolist())
    full = backtracking_search(csp, rng=rng, index=idx)
    if full.solved and rng.random() < 0.7:  # mostly a solvable neighbourhood: scramble a plan
        plan = full.assignment.copy()
        plan[free] = rng.integers(0, 3, len(free))
    solutions = []
    for values in itertools.product(*(range(csp.domain_sizes[v]) for v in free)):
        trial = plan.copy()
        trial[free] = values
        if violated_constraints(csp, trial, imposed) == []:
            solutions.append(trial)
    res = min_conflicts(idx, plan, rng=np.random.default_rng(seed), max_steps=20_000,
                        variables=free)
    if solutions:
        assert res.status != "unsat"  # neither the frozen check nor AC may reject it
    else:
        assert not res.solved
    if res.solved:
        assert any(np.array_equal(res.assignment, s) for s in solutions)
    kept = arc_consistent_values(idx, plan, free)
    assert (kept is None) <= (not solutions)
    for s in solutions:  # AC-3 keeps every value that some solution uses
        assert all(kept[v][s[v]] for v in free)


def test_backtracking__a_wall_clock_stop_ends_a_long_search_within_a_second():
    """Issue 17: backtracking honours the cap inside one search (pigeonhole: 13 variables in
    a clique with 12 colours, unsatisfiable, far beyond a second of search), and so does
    Alg. 1 with ``--method backtracking`` through ``stop()``."""
    import time

    n = 13
    pigeons = colouring(list(itertools.combinations(range(n), 2)), n, n - 1)
    t0 = time.perf_counter()
    res = backtracking_search(pigeons, mrv=False, forward_checking=False,
                              stop=lambda: time.perf_counter() - t0 > 0.3)
    assert res.status == "stopped" and time.perf_counter() - t0 < 1.3
    # asked before the first assignment: a cap already spent stops even a trivial search
    assert backtracking_search(colouring([(0, 1)], 2, 2), stop=lambda: True).status == "stopped"
