"""The chair grasp-planning problem (seed A §V-A): structure, optimum, plans, export."""

import dataclasses
import functools

import numpy as np
import pytest

from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import SamplingParams
from assemblyzoo.envs.chair.plan_export import export_plan, verify_operation
from assemblyzoo.envs.chair.problem import (
    assign_robots,
    build_problem,
    transfers_of,
)
from assemblyzoo.envs.chair.stairs_grid import expected_transfers
from assemblyzoo.envs.chair.tables import _load, _save, cache_key
from assemblyzoo.planners.csp.anytime import anytime_regrasp
from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps
from assemblyzoo.planners.csp.model import regrasp_count, violated_constraints

#: reduced sampling for tests (the CLI and benchmarks use the defaults)
TEST_PARAMS = SamplingParams(bases_per_grasp=4, base_tries=16, seed=0)


@functools.cache
def chair():
    return build_problem(cg.chair_task(), TEST_PARAMS, use_cache=False)


@functools.cache
def optimum():
    return cpsat_min_regrasps(chair().csp, time_limit=60)


def test_chair__has_the_operations_variables_and_transfers_of_seed_a():
    p = chair()
    assert len(p.task.operations) == 11
    assert [o.n_robots for o in p.task.assembly_operations()] == [3, 3, 4]
    assert p.csp.n_vars == 8 + 3 + 3 + 4
    assert len(p.csp.transfers) == 10
    assert sorted(len(t.alternatives) for t in p.csp.transfers) == [1] * 8 + [3, 3]
    assert all(p.csp.groups[i] == p.csp.groups[j] for i, j in p.csp.edges)


def test_chair__cpsat_optimum_is_one_regrasp_of_side_right():
    p, res = chair(), optimum()
    assert res.status == "optimal" and res.regrasps == 1 and res.bound == 1
    assert violated_constraints(p.csp, res.assignment) == []
    names = [t.name for t in p.csp.transfers]
    free = dataclasses.replace(p.csp, transfers=tuple(
        t for t in p.csp.transfers if t.name != "grasp_side_right->chair_B"))
    assert "grasp_side_right->chair_B" in names
    assert cpsat_min_regrasps(free, time_limit=60).regrasps == 0


def test_chair__alg1_improves_monotonically_with_valid_plans():
    p = chair()
    reports = list(anytime_regrasp(p.csp, np.random.default_rng(3), budget=200_000))
    assert reports[0].regrasps <= 10
    for prev, cur in zip(reports, reports[1:], strict=False):
        assert cur.regrasps < prev.regrasps
    for r in reports:
        assert violated_constraints(p.csp, r.assignment, r.imposed) == []
    assert reports[-1].regrasps >= optimum().regrasps


def test_chair__robots_keep_transferred_assemblies_and_differ_within_an_operation():
    p = chair()
    plan = optimum().assignment
    robots = assign_robots(p, plan, 4)
    for g in range(len(p.task.operations)):
        members = p.csp.group_variables(g)
        assert len({int(robots[v]) for v in members}) == len(members)
    for t in p.csp.transfers:
        for x, y in t.alternatives:
            if p.csp.labels[x][plan[x]] == p.csp.labels[y][plan[y]]:
                assert robots[x] == robots[y]
                break
    with pytest.raises(ValueError, match="more than 2 robots"):
        assign_robots(p, plan, 2)


def test_chair__exported_plan_rebuilds_collision_free_and_grasps_what_it_claims():
    p = chair()
    plan = optimum().assignment
    out = export_plan(p, plan, 4)
    assert out["regrasps"] == regrasp_count(p.csp, plan) == 1
    assert len(out["operations"]) == 11
    for op in out["operations"]:
        assert verify_operation(op) == []


def test_chair__export_check_catches_a_colliding_pair():
    p = chair()
    plan = optimum().assignment.copy()
    i, j = next((i, j) for i, j in p.csp.edges if not p.csp.allowed(i, j).all())
    a, b = np.argwhere(~p.csp.allowed(i, j))[0]
    plan[i], plan[j] = a, b
    op = export_plan(p, plan, 4)["operations"][p.csp.groups[i]]
    assert any(msg.startswith("contact") for msg in verify_operation(op))


def test_tables__cache_round_trips_and_key_tracks_the_parameters(tmp_path):
    p = chair()
    from assemblyzoo.envs.chair.tables import compute_precompute

    task = cg.stairs_task(1)
    small = SamplingParams(per_edge=1, bases_per_grasp=2, base_tries=4, max_values=6)
    pre = compute_precompute(task, small)
    _save(tmp_path / "x.npz", pre)
    back = _load(tmp_path / "x.npz", pre.key)
    assert back.from_cache and back.pairs == pre.pairs
    assert all(np.array_equal(a, b) for a, b in zip(pre.tables, back.tables, strict=True))
    assert all(np.array_equal(a.configs, b.configs) for a, b in
               zip(pre.values, back.values, strict=True))
    assert cache_key(p.task, TEST_PARAMS, 4) != cache_key(
        p.task, dataclasses.replace(TEST_PARAMS, seed=1), 4)


@pytest.mark.parametrize("name,n", [("stairs-4", 12), ("stairs-25", 75), ("grid-2", 20),
                                    ("grid-3", 45)])
def test_scaling_tasks__transfer_counts_match_table_i(name, n):
    task = cg.task_by_name(name)
    var_of = {}
    for o, op in enumerate(task.operations):
        for a in op.inputs:
            var_of[(o, a)] = len(var_of)
    assert len(transfers_of(task, var_of)) == expected_transfers(task) == n
    sizes = {op.n_robots for op in task.assembly_operations()}
    assert sizes == ({3} if name.startswith("stairs") else {5})


@pytest.mark.parametrize("task", [cg.grid_task(1), cg.stairs_task(2)], ids=["grid-1", "stairs-2"])
def test_block_tasks__every_transfer_can_be_kept(task):
    """Seed A Table I: Grid-2x2 and the small staircases are solved with no regrasp; the
    block geometry must allow it (every operation solvable and every transfer keepable)."""
    params = SamplingParams(per_edge=3, bases_per_grasp=6, base_tries=32, max_values=80)
    p = build_problem(task, params, use_cache=False)
    res = cpsat_min_regrasps(p.csp, time_limit=60, workers=1)
    assert res.status == "optimal" and res.regrasps == 0
    assert violated_constraints(p.csp, res.assignment) == []
