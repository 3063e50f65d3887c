"""Ability from base positions and the stationary placement search (seed B §4.4, §4.4.1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.wing import mobility as mob
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.schedule import run_two_stage
from assemblyzoo.envs.wing.two_stage import execute_nominal, leftover_cities
from assemblyzoo.planners.scheduling.base_placement import (
    AbilityMemo,
    candidate_offsets,
    city_ability,
    exhaustive_placement_search,
    hole_ability,
    makespan_lower_bound,
    market_from_bases,
    placement_search,
)
from tests.conftest import plan_for


def low_cases(n: int, profile: str = "ch4-5", seed: int = 3, pool: int = 16) -> list:
    plan = plan_for(1)
    rng = np.random.default_rng(seed)
    fs = [sample_failures(profile, 4, rng) for _ in range(pool)]
    eff = [run_two_stage(plan, f).efficiency for f in fs]
    return [fs[i] for i in np.argsort(eff, kind="stable")[:n]]


def test_candidate_offsets__are_seed_b_s_11_placements_of_10_inches() -> None:
    off = candidate_offsets()
    assert len(off) == 11 and off[5] == 0.0
    assert np.allclose(np.diff(off), 10 / 12)


def test_hole_ability__follows_the_base_along_x() -> None:
    x = np.linspace(-5, 25, 301)
    y = np.zeros_like(x)
    reach = np.array([5.0])
    for bx in (0.0, 3.0, 10.0):
        a = hole_ability(np.array([[bx, 0.0]]), reach, x, y)[0]
        assert a.any()
        assert np.isclose(x[a].min(), bx - 5) and np.isclose(x[a].max(), bx + 5)
    # moving right gains holes on the right and loses some on the left
    a0 = hole_ability(np.array([[0.0, 0.0]]), reach, x, y)[0]
    a1 = hole_ability(np.array([[2.0, 0.0]]), reach, x, y)[0]
    assert (a1 & ~a0).any() and (a0 & ~a1).any() and x[a1 & ~a0].min() > x[a0 & ~a1].max()


def test_hole_ability__takes_a_reach_map_callable() -> None:
    x, y = np.array([0.0, 1.0, 2.0]), np.zeros(3)
    calls = []

    def reach_fn(k, base, hx, hy):
        calls.append((k, base))
        return hx <= base[0]

    a = hole_ability(np.array([[1.0, 0.0], [2.0, 0.0]]), np.zeros(2), x, y, reach_fn)
    assert a.tolist() == [[True, True, False], [True, True, True]]
    assert calls == [(0, (1.0, 0.0)), (1, (2.0, 0.0))]


def test_city_ability__needs_every_hole() -> None:
    ha = np.array([[True, True, False], [True, True, True]])
    out = city_ability(ha, (np.array([0, 1]), np.array([1, 2])))
    assert out.tolist() == [[True, False], [True, True]]


def test_market_from_bases__at_nominal_bases_is_the_ch3_market() -> None:
    plan = plan_for(1)
    cell = plan.cell
    nominal = execute_nominal(plan, low_cases(1)[0])
    cities = leftover_cities(plan, nominal.skipped_runs)
    m = market_from_bases(cities.sites, cities.holes, cell.x, cell.y, mob.nominal_bases(plan),
                          np.array([r.reach for r in cell.robots]),
                          np.full(4, nominal.end), cell.beta, cell.separation_threshold)
    assert m.cities is cities.sites
    assert np.array_equal(m.ability, cities.ability(cell))
    moved = mob.nominal_bases(plan) + [[4.0, 0.0], [0, 0], [0, 0], [0, 0]]
    assert not np.array_equal(mob.ability_from_bases(plan, cities, moved), m.ability)


def test_makespan_lower_bound__hand_computed() -> None:
    t = np.array([10.0, 20.0, 30.0, 5.0])
    a = np.array([[1, 0, 1, 1], [0, 1, 1, 0]], dtype=bool)
    # robot 0 alone: 10 + 5 = 15; robot 1 alone: 20; both: 65 / 2 = 32.5; max city 30
    assert makespan_lower_bound(a, t) == 32.5
    assert makespan_lower_bound(np.array([[1, 0]], dtype=bool), np.array([1.0, 2.0])) == np.inf


def _synthetic(seed: int):
    rng = np.random.default_rng(seed)
    n_rob, n_cand, n_c = 3, 3, 5
    rows = rng.random((n_rob, n_cand, n_c)) < 0.7
    w = rng.integers(0, 3, size=(n_rob, n_c)).astype(float)  # ties are frequent

    def traced(a):  # reads depend on the values read (a decision tree)
        total, c = 0.0, 0
        while c < n_c:
            k = c % n_rob
            if a[k, c]:
                total += w[k, c]
                c += 2
            else:
                c += 1
        return total

    slack = rng.random(size=10_000)
    counter = {"i": 0}

    def bound(a):
        return traced(np.asarray(a)) + float(slack[int(np.packbits(a).sum()) % len(slack)])

    return rows, traced, bound, counter


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000))
def test_placement_search__equals_exhaustive_on_random_instances(seed: int) -> None:
    rows, f, bound, _ = _synthetic(seed)
    if not rows.any(axis=1).any(axis=0).all():
        with pytest.raises(ValueError):
            placement_search(rows, f, bound)
        return
    try:
        plain = exhaustive_placement_search(rows, f)
    except ValueError:
        return
    for traced in (True, False):
        fast = placement_search(rows, f, bound, traced=traced)
        assert (fast.combination, fast.value) == (plain.combination, plain.value)
        assert fast.stats.market_runs <= plain.stats.evaluations


def test_ability_memo__returns_fresh_results_and_reuses_paths() -> None:
    rows, f, _, _ = _synthetic(1)
    memo = AbilityMemo(f)
    rng = np.random.default_rng(0)
    mats = [rng.random((3, 5)) < 0.5 for _ in range(200)]
    assert [memo(a) for a in mats] == [f(a) for a in mats]
    assert memo.hits > 0 and memo.runs + memo.hits == 200


def test_ability_memo__falls_back_on_untraced_reads() -> None:
    memo = AbilityMemo(lambda a: float(np.asarray(a[0]).sum()))
    a = np.array([[True, False], [True, True]])
    assert memo(a) == 1.0 and memo(a) == 1.0 and not memo.traced and memo.runs == 2


@pytest.mark.parametrize("case", [0, 1])
def test_placement_case__pruned_search_finds_the_exhaustive_optimum_on_the_wing(case) -> None:
    plan = plan_for(1)
    f = low_cases(2)[case]
    off = candidate_offsets(1, 2.0)  # 3 candidates per robot, 81 combinations
    st_fast, fast = mob.placement_case(plan, f, off)
    st_plain, plain = mob.placement_case(plan, f, off, search=exhaustive_placement_search)
    assert (fast.combination, fast.value) == (plain.combination, plain.value)
    assert fast.stats.market_runs <= plain.stats.evaluations
    sched = mob.schedule_of(st_fast)
    assert sched.efficiency == fast.value
    assert sched.efficiency >= run_two_stage(plan, f).efficiency  # nominal is a candidate


def test_mujoco_reach_map__is_the_ability_and_follows_the_base():
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.reach import mujoco_reach_fn
    from assemblyzoo.envs.wing.scene import cell_reach_map
    from assemblyzoo.planners.scheduling.base_placement import hole_ability

    cell = wing_cell(1)
    fn = mujoco_reach_fn(cell)
    bases = np.array([r.base for r in cell.robots])
    reach = np.array([r.reach for r in cell.robots])
    nominal = hole_ability(bases, reach, cell.x, cell.y, fn)
    assert np.array_equal(nominal, cell_reach_map(cell))
    moved = bases.copy()
    moved[0, 0] += 50 / 12  # five 10 in increments along the rail
    shifted = hole_ability(moved, reach, cell.x, cell.y, fn)
    gained = shifted[0] & ~nominal[0]
    assert gained.any() and cell.x[gained].mean() > cell.x[nominal[0]].mean()
    assert np.array_equal(shifted[1:], nominal[1:])
