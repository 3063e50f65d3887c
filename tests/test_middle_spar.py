"""Seed B §3.3.1 / Fig. 3.8: the middle spar as the re-balancing region (envs/wing/middle_spar.py),
§6.2.1's cities and COA 2's missing rib (issue 25)."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.wing.cities import structural_members
from assemblyzoo.envs.wing.export import check_schedule_dict, schedule_to_dict
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import COA_MISSING, RIB_SPACING, rib_x, wing_cell
from assemblyzoo.envs.wing.middle_spar import balanced_owners, equal_time_owners, pair_boundaries
from assemblyzoo.envs.wing.schedule import METHODS, run_case
from assemblyzoo.envs.wing.two_stage import (
    PlanParams,
    execute_nominal,
    leftover_cities,
    nominal_plan,
)
from tests.conftest import plan_for


def _middle(cell) -> np.ndarray:
    return np.array([cell.element_names[e].startswith("middle") for e in cell.element])


@pytest.mark.parametrize("coa", [1, 2, 3, 4, 5])
def test_nominal_plan__relegates_the_middle_spar_and_keeps_partitions_equal(coa):
    plan = plan_for(coa)
    cell = plan.cell
    assert plan.params.relegation == "middle-spar"
    assert np.array_equal(plan.relegated, _middle(cell))  # all of it: both robots reach it
    t = [cell.service_time[s].sum() for s in plan.offset.sequences]
    assert max(t) - min(t) <= cell.service_time.max()  # Assumption 1, to within a hole
    nominal = np.concatenate(plan.offset.sequences)
    assert not plan.relegated[nominal].any()
    assert sorted(nominal.tolist() + np.flatnonzero(plan.relegated).tolist()) == \
        list(range(cell.n_holes))


@pytest.mark.parametrize("coa", [1, 2, 3, 4, 5])
def test_schedules__pass_the_checker_and_drill_every_hole_once(coa):
    plan = plan_for(coa)
    rng = np.random.default_rng(100 + coa)
    for _ in range(6):
        failures = sample_failures("ch4-1", plan.cell.n_robots, rng)
        for method in METHODS:
            sched = run_case(plan, failures, method)
            report = check_schedule_dict(schedule_to_dict(plan, sched))
            assert report["passed"], (method, report["problems"])
            assert report["holes_missing"] == [] and report["holes_repeated"] == []


@pytest.mark.parametrize("coa", [1, 2, 3, 4, 5])
def test_leftover_cities__band_is_cut_along_the_spar_with_equal_extended_parts(coa):
    plan = plan_for(coa)
    cell = plan.cell
    cuts = pair_boundaries(cell, plan.extended_labels)
    for seed in range(8):
        nominal = execute_nominal(plan, sample_failures("ch4-1", 4, np.random.default_rng(seed)))
        c = leftover_cities(plan, nominal.skipped_runs)
        assert c.extended is not None
        relegated = np.array([plan.relegated[h].all() for h in c.holes])
        assert np.all(c.extended[relegated])  # every middle-spar city is an extended part
        assert not np.any(relegated & ~np.array([plan.relegated[h].any() for h in c.holes]))
        able = c.ability(cell)
        assert all(able[k, j] for j, k in enumerate(c.owner))
        for i in range(cell.n_pairs):  # condition (iii): t_b,i = t*_t,i within one city
            mine = c.extended & (c.owner // 2 == i)
            t, x = c.sites.service_time, c.sites.x
            t_b = t[mine & (c.owner == 2 * i)].sum()
            t_t = t[mine & (c.owner == 2 * i + 1)].sum()
            assert abs(t_b - t_t) <= t[mine].max()
            xb, xt = x[mine & (c.owner == 2 * i)], x[mine & (c.owner == 2 * i + 1)]
            assert xb.max() <= xt.min() + 1e-9  # the l_t,i part, then the l*_t,i part
        bays = [h for h, r in zip(c.holes, relegated, strict=True) if r]
        assert all(len(np.unique(cell.element[h])) == 1 and len(h) <= 16 for h in bays)
        assert len(cuts) == cell.n_pairs - 1


def test_band_owners__equal_time_halves_each_pair_and_balanced_minimises_the_largest_load():
    t = np.array([10.0, 10.0, 10.0, 10.0, 20.0, 20.0])
    pair = np.array([0, 0, 0, 0, 1, 1])
    assert equal_time_owners(pair, t, 2).tolist() == [0, 0, 1, 1, 2, 3]
    base = np.array([0.0, 30.0, 0.0, 0.0])
    got = balanced_owners(base, t, np.ones((4, 6), bool))
    load = base.copy()
    np.add.at(load, got, t)
    assert got.tolist() == sorted(got.tolist()) and load.max() == pytest.approx(30.0)
    assert balanced_owners(base, t, np.zeros((4, 6), bool)) is None


def test_cities__a_skipped_run_is_split_per_rib_or_spar_not_per_bay():
    cell = wing_cell(1)
    member = structural_members(cell)
    names = cell.element_names
    front = [names.index(f"front_b{k:02d}") for k in (3, 4)]
    assert member[cell.element == front[0]][0] == member[cell.element == front[1]][0]
    assert member[cell.element == names.index("rib03")][0] != \
        member[cell.element == names.index("rib04")][0]


def test_coa2__misses_one_rib_inside_a_pair_region_as_footnote_3():
    assert len(COA_MISSING[2]) == 1 and COA_MISSING[2][0].startswith("rib")
    k = int(COA_MISSING[2][0][3:])
    full, coa2 = wing_cell(1), wing_cell(2)
    names = full.element_names
    gone = names.index(COA_MISSING[2][0])
    assert not np.any(coa2.element == gone) and np.any(full.element == gone)
    assert coa2.n_holes == full.n_holes - int(np.sum(full.element == gone))
    boundary = pair_boundaries(full, plan_for(1).extended_labels)
    assert np.all(np.abs(boundary - rib_x(k)) > RIB_SPACING)  # not on the pair boundary


def test_plan_params__spanwise_band_keeps_the_old_reading_and_fraction():
    old = PlanParams(relegation="spanwise-band")
    assert old.overlap_fraction == 0.25 and PlanParams().overlap_fraction == 1.0
    plan = nominal_plan(wing_cell(1), old)
    assert plan.relegated.any() and not np.all(_middle(plan.cell)[plan.relegated])
    assert not nominal_plan(wing_cell(1), PlanParams(overlap_fraction=0.0)).relegated.any()
    with pytest.raises(ValueError):
        PlanParams(relegation="ribs")
    with pytest.raises(ValueError):
        PlanParams(band_split="even")


def test_bench_two_stage__counts_the_leftover_stage_and_runs_the_alternatives(capsys):
    import json

    from assemblyzoo.cli import main
    from assemblyzoo.training.experiments.two_stage_bench import ALTERNATIVES

    assert main(["bench", "two-stage", "--cases", "2", "--coas", "1", "--json", "-"]) == 0
    res = json.loads(capsys.readouterr().out)
    row = res["methods"]["two_stage"]
    assert (res["relegation"], res["margin_test"], res["clearance"]) == \
        ("middle-spar", "buyer", "alpha-d-ee")
    assert row["leftover_holes_mean"] >= 266 and row["leftover_cities_mean"] >= 28
    assert row["holes_per_city_mean"] == pytest.approx(
        row["leftover_holes_mean"] / row["leftover_cities_mean"])
    assert res["table_3_2_distance"] > 0
    assert main(["bench", "two-stage", "--cases", "1", "--coas", "1", "--alternatives",
                 "--json", "-"]) == 0
    alt = json.loads(capsys.readouterr().out)
    combos = {(r["margin_test"], r["clearance"], r["relegation"]) for r in alt["rows"]}
    assert len(combos) == 8 == int(np.prod([len(v) for v in ALTERNATIVES.values()]))
    assert all(r["methods"]["two_stage"]["separation_violations"] == 0 for r in alt["rows"])
