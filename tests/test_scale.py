"""Generated wings and the scale bench (issue 9)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.large_cell import (
    LargeCellSpec,
    baseline_on_plan,
    large_ch5_plan,
    large_wing_cell,
)
from assemblyzoo.training.scale import SizeTask, fit_exponents, growth_exponent, time_size


@pytest.mark.parametrize("pairs, density", [(1, 1.0), (2, 1.0), (8, 2.4)])
def test_large_wing_cell__sizes_and_every_hole_in_reach(pairs: int, density: float) -> None:
    cell = large_wing_cell(pairs, density)
    assert cell.n_robots == 2 * pairs
    assert [r.pair for r in cell.robots] == [i for i in range(pairs) for _ in (0, 1)]
    assert cell.ability().any(axis=0).all()
    assert len(np.unique(cell.hole_id)) == cell.n_holes
    assert cell.x.max() == pytest.approx(14.0 * pairs)
    if (pairs, density) == (8, 2.4):
        assert cell.n_holes >= 20_000  # the largest size: 16 robots, 20 000 holes


def test_large_wing_cell__is_deterministic_and_two_pairs_match_the_mock_wing_size() -> None:
    a, b = large_wing_cell(2, 1.0), large_wing_cell(2, 1.0)
    for f in ("x", "y", "service_time", "tool", "element"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert abs(a.n_holes - 2153) < 20
    assert a.total_service_time == pytest.approx(26.5 * a.n_holes)


@pytest.mark.parametrize("text, want", [("pairs=4", LargeCellSpec(4, 1.0)),
                                        ("pairs=8,density=2.5", LargeCellSpec(8, 2.5))])
def test_large_cell_spec__parses(text: str, want: LargeCellSpec) -> None:
    assert LargeCellSpec.parse(text) == want


@pytest.mark.parametrize("text, field", [("robots=4", "robots"), ("density=2", "pairs=P"),
                                         ("pairs=0", "pairs must"), ("pairs=x", "pairs=x")])
def test_large_cell_spec__names_what_is_wrong(text: str, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        LargeCellSpec.parse(text)


def test_baseline_on_plan__equals_the_mock_wing_baseline() -> None:
    from assemblyzoo.envs.wing.spia_case import baseline_schedule, generate_case, plan_for

    case = generate_case("ch5-1", 3)  # on the Ch. 5 cases' own plan (issue 25)
    a = baseline_schedule(case)
    b = baseline_on_plan(plan_for(1, case.tool_layout, case.plan_params), case)
    assert a.efficiency == b.efficiency
    np.testing.assert_array_equal(a.tool_changes, b.tool_changes)


def test_large_plan__schedules_a_generated_case_safely() -> None:
    from assemblyzoo.envs.wing.large_cell import large_case
    from assemblyzoo.planners.scheduling.separation import separation_violations

    plan = large_ch5_plan(3, 0.5)
    case = large_case(3, 0.5, "ch5-1", 7)
    base = baseline_on_plan(plan, case)
    assert 0 < base.efficiency <= 1
    assert separation_violations(base.timelines, case.problem.threshold) == 0


def test_growth_exponent__recovers_a_power_law() -> None:
    n = np.array([100.0, 1000.0, 10000.0])
    assert growth_exponent(n, 3.0 * n ** 1.5) == pytest.approx(1.5)
    assert growth_exponent([5.0, 5.0], [1.0, 2.0]) is None


def test_time_size__is_seeded_and_keeps_separation() -> None:
    a = time_size(SizeTask(1, 0.5, "ch5-1", 4, 2))
    b = time_size(SizeTask(1, 0.5, "ch5-1", 4, 2))
    assert a["separation_violations"] == 0
    assert a["robots"] == 2 and a["holes"] == large_wing_cell(1, 0.5).n_holes
    assert (a["two_stage_efficiency"], a["leftover_tasks"]) == (b["two_stage_efficiency"],
                                                                 b["leftover_tasks"])
    g = fit_exponents([a, {**a, "pairs": 2, "robots": 4, "holes": 2 * a["holes"]}],
                      base_pairs=1, base_density=0.5)
    assert g["spia_ms_vs_robots"] == pytest.approx(0.0)


def test_bench_scale_cli__json_keys(tmp_path, capsys) -> None:
    out = tmp_path / "scale.json"
    assert main(["bench", "scale", "--sizes", "1:0.5,2:0.5", "--repeats", "1", "--json",
                 str(out), "--quiet"]) == 0
    r = json.loads(out.read_text())
    assert r["benchmark"] == "scale"
    assert [(s["pairs"], s["density"]) for s in r["sizes"]] == [(1, 0.5), (2, 0.5)]
    assert set(r["growth_exponent"]) >= {"two_stage_ms_vs_holes", "spia_ms_vs_robots",
                                         "spia_ms_vs_leftover_tasks"}
    assert main(["bench", "scale", "--sizes", "two", "--quiet"]) == 2  # PAIRS:DENSITY
