import itertools

import numpy as np
import pytest

from assemblyzoo.envs.wing.failures import (
    CH4_PROFILES,
    CH5_PROFILES,
    MIN_DRAW,
    PROFILE_SETS,
    sample_failures,
)
from assemblyzoo.envs.wing.geometry import COA_MISSING, RIB_HOLES, wing_cell
from assemblyzoo.planners.scheduling.metrics import (
    ideal_tool_changes,
    tool_switch_efficiency,
    two_stage_efficiency,
)


def test_full_wing__has_2153_holes_and_57640_s_of_work():
    cell = wing_cell(1)
    assert cell.n_holes == 2153 == sum(RIB_HOLES) + 3 * 266
    assert cell.total_service_time == pytest.approx(57640.0)
    assert len(np.unique(cell.hole_id)) == cell.n_holes


def test_coas__remove_progressively_more_components():
    sizes = [wing_cell(c).n_holes for c in sorted(COA_MISSING)]
    assert sizes == sorted(sizes, reverse=True) and len(set(sizes)) == len(sizes)
    for c in range(2, 6):
        assert set(wing_cell(c).hole_id) < set(wing_cell(1).hole_id)
    for c in range(4, 6):  # COA 3..5 nest; COA 2 misses its own rib (seed B footnote 3)
        assert set(wing_cell(c).hole_id) < set(wing_cell(c - 1).hole_id)


def test_coa2__misses_one_rib_inside_a_pairs_region():
    """Seed B footnote 3: COA 2's missing rib hurt the greedy, so it lies inside a pair's
    region (docs/wing-cell.md#conditions-of-assembly), not on a pair boundary."""
    from assemblyzoo.envs.wing.geometry import rib_x

    assert COA_MISSING[2] == ("rib05",)
    bases = sorted({float(r.base[0]) for r in wing_cell(1).robots})  # one x per pair
    boundaries = [(a + b) / 2 for a, b in itertools.pairwise(bases)]  # between two pairs
    assert boundaries and all(abs(rib_x(5) - b) >= 4.0 for b in boundaries)
    assert any(abs(rib_x(7) - b) < 4.0 for b in boundaries)  # the old choice sat on one


def test_robots__reach_every_hole_and_three_tool_types_each():
    for coa in COA_MISSING:
        cell = wing_cell(coa)
        ability = cell.ability()
        assert ability.any(axis=0).all()
        for k in range(cell.n_robots):
            assert len(set(cell.tool[ability[k]])) >= 3
    # the middle spar is reachable from both sides (seed B Fig. 3.8)
    cell = wing_cell(1)
    middle = np.array([cell.element_names[e].startswith("middle") for e in cell.element])
    ability = cell.ability()
    sides = np.array([r.side for r in cell.robots])
    assert (ability[sides == "bottom"][:, middle].any(0) & ability[sides == "top"][:, middle]
            .any(0)).all()


@pytest.mark.parametrize("profile_set", PROFILE_SETS)
def test_failure_sampler__matches_its_table(profile_set):
    rng = np.random.default_rng(7)
    inst = [sample_failures(profile_set, 4, rng) for _ in range(1500)]
    first = np.array([f for i in inst for f in i.first])
    repairs = np.concatenate([r for i in inst for r in i.repairs])
    profiles = np.array([p for i in inst for p in i.profiles])
    assert first.min() >= MIN_DRAW and repairs.min() >= MIN_DRAW
    if profile_set.startswith("ch4"):
        k = int(profile_set[-1])
        table = CH4_PROFILES[:k]
        assert set(profiles) == set(range(1, k + 1))
        expected = np.mean([p.first[0] for p in table])
        expected_repair = np.mean([p.repair[0] for p in table])
    else:
        table = (CH5_PROFILES[int(profile_set[-1]) - 1],)
        expected, expected_repair = table[0].first[0], table[0].repair[0]
    assert first.mean() == pytest.approx(expected, rel=0.03)
    assert repairs.mean() == pytest.approx(expected_repair, rel=0.03)
    if len(table) == 1:
        assert first.std() == pytest.approx(table[0].first[1], rel=0.08)


def test_failure_sampler__same_seed_same_instance_other_seed_other():
    a = sample_failures("ch4-3", 4, np.random.default_rng(1))
    b = sample_failures("ch4-3", 4, np.random.default_rng(1))
    c = sample_failures("ch4-3", 4, np.random.default_rng(2))
    assert a.first == b.first and all(np.array_equal(x, y) for x, y in
                                  zip(a.repairs, b.repairs, strict=True))
    assert a.first != c.first


def test_failure_sampler__unknown_profile_is_named():
    with pytest.raises(ValueError, match="ch9-9"):
        sample_failures("ch9-9", 4, np.random.default_rng(0))


def test_efficiency_eq_3_4__by_hand():
    # 4 robots, 400 s of work, 40 s of repairs; last robot finishes at 120 s
    assert two_stage_efficiency(400.0, [10, 10, 10, 10], [110, 110, 110, 120]) == \
        pytest.approx(440 / (4 * 120))
    assert two_stage_efficiency(400.0, [0, 0, 0, 0], [100] * 4) == pytest.approx(1.0)


def test_efficiency_eq_5_3__by_hand():
    assert ideal_tool_changes([0, 1, 2, 3], 2) == 2  # two robots start with two tools
    assert ideal_tool_changes([0, 1, 2, 3], 4) == 0 and ideal_tool_changes([1, 1], 4) == 0
    eff = tool_switch_efficiency([100, 100, 100, 100], 420.0, 2, [100, 100, 100, 100],
                                 [1, 1, 0, 0])
    assert eff == pytest.approx((400 + 840) / (4 * 520))


@pytest.mark.parametrize("layout", ["element", "bands", "work"])
def test_tool_layouts__one_tool_per_city_and_all_four_tools(layout):
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.spia_case import generate_case

    cell = wing_cell(1, layout)
    assert sorted(np.unique(cell.tool).tolist()) == [0, 1, 2, 3]
    for seed in range(8):
        case = generate_case("ch5-2", seed, tool_layout=layout)
        assert case.tool_layout == layout
        tool_of_hole = dict(zip(cell.hole_id.tolist(), cell.tool.tolist(), strict=True))
        for holes, tool in zip(case.cities.holes, case.problem.cities.tool, strict=True):
            assert {tool_of_hole[int(cell.hole_id[h])] for h in holes} == {int(tool)}


def test_tool_layouts__bands_of_equal_width_and_of_equal_work():
    from assemblyzoo.envs.wing.geometry import wing_cell

    bands = wing_cell(1, "bands")
    for k, (lo, hi) in enumerate([(0, 7), (7, 14), (14, 21), (21, 28.01)]):
        inside = (bands.x >= lo) & (bands.x < hi)
        assert np.all(bands.tool[inside] == k)
    work = wing_cell(1, "work")
    per_band = np.array([work.service_time[work.tool == k].sum() for k in range(4)])
    # whole ribs move between bands, so a band is off a quarter by at most one rib's work
    assert np.all(np.abs(per_band - per_band.sum() / 4) <= 109 * 30.0)
    assert np.all(np.diff([work.x[work.tool == k].mean() for k in range(4)]) > 0)  # root to tip
    with pytest.raises(ValueError, match="tool layout"):
        wing_cell(1, "checkerboard")
