"""Ch. 5 start tools and relegation (issue 25 item 3, seed B §5.3.1, §5.5.1): each rule gives
every robot the rule's current tool, the same seed gives the same case in any process, every
rule sees the same failures and tasks, and the old rule (``last-hole``, relegation on) still
gives the old cases byte for byte."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import numpy as np
import pytest

from assemblyzoo.envs.wing import spia_case
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.spia_case import (
    START_TOOL_RULES,
    baseline_schedule,
    case_from_failures,
    ch5_plan_params,
    generate_case,
    last_hole_tools,
    plan_for,
)
from assemblyzoo.envs.wing.two_stage import PlanParams, execute_nominal
from assemblyzoo.envs.wing.types import TOOLS


def digest(case: spia_case.LeftoverCase) -> str:
    """A digest of every array and number of a case (its problem, cities and failures)."""
    h = hashlib.sha256()
    p = case.problem
    c = p.cities
    for a in (c.service_time, c.x, c.y, c.radius, c.tool, p.ability, p.current_tool,
              np.array([p.t0, p.threshold, p.tool_change_time]), *case.cities.holes,
              case.cities.owner, case.failure_durations, case.failure_x,
              np.array([case.nominal_end])):
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


#: (profile, seed, tool layout) -> digest of the case the code before issue 25 generated
#: (current tool = last nominal hole's, Ch. 3's relegation 0.25), recorded on that code
OLD_CASES = {("ch5-1", 0, "work"): "74d5552348af8fa5", ("ch5-2", 7, "work"): "0c9ad9c2279fb57d",
             ("ch5-1", 3, "bands"): "1b92074040f5731d",
             ("ch5-2", 11, "element"): "5e2c74f3f3a8c9cf"}


@pytest.mark.parametrize(("profile", "seed", "layout"), list(OLD_CASES))
def test_old_rule__last_hole_with_relegation_gives_the_old_cases_byte_for_byte(
        profile, seed, layout):
    case = generate_case(profile, seed, tool_layout=layout, start_tool="last-hole",
                         relegation="on")
    assert digest(case) == OLD_CASES[(profile, seed, layout)]


def _rng_after_failures(profile: str, seed: int) -> np.random.Generator:
    rng = np.random.default_rng(seed)
    sample_failures(profile, 4, rng)
    return rng


@pytest.mark.parametrize("seed", [0, 5])
def test_start_tools__every_robot_holds_the_rules_tool(seed):
    profile = "ch5-2"
    cases = {rule: generate_case(profile, seed, start_tool=rule) for rule in START_TOOL_RULES}
    plan = plan_for(1, "work", ch5_plan_params())
    failures = sample_failures(profile, 4, np.random.default_rng(seed))
    nominal = execute_nominal(plan, failures)
    assert cases["last-hole"].problem.current_tool.tolist() == \
        last_hole_tools(plan.cell, nominal).tolist()
    assert cases["first-tool"].problem.current_tool.tolist() == [0, 0, 0, 0]
    shared = cases["shared-draw"].problem.current_tool
    assert len(set(shared.tolist())) == 1
    assert shared[0] == _rng_after_failures(profile, seed).integers(len(TOOLS))
    drawn = cases["draw"].problem.current_tool
    assert drawn.tolist() == _rng_after_failures(profile, seed).integers(
        len(TOOLS), size=4).tolist()
    for rule, case in cases.items():
        assert case.start_tool == rule
        assert case.problem.current_tool.dtype == np.int64
        assert ((case.problem.current_tool >= 0) & (case.problem.current_tool < 4)).all()


def test_start_tools__every_rule_sees_the_same_failures_and_tasks():
    ref = generate_case("ch5-1", 3, start_tool="last-hole")
    for rule in START_TOOL_RULES:
        case = generate_case("ch5-1", 3, start_tool=rule)
        assert np.array_equal(case.problem.cities.x, ref.problem.cities.x)
        assert np.array_equal(case.problem.cities.tool, ref.problem.cities.tool)
        assert np.array_equal(case.failure_durations, ref.failure_durations)
        assert baseline_schedule(case).efficiency == baseline_schedule(ref).efficiency


def test_start_tools__the_drawn_tools_vary_over_seeds():
    drawn = {tuple(generate_case("ch5-1", s, start_tool="draw").problem.current_tool)
             for s in range(8)}
    assert len(drawn) > 1


def test_generate_case__same_seed_same_case_in_two_generations_and_another_process():
    here = {rule: digest(generate_case("ch5-1", 12, start_tool=rule))
            for rule in START_TOOL_RULES}
    assert here == {rule: digest(generate_case("ch5-1", 12, start_tool=rule))
                    for rule in START_TOOL_RULES}
    code = ("from tests.test_spia_start_tools import digest\n"
            "from assemblyzoo.envs.wing.spia_case import START_TOOL_RULES, generate_case\n"
            "print({r: digest(generate_case('ch5-1', 12, start_tool=r)) "
            "for r in START_TOOL_RULES})\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300)
    assert out.stdout.strip().splitlines()[-1] == str(here)


def test_start_tools__unknown_rule_and_a_draw_without_generator_are_refused():
    with pytest.raises(ValueError, match="start tool rule"):
        generate_case("ch5-1", 0, start_tool="nearest")
    plan = plan_for(1, "work", ch5_plan_params())
    failures = sample_failures("ch5-1", 4, np.random.default_rng(0))
    with pytest.raises(ValueError, match="Generator"):
        case_from_failures(plan, failures, start_tool="draw")


def test_relegation__ch5_setting_is_pinned_and_the_baseline_uses_the_cases_plan():
    assert ch5_plan_params("on").overlap_fraction == 0.25
    assert ch5_plan_params("off").overlap_fraction == 0.0
    with pytest.raises(ValueError, match="relegation"):
        ch5_plan_params("some")
    off = generate_case("ch5-1", 4, relegation="off")
    on = generate_case("ch5-1", 4, relegation="on")
    assert off.plan_params == ch5_plan_params("off") and on.plan_params == ch5_plan_params("on")
    assert not plan_for(1, "work", off.plan_params).relegated.any()
    assert len(on.problem.cities) > len(off.problem.cities)  # the relegated blocks are tasks too
    for case in (on, off):
        ref = baseline_schedule(case, plan_for(1, "work", case.plan_params))
        assert baseline_schedule(case).efficiency == ref.efficiency


def test_plan_for__default_params_share_one_cache_entry():
    assert plan_for(1) is plan_for(1, "work", PlanParams())


def test_defaults__spelled_alike_in_the_parser_and_the_bench():
    from assemblyzoo.cli.benches import spia as cli
    from assemblyzoo.training.experiments import spia_bench

    assert cli.START_TOOL_RULES == START_TOOL_RULES
    assert cli.RELEGATIONS == tuple(spia_case.RELEGATION)
    for mod in (cli, spia_bench):
        assert mod.DEFAULT_START_TOOL == spia_case.DEFAULT_START_TOOL
        assert mod.DEFAULT_RELEGATION == spia_case.DEFAULT_RELEGATION


def test_bench_rows__the_dataset_rows_on_the_defaults():
    from assemblyzoo.training.datasets import spia_dataset
    from assemblyzoo.training.experiments.spia_bench import CaseOptions, bench_chunk

    args = ("ch5-2", 4, 0, 2)
    ours = bench_chunk(args, CaseOptions())
    assert ours.equals(spia_dataset._chunk(args))
    other = bench_chunk(args, CaseOptions(start_tool="last-hole", relegation="on"))
    assert not other.equals(ours)


@pytest.mark.parametrize("seed", [0, 5])
def test_schedule_wing_ch5_methods__schedule_the_generate_case_case(seed: int) -> None:
    """``schedule wing --method spia`` draws its failures and start tools from one Generator
    as ``generate_case`` does: its leftover tasks, their holes and every current tool are the
    case's (issue 25: one case model in schedule files and in the Ch. 5 benches)."""
    from assemblyzoo.envs.wing.schedule import run_spia
    from assemblyzoo.envs.wing.spia_case import DEFAULT_START_TOOL

    case = generate_case("ch5-2", seed)
    plan = plan_for(1, "work", ch5_plan_params())
    rng = np.random.default_rng(seed)
    failures = sample_failures("ch5-2", 4, rng)
    sched = run_spia(plan, failures, 27, DEFAULT_START_TOOL, rng)
    assert len(sched.cities) == len(case.cities)
    for a, b in zip(sched.cities.holes, case.cities.holes, strict=True):
        np.testing.assert_array_equal(a, b)
    again, _ = case_from_failures(plan, failures, "ch5-2", seed, DEFAULT_START_TOOL,
                                  _after(seed))
    np.testing.assert_array_equal(again.problem.current_tool, case.problem.current_tool)
    assert sched.stats["efficiency_eq_5_3"] == pytest.approx(
        spia_case.efficiency_eq_5_3(case, *_spia_figures(case, 27)))


