"""Issue 17: the clutter difficulty family (envs/chair/difficulty.py) — feasible operations,
stored optima re-proved by CP-SAT, and no planner below a proven optimum."""

import numpy as np
import pytest

from assemblyzoo.envs.chair.difficulty import (
    FAMILY,
    clutter_csp,
    clutter_problem,
    family_instance,
)
from assemblyzoo.planners.csp.anytime import anytime_regrasp
from assemblyzoo.planners.csp.backtracking import solve_groups
from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps
from assemblyzoo.planners.csp.model import regrasp_count, violated_constraints


def test_family__twelve_or_more_instances_from_zero_to_many_required_regrasps():
    optima = [i.optimum for i in FAMILY]
    assert len(FAMILY) >= 12 and min(optima) == 0 and max(optima) >= 10
    for base in {i.base for i in FAMILY}:  # more clutter never makes an instance easier
        row = sorted((i.level, i.optimum) for i in FAMILY if i.base == base)
        assert [o for _, o in row] == sorted(o for _, o in row)


@pytest.mark.parametrize("name", ["chair@0.60", "stairs-4@0.40", "grid-2@0.20"])
def test_stored_optimum__re_proved_by_cp_sat(name):
    inst = family_instance(name)
    csp = clutter_problem(inst.base, inst.level, inst.seed).csp
    cp = cpsat_min_regrasps(csp, time_limit=60, workers=1)
    assert cp.status == "optimal" and cp.regrasps == inst.optimum
    assert len(csp.transfers) == inst.transfers
    assert violated_constraints(csp, cp.assignment) == []


def test_clutter__only_shrinks_domains_and_keeps_every_operation_feasible():
    base = clutter_problem("stairs-4", 0.0).csp
    csp = clutter_problem("stairs-4", 0.8).csp
    assert csp.edges == base.edges and csp.transfers == base.transfers
    assert all(np.all(c <= b) for c, b in zip(csp.unary, base.unary, strict=True))
    assert sum(c.sum() for c in csp.unary) < 0.6 * sum(b.sum() for b in base.unary)
    assert solve_groups(csp, rng=np.random.default_rng(0)).solved
    again = clutter_csp(base, 0.8, 0)
    assert all(np.array_equal(a, b) for a, b in zip(again.unary, csp.unary, strict=True))
    other = clutter_csp(base, 0.8, 1)
    assert any(not np.array_equal(a, b) for a, b in zip(other.unary, csp.unary, strict=True))
    with pytest.raises(ValueError, match="level"):
        clutter_csp(base, 1.0, 0)


@pytest.mark.parametrize("name", ["chair@0.60", "stairs-4@0.60", "grid-2@0.40"])
@pytest.mark.parametrize("method", ["min-conflicts", "backtracking"])
def test_alg1__never_reports_fewer_regrasps_than_the_proven_optimum(name, method):
    inst = family_instance(name)
    csp = clutter_problem(inst.base, inst.level, inst.seed).csp
    import time

    t0 = time.perf_counter()
    last = None
    for r in anytime_regrasp(csp, np.random.default_rng(3), budget=200_000, method=method,
                             stop=lambda: time.perf_counter() - t0 > 5.0):
        assert violated_constraints(csp, r.assignment) == []
        assert r.regrasps == regrasp_count(csp, r.assignment) >= inst.optimum
        last = r
    assert last is not None


@pytest.mark.parametrize("name", ["stairs-4@0.00", "chair@0.80"])
def test_naive_csp__finds_the_proven_optimum_where_it_finishes(name):
    """The naive CSP of seed A §IV is complete: where it ends, it ends at the optimum (the
    two family instances it solves within `bench scaling --family`'s 10 s cap)."""
    from assemblyzoo.planners.csp.naive import naive_csp

    inst = family_instance(name)
    res = naive_csp(clutter_problem(inst.base, inst.level, inst.seed).csp)
    assert res.status == "optimal" and res.regrasps == inst.optimum
