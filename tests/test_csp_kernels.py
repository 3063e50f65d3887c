"""The compiled CSP kernels equal their pure-Python references (seed A §III-A; AC-3).

Random small CSPs from :func:`make_csp` (collision tables, unary masks, grasp labels, imposed
transfer constraints, some domains over 64 values for multi-word bitsets), random seed plans
and neighbourhoods; the kernels get their arguments as :func:`min_conflicts` prepares them.
"""

from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import assemblyzoo.planners.csp.min_conflicts as mc
from assemblyzoo.planners.csp.arc_consistency_kernel import arc_consistency
from assemblyzoo.planners.csp.dense_csp import dense_csp
from assemblyzoo.planners.csp.kernel_reference import (
    arc_consistency_reference,
    kernel_domains,
    min_conflicts_steps_reference,
)
from assemblyzoo.planners.csp.min_conflicts_kernel import (
    BUDGET,
    NEED_DRAWS,
    SOLVED,
    UNSAT,
    min_conflicts_steps,
)
from assemblyzoo.planners.csp.model import BitIndex, Transfer, make_csp


def _random_index(rng):
    """A BitIndex of a random CSP with some of its transfer constraints imposed."""
    n = int(rng.integers(2, 7))
    sizes = [int(d) for d in rng.choice([1, 2, 3, 4, 5, 66], size=n,
                                        p=[0.1, 0.25, 0.25, 0.2, 0.12, 0.08])]
    density = rng.uniform(0.3, 0.95)
    cons = [(i, j, rng.random((sizes[i], sizes[j])) < density)
            for i in range(n) for j in range(i + 1, n) if rng.random() < 0.5]
    unary = [rng.random(d) < 0.85 for d in sizes]
    n_labels = int(rng.integers(1, 4))
    labels = [rng.integers(0, n_labels, size=d) for d in sizes]
    transfers = []
    for t in range(int(rng.integers(0, 4))):
        alts = tuple(tuple(int(x) for x in rng.choice(n, size=2, replace=False))
                     for _ in range(int(rng.integers(1, 3))))
        transfers.append(Transfer(f"t{t}", alts))
    csp = make_csp(sizes, cons, unary=unary, labels=labels, transfers=transfers)
    choices, pairs = [], set()
    for e, k in csp.choices():  # one link per pair: min_conflicts._link_lists needs it
        pair = frozenset(csp.transfers[e].alternatives[k])
        if pair not in pairs and rng.random() < 0.6:
            choices.append((e, k))
            pairs.add(pair)
    return BitIndex(csp).with_transfers(choices)


def _case(seed):
    """(index, dense, plan, free mask, link lists) of a random call."""
    rng = np.random.default_rng(seed)
    index = _random_index(rng)
    csp = index.csp
    plan = np.array([rng.integers(0, d) for d in csp.domain_sizes], dtype=np.int64)
    free = np.zeros(csp.n_vars, dtype=np.bool_)
    if rng.random() < 0.3:
        free[:] = True
    else:
        free[rng.choice(csp.n_vars, size=int(rng.integers(1, csp.n_vars + 1)),
                        replace=False)] = True
    dense = index.memo("dense", dense_csp)
    return rng, index, dense, plan, free, mc._link_lists(index, dense)


def _steps_args(index, free):
    """watch, chain_of, chain_ptr, chain_members as min_conflicts builds them."""
    csp = index.csp
    free_set = set(np.flatnonzero(free).tolist())
    chains = mc._chains(index, free_set)
    watch = np.array(sorted(free_set.union(*(index.neighbours[v] for v in free_set))),
                     dtype=np.int64)
    return (watch, *mc._chain_arrays(chains, csp.n_vars))


def _ac_both(dense, plan, free, links):
    lk_ptr, lk, lk_off, lk_rev = links
    dom, mask = dense.unary_words.copy(), dense.unary.copy()
    ok, checks = arc_consistency(dom, mask, plan, free, dense.dsz, dense.voff, dense.words,
                                 dense.woff, dense.nb_ptr, dense.nb, dense.ptab_off, dense.ptab,
                                 dense.rev, lk_ptr, lk, lk_off, lk_rev, dense.ltab)
    ref_ok, domains, ref_checks = arc_consistency_reference(dense, plan, free, lk_ptr, lk)
    return (bool(ok), dom, mask, int(checks)), (ref_ok, *kernel_domains(dense, domains, free),
                                                ref_checks)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=150, deadline=None)
