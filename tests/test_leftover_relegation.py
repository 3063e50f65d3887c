"""Seed B §3.3-3.3.1: relegated overlap holes and the initial leftover schedule on extended
partitions (planners/scheduling/leftover.py, envs/wing/two_stage.py)."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.envs.wing.two_stage import (
    PlanParams,
    execute_nominal,
    leftover_cities,
    nominal_plan,
)
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.leftover import (
    extended_part_sequences,
    extended_times,
    initial_leftover_schedule,
    offset_conditions,
)
from assemblyzoo.planners.scheduling.market import Market
from assemblyzoo.planners.scheduling.separation import min_separation
from assemblyzoo.planners.scheduling.timeline import sequence_timeline
from tests.conftest import plan_for


def _timelines(m, seqs):
    c = m.cities
    return [sequence_timeline(float(m.t0[k]), c.service_time[s], c.x[s], c.y[s], c.radius[s],
                              np.asarray(s, np.int64)) for k, s in enumerate(seqs)]


def _market(t, x, y, r=None, n_rob=4, threshold=3.0):
    cities = CitySet.of(t, x, y, np.zeros(len(t)) if r is None else r)
    return Market(cities, np.ones((n_rob, len(cities)), bool), np.zeros(n_rob), 20.0, threshold)


def _initial(plan, seed):
    cell = plan.cell
    nominal = execute_nominal(plan, sample_failures("ch4-1", cell.n_robots,
                                                    np.random.default_rng(seed)))
    cities = leftover_cities(plan, nominal.skipped_runs)
    ability = cities.ability(cell)
    m = Market(cities.sites, ability, np.full(cell.n_robots, nominal.end), cell.beta,
               cell.separation_threshold)
    seqs, stats = initial_leftover_schedule(m, ability, cities.owner, plan.leftover_start_x,
                                            cell.separation_threshold, cities.extended)
    return cities, m, seqs, stats


@functools.cache
def _spanwise_plan(coa):
    return nominal_plan(wing_cell(coa), PlanParams(relegation="spanwise-band"))


@pytest.mark.parametrize("relegation", ["middle-spar", "spanwise-band"])
@pytest.mark.parametrize("coa", [1, 2, 3, 4, 5])
def test_initial_leftover_schedule__relegated_start_is_conflict_free(coa, relegation):
    plan = plan_for(coa) if relegation == "middle-spar" else _spanwise_plan(coa)
    assert plan.params.overlap_fraction > 0 and plan.relegated.any()
    fallbacks = 0
    for seed in range(50):
        cities, m, seqs, stats = _initial(plan, seed)
        assert any(plan.relegated[h].all() for h in cities.holes)  # relegated cities present
        assert sorted(c for s in seqs for c in s) == list(range(len(cities)))
        assert all(m.ability[k, c] for k, s in enumerate(seqs) for c in s)
        assert min_separation(_timelines(m, seqs)) >= plan.cell.separation_threshold - 1e-9
        assert stats.unsafe == 0
        fallbacks += stats.fallback
    assert fallbacks < 50  # the §3.3.1 sequencing alone is conflict free in some cases


def test_extended_part_sequences__bottom_sweeps_its_partition_top_starts_at_the_offset():
    x = np.array([1.0, 4.0, 7.0, 2.0, 5.0, 8.0])
    y = np.zeros(6)
    owner = np.array([0, 0, 0, 1, 1, 1])
    seqs = extended_part_sequences(x, y, owner, np.array([5.0]))
    assert seqs == [[0, 1, 2], [4, 5, 3]]  # r_t: extended part x >= 5, then back to x = 2


def test_extended_times_and_conditions__follow_section_3_3_1():
    t = np.array([100.0, 100.0, 100.0, 50.0, 300.0, 10.0])
    x = np.array([0.0, 2.0, 9.0, 3.0, 5.0, 12.0])
    owner = np.array([0, 0, 0, 1, 1, 1])
    times = extended_times(t, x, owner, np.array([5.0]))
    assert times.tolist() == [200.0, 310.0]  # t_b (x < 5), t*_t (x >= 5)
    ok = offset_conditions(t, x, owner, np.array([5.0]), 3.0)
    assert ok[0].tolist() == [True, True, True]  # l_t 5 > 3, l*_t 7 > 3, t_b <= t*_t
    ok = offset_conditions(t, x, owner, np.array([2.0]), 3.0)
    assert ok[0, 0] == False  # noqa: E712 - l_t = 2 ft breaks eq. 3.5
    two = offset_conditions(np.ones(4), np.array([0.0, 5.0, 10.0, 15.0]), np.arange(4),
                            np.array([4.0, 14.0]), 3.0)
    assert two[0, 2] == False  # noqa: E712 - t_b,1 = 1 s is not < t_b,2 = 1 s (condition iv)


def test_initial_leftover_schedule__keeps_a_conflict_free_sequencing_as_written():
    # two pairs far apart: the §3.3.1 sequencing keeps separation and is returned unchanged
    x = [0.0, 4.0, 1.0, 6.0, 30.0, 34.0, 31.0, 36.0]
    y = [0.0, 0.0, 9.0, 9.0, 0.0, 0.0, 9.0, 9.0]
    m = _market([100.0] * 8, x, y)
    owner = np.array([0, 0, 1, 1, 2, 2, 3, 3])
    seqs, stats = initial_leftover_schedule(m, m.ability, owner, np.array([0.0, 6.0, 30.0, 36.0]),
                                            3.0)
    assert stats.fallback == 0 and stats.unsafe == 0
    assert seqs == extended_part_sequences(m.cities.x, m.cities.y, owner,
                                           np.array(stats.offsets))
    assert min_separation(_timelines(m, seqs)) >= 3.0


def test_initial_leftover_schedule__repairs_a_colliding_start():
    # r_b,1 and r_t,1 both start on the same spot: the repair must keep separation
    m = _market([100.0, 100.0, 50.0, 50.0], [5.0, 5.5, 5.2, 20.0], [0.0, 0.5, 0.2, 0.0], n_rob=2)
    owner = np.array([0, 1, 1, 0])
    seqs, stats = initial_leftover_schedule(m, m.ability, owner, np.array([0.0, 0.0]), 3.0)
    assert stats.fallback == 1
    assert min_separation(_timelines(m, seqs)) >= 3.0
    assert sorted(c for s in seqs for c in s) == [0, 1, 2, 3]


def test_nominal_plan__relegates_compact_blocks_of_the_overlap_region_both_pairs_reach():
    plan = _spanwise_plan(1)  # the spanwise band on the pair boundary
    cell, params = plan.cell, plan.params
    ability = cell.ability()
    rel = np.flatnonzero(plan.relegated)
    owner = plan.extended_labels[rel]
    assert ability[owner, rel].all()  # condition (i): the extended part's robot reaches it
    other = np.array([[k for k in range(cell.n_robots) if cell.robots[k].pair !=
                       cell.robots[o].pair] for o in owner])
    assert np.array([ability[other[j], h].any() for j, h in enumerate(rel)]).all()
    assert set(owner.tolist()) == {1, 2}  # r_t,1 forward and r_b,2 back over the one band
    assert np.ptp(cell.x[rel]) <= params.overlap_width
    cities = leftover_cities(plan, ())
    assert len(cities) > 0 and cities.sites.radius.max() < 1.0  # compact relegated cities
    assert all(len(h) <= params.max_city_holes for h in cities.holes)


def test_nominal_plan__without_relegation_has_no_relegated_holes():
    plan = nominal_plan(wing_cell(2), PlanParams(overlap_fraction=0.0))
    assert not plan.relegated.any()
    assert (plan.extended_labels >= 0).all()
    assert len(leftover_cities(plan, ())) == 0


@pytest.mark.parametrize("relegation", ["middle-spar", "spanwise-band"])
def test_leftover_cities__each_city_belongs_to_its_holes_extended_partition(relegation):
    # the middle spar's band is given out per case (tests/test_middle_spar.py): every other
    # city stays with the robot whose partition holds it
    plan = plan_for(3) if relegation == "middle-spar" else _spanwise_plan(3)
    nominal = execute_nominal(plan, sample_failures("ch4-1", 4, np.random.default_rng(3)))
    cities = leftover_cities(plan, nominal.skipped_runs)
    band = np.zeros(len(cities), bool) if cities.extended is None else cities.extended
    assert band.any() == (relegation == "middle-spar")
    for holes, owner in zip(np.array(cities.holes, dtype=object)[~band], cities.owner[~band],
                            strict=True):
        assert (plan.extended_labels[holes] == owner).all()


def test_bench_two_stage__reports_sales_and_cities_and_takes_the_overlap_fraction(capsys):
    args = ["bench", "two-stage", "--cases", "2", "--coas", "1", "--json", "-"]
    assert main([*args, "--overlap-fraction", "0"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    on = json.loads(capsys.readouterr().out)
    assert off["overlap_fraction"] == 0.0 and on["overlap_fraction"] > 0
    for res in (off, on):
        row = res["methods"]["two_stage"]
        assert {"sales_mean", "leftover_cities_mean", "initial_fallback_rate",
                "initial_unsafe_mean"} <= set(row)
        assert "sales_mean" not in res["methods"]["no_optimisation"]
        assert "leftover_cities_mean" in res["per_coa"]["1"]["greedy"]
        assert not math.isnan(row["sales_mean"])
    assert on["methods"]["two_stage"]["leftover_cities_mean"] > \
        off["methods"]["two_stage"]["leftover_cities_mean"]


@pytest.mark.parametrize("kwargs", [{"overlap_fraction": 1.5}, {"overlap_fraction": -0.1},
                                    {"side_gap": -1.0}])
def test_plan_params__rejects_a_share_outside_0_1_or_a_negative_distance(kwargs):
    with pytest.raises(ValueError):
        PlanParams(**kwargs)


def _axial_reference(x, y, owner, start_x):
    """``axial_sequences`` robot by robot: its cities sorted by (x, y), rotated at start_x."""
    out = []
    for r in range(len(start_x)):
        idx = np.flatnonzero(owner == r)
        idx = idx[np.lexsort((y[idx], x[idx]))]
        k = int(np.searchsorted(x[idx], start_x[r] - 1e-9))
        out.append([int(c) for c in np.concatenate((idx[k:], idx[:k]))])
    return out


@pytest.mark.parametrize("seed", range(20))
def test_axial_sequences__one_sort_equals_a_sort_per_robot(seed):
    from assemblyzoo.planners.scheduling.leftover import _top_sequences, axial_sequences

    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 30))
    x = rng.integers(0, 6, n).astype(float)  # ties in x and in (x, y)
    y = rng.integers(0, 3, n).astype(float)
    owner = rng.integers(-1, 5, n)
    start = rng.choice(np.r_[x, -math.inf, 2.5], 4)
    assert axial_sequences(x, y, owner, start) == _axial_reference(x, y, owner, start)
    first = rng.random(n) < 0.3
    alone = np.where(owner == 1, 1, -1)
    for f in (None, first):
        top = _top_sequences(x, y, alone, f)
        for xs in np.r_[x, start]:
            assert top(xs) == extended_part_sequences(x, y, alone, np.array([xs]), f)[1]


@pytest.mark.parametrize("seed", range(4))
def test_cities__pieces_and_ability_equal_a_city_at_a_time(seed):
    """``make_cities``' pieces are each run cut where its member or tool changes, then
    ``np.array_split`` into at most max_city_holes; ``city_ability`` each city's ``all``."""
    from assemblyzoo.envs.wing.cities import _split, city_ability, structural_members

    plan = plan_for(1 + seed % 5)
    cell = plan.cell
    rng = np.random.default_rng(seed)
    member = structural_members(cell)
    runs = [rng.choice(cell.n_holes, int(rng.integers(0, 40)), replace=False)
            for _ in range(12)]
    for max_holes in (1, 3, 16):
        for run, pieces in zip(runs, _split(runs, member, cell.tool, max_holes), strict=True):
            want = [] if len(run) == 0 else [
                b for p in np.split(run, np.flatnonzero((member[run][1:] != member[run][:-1])
                                                        | (cell.tool[run][1:]
                                                           != cell.tool[run][:-1])) + 1)
                for b in np.array_split(p, -(-len(p) // max_holes))]
            assert [q.tolist() for q in pieces] == [q.tolist() for q in want]
    ability = cell.ability()
    holes = tuple(runs) + (np.empty(0, np.int64),)
    assert np.array_equal(city_ability(ability, holes, cell.n_robots),
                          [[ability[k, h].all() for h in holes] for k in range(cell.n_robots)])


@pytest.mark.parametrize("coa", [1, 3])
def test_nominal_plan__holds_the_band_blocks_every_case_cuts_the_same(coa):
    from assemblyzoo.envs.wing.middle_spar import band_blocks

    plan = plan_for(coa)
    want = band_blocks(plan.cell, plan.relegated, plan.params.max_city_holes)
    assert [b.tolist() for b in plan.band_blocks] == [b.tolist() for b in want] and want
    assert _spanwise_plan(coa).band_blocks == ()