def _after(seed: int) -> np.random.Generator:
    """The case's Generator after its failures, as ``generate_case`` hands it on."""
    rng = np.random.default_rng(seed)
    sample_failures("ch5-2", 4, rng)
    return rng


def _spia_figures(case: spia_case.LeftoverCase, heuristic: int) -> tuple:
    from assemblyzoo.planners.scheduling.spia import spia

    r = spia(case.problem, heuristic)
    return r.makespan, r.tool_changes


def test_large_case__draws_its_start_tools_on_the_ch5_plan() -> None:
    """A generated wing's case follows the mock wing's Ch. 5 case model (issue 25): the
    ``draw`` rule from the case's Generator, on ``ch5_plan_params``."""
    from assemblyzoo.envs.wing.large_cell import large_case

    a, b = large_case(3, 0.5, "ch5-1", 4), large_case(3, 0.5, "ch5-1", 4)
    assert a.start_tool == "draw" and a.plan_params == ch5_plan_params()
    np.testing.assert_array_equal(a.problem.current_tool, b.problem.current_tool)
    lh = large_case(3, 0.5, "ch5-1", 4, start_tool="last-hole")
    assert len(lh.cities) == len(a.cities)  # the same failures and tasks, other tools
    assert set(np.unique(a.problem.current_tool)) <= set(range(len(TOOLS)))