def test_arc_consistency__kernel_equals_reference(seed):
    _, _, dense, plan, free, links = _case(seed)
    (ok, dom, mask, checks), (r_ok, r_dom, r_mask, r_checks) = _ac_both(dense, plan, free,
                                                                        links)
    assert ok == r_ok and checks == r_checks
    assert np.array_equal(dom, r_dom) and np.array_equal(mask, r_mask)


def _run_steps(seed):
    """Kernel and reference from one state and one draw block, refilled on NEED_DRAWS.

    Returns the statuses seen and whether any chain existed.
    """
    rng, index, dense, plan, free, links = _case(seed)
    lk_ptr, lk = links[0], links[1]
    watch, chain_of, chain_ptr, chain_members = _steps_args(index, free)
    if rng.random() < 0.3:  # any watch list is valid input; frozen-only ones reach UNSAT
        watch = np.flatnonzero(~free if rng.random() < 0.5 else free | ~free).astype(np.int64)
    (ok, _, mask, _), _ = _ac_both(dense, plan, free, links)
    unary = mask if ok and rng.random() < 0.7 else dense.unary  # AC survivors, as in the solver
    max_steps = int(rng.integers(0, 40))
    steps = int(rng.integers(0, 3))
    block = int(rng.integers(1, 30))
    a_kernel, a_ref = plan.copy(), plan.copy()
    seen = []
    for _ in range(200):
        draws = rng.random(block)
        fixed = (watch, chain_of, chain_ptr, chain_members, lk_ptr, lk, max_steps, steps,
                 draws)
        layout = (dense.dsz, dense.voff, unary, dense.labels, dense.n_labels, dense.nb_ptr,
                  dense.nb, dense.tab_off, dense.tab)
        out = min_conflicts_steps(a_kernel, free, *fixed, *layout)
        ref = min_conflicts_steps_reference(a_ref, free, *fixed, *layout)
        assert tuple(int(x) for x in out) == tuple(int(x) for x in ref)
        assert np.array_equal(a_kernel, a_ref)
        seen.append(int(out[0]))
        steps = int(out[1])
        if out[0] != NEED_DRAWS:
            break
        block = max(block, int(rng.integers(1, 30)))  # the caller may refill with more
    return seen, len(chain_members) > 0


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=150, deadline=None)
def test_min_conflicts_steps__kernel_equals_reference(seed):
    seen, _ = _run_steps(seed)  # asserts kernel == reference on every call of the episode
    assert seen and set(seen) <= {SOLVED, BUDGET, UNSAT, NEED_DRAWS}


def test_min_conflicts_steps__the_comparison_covers_every_status_and_chains():
    statuses, chained = set(), 0
    for seed in range(120):
        seen, has_chain = _run_steps(seed)
        statuses.update(seen)
        chained += has_chain
    assert statuses == {SOLVED, BUDGET, UNSAT, NEED_DRAWS}
    assert chained >= 10


def _reference_arc_consistency(dense, assign, free_mask, lk_ptr, lk, lk_off, lk_rev):
    """Drop-in for min_conflicts._arc_consistency that runs the reference."""
    ok, domains, checks = arc_consistency_reference(dense, assign, free_mask, lk_ptr, lk)
    return ok, kernel_domains(dense, domains, free_mask)[1], checks


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=60, deadline=None)
def test_min_conflicts__same_result_and_stats_with_the_references(seed):
    _, index, _, plan, free, _ = _case(seed)
    variables = np.flatnonzero(free).tolist()
    max_steps = int(np.random.default_rng(seed).integers(1, 3000))
    compiled = mc.min_conflicts(index, plan, rng=np.random.default_rng(seed),
                                max_steps=max_steps, variables=variables)
    kept = mc.arc_consistent_values(index, plan, variables)
    with (mock.patch.object(mc, "min_conflicts_steps", min_conflicts_steps_reference),
          mock.patch.object(mc, "_arc_consistency", _reference_arc_consistency)):
        pure = mc.min_conflicts(index, plan, rng=np.random.default_rng(seed),
                                max_steps=max_steps, variables=variables)
        ref_kept = mc.arc_consistent_values(index, plan, variables)
    assert compiled.status == pure.status
    assert compiled.stats.as_dict() == pure.stats.as_dict()
    if compiled.solved:
        assert np.array_equal(compiled.assignment, pure.assignment)
    assert (kept is None) == (ref_kept is None)
    if kept is not None:
        assert all(np.array_equal(a, b) for a, b in zip(kept, ref_kept, strict=True))
