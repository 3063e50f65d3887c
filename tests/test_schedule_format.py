"""The exported wing schedule (format 2, ``envs/wing/export.py``): every robot's intervals cover
[0, makespan], idle robots stand where the file says, and both separation checkers read it so."""

from __future__ import annotations

import copy
import functools
import json
import math
from itertools import pairwise

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.custom_cell import cell_from_dict, cell_to_dict
from assemblyzoo.envs.wing.export import FORMAT, check_schedule_dict, schedule_to_dict
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.envs.wing.schedule import (
    CITY_ID_BASE,
    IDLE,
    TOOL_MODEL_METHODS,
    WingSchedule,
    explicit_timelines,
    run_case,
    run_optimum,
    run_rollout,
    run_spia,
)
from assemblyzoo.envs.wing.spia_case import baseline_schedule, case_from_failures
from assemblyzoo.envs.wing.two_stage import nominal_plan
from assemblyzoo.envs.wing.types import TOOLS
from assemblyzoo.errors import CellSchemaError, ScenarioError
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.metrics import tool_switch_efficiency, two_stage_efficiency
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.timeline import TASK, Timeline
from tests.conftest import exported_schedule, plan_for

RUNS = {
    "two-stage": lambda p, f: run_case(p, f, "two-stage"),
    "no-optimisation": lambda p, f: run_case(p, f, "no-optimisation"),
    "greedy": lambda p, f: run_case(p, f, "greedy"),
    "spia": lambda p, f: run_spia(p, f, 27),
    "rollout": lambda p, f: run_rollout(p, f, 5),
    "optimum": lambda p, f: run_optimum(p, f, time_limit=1.0),
}


def _doc(method: str, coa: int, seed: int, profile: str = "ch4-1") -> tuple:
    plan = plan_for(coa)
    sched = RUNS[method](plan, sample_failures(profile, 4, np.random.default_rng(seed)))
    doc = json.loads(json.dumps(schedule_to_dict(plan, sched), allow_nan=False))
    return plan, sched, doc


@pytest.mark.parametrize("method", list(RUNS))
@pytest.mark.parametrize("coa,seed", [(1, 1), (3, 0)])
def test_export__every_robot_covers_0_to_makespan_and_passes_both_checkers(method, coa, seed):
    plan, sched, doc = _doc(method, coa, seed)
    assert doc["format"] == FORMAT
    for robot in doc["robots"]:
        ivs = robot["timeline"]
        assert ivs[0]["start"] == 0.0 and ivs[-1]["end"] == pytest.approx(sched.makespan)
        assert all(a["end"] == pytest.approx(b["start"], abs=1e-6) for a, b in pairwise(ivs))
        assert all((iv["x"] is None) == (iv["y"] is None) == (iv["radius"] is None)
                   for iv in ivs)
    report = check_schedule_dict(doc)
    assert report["passed"] and report["gaps"] == 0 and report["separation_violations"] == 0
    assert report["problems"] == [] and report["tool_violations"] == 0
    assert separation_violations(explicit_timelines(sched), plan.cell.separation_threshold) == 0
    _assert_model_and_leftover_figures(method, doc)


def _assert_model_and_leftover_figures(method: str, doc: dict) -> None:
    """Format 3: the stages' tool models and the leftover figures every method shares."""
    tools = method in TOOL_MODEL_METHODS
    assert doc["model"] == {"tool_change_time": 420.0, "nominal": {"tool_changes": False},
                            "leftover": {"tool_changes": tools}}
    assert all(isinstance(h["element"], str) and h["element"] for h in doc["cell"]["holes"])
    left = doc["metrics"]["leftover"]
    late = [iv for r in doc["robots"] for iv in r["timeline"] if iv["start"] >= left["start"]]
    changes = sum(iv["kind"] == "tool_change" for iv in late)
    assert left["tasks"] == doc["metrics"]["cities"] == sum(
        t["id"] >= CITY_ID_BASE for t in doc["tasks"])
    assert left["holes"] == sum(len(t["holes"]) for t in doc["tasks"] if t["id"] >= CITY_ID_BASE)
    assert left["makespan"] == pytest.approx(doc["metrics"]["makespan"] - left["start"])
    if tools:  # the stage's own tool changes and makespan
        assert left["tool_changes"] == changes == doc["metrics"]["tool_changes"]
        assert left["makespan_tool_model"] == left["makespan"]
    else:  # the changes it leaves unmodelled, and its sequences re-timed with them
        assert changes == 0 and doc["metrics"]["tool_changes"] == 0
        assert left["makespan_tool_model"] >= left["makespan"] - 1e-6
        if left["tool_changes"]:
            assert left["makespan_tool_model"] > left["makespan"]
    _assert_counts_are_integers(doc["metrics"])


#: metrics that are counts (integers in the file, never 3.0)
COUNTS = {"tool_changes", "cities", "tasks", "holes", "initial_unsafe", "initial_reassigned",
          "initial_fallback", "sales", "placements_checked", "market_capped", "heuristic_id",
          "base_heuristic", "decisions", "completions", "proven_optimal"}


def _assert_counts_are_integers(metrics: dict) -> None:
    for key, value in metrics.items():
        if isinstance(value, dict):
            _assert_counts_are_integers(value)
        elif key in COUNTS:
            assert isinstance(value, int) and not isinstance(value, bool), (key, value)


def test_export__idle_robots_between_stages_are_out_and_standing_there_would_collide():
    """The greedy's COA 3 schedule (seed 1; issue 25's middle-spar plan): robots that finish
    the nominal stage early are out of the way until the leftover stage (seed B Fig. 3.3). Left
    standing at their last hole they would break separation — the reading the format must not
    leave open."""
    plan, sched, doc = _doc("greedy", 3, 1)
    idle = [(r, k) for r in doc["robots"] for k, iv in enumerate(r["timeline"])
            if iv["kind"] == "idle"]
    assert idle and all(r["timeline"][k]["x"] is None for r, k in idle)
    between = [(r, k) for r, k in idle if r["timeline"][k]["start"] < sched.leftover_start
               <= r["timeline"][k]["end"]]
    assert between
    for r, k in between:
        last = next(iv for iv in reversed(r["timeline"][:k]) if iv["kind"] == "task")
        r["timeline"][k].update(x=last["x"], y=last["y"], radius=last["radius"])
    assert check_schedule_dict(doc)["separation_violations"] > 0


def _hand_built(idle_at_hole: bool) -> dict:
    """Robot A drills (10, 5) for 30 s, then idles there (or leaves a gap) to 100 s; robot B
    drills 0.5 ft away from 50 to 80 s, out of the cell before and after."""
    a = [{"kind": "task", "task": 1, "start": 0.0, "end": 30.0, "x": 10.0, "y": 5.0,
          "radius": 0.0}]
    if idle_at_hole:
        a.append({"kind": "idle", "task": None, "start": 30.0, "end": 100.0, "x": 10.0,
                  "y": 5.0, "radius": 0.0})
    out = {"kind": "idle", "task": None, "x": None, "y": None, "radius": None}
    b = [dict(out, start=0.0, end=50.0),
         {"kind": "task", "task": 2, "start": 50.0, "end": 80.0, "x": 10.5, "y": 5.0,
          "radius": 0.0}, dict(out, start=80.0, end=100.0)]
    hole = {"service_time": 30.0, "tool": "3/8"}
    return {"format": FORMAT, "cell": {"d_ee": 2.0, "alpha": 1.5,
                                       "holes": [dict(hole, id=1), dict(hole, id=2)]},
            "model": {"tool_change_time": 420.0, "nominal": {"tool_changes": False},
                      "leftover": {"tool_changes": False}},
            "tasks": [dict(hole, id=1, holes=[1]), dict(hole, id=2, holes=[2])],
            "robots": [{"name": "a", "timeline": a}, {"name": "b", "timeline": b}],
            "metrics": {"makespan": 100.0, "leftover": {"start": 100.0}}}


def _timelines(doc: dict) -> list[Timeline]:
    out = []
    for r in doc["robots"]:
        ivs = r["timeline"]
        nan = [math.nan if iv["x"] is None else iv["x"] for iv in ivs]
        out.append(Timeline(np.array([iv["start"] for iv in ivs]),
                            np.array([iv["end"] for iv in ivs]), np.array(nan),
                            np.array([math.nan if iv["y"] is None else iv["y"] for iv in ivs]),
                            np.array([iv["radius"] or 0.0 for iv in ivs]),
                            np.array([TASK if iv["kind"] == "task" else IDLE for iv in ivs],
                                     np.int8), np.full(len(ivs), -1)))
    return out


def test_checkers__an_idle_robot_at_a_hole_conflicts_with_a_drill_half_a_foot_away():
    doc = _hand_built(idle_at_hole=True)
    report = check_schedule_dict(doc)
    assert report["separation_violations"] == 1 and not report["passed"]
    v = report["violations"][0]
    assert v["robots"] == ["a", "b"] and v["kinds"] == ["idle", "task"]
    assert (v["start"], v["end"], v["separation_ft"]) == (50.0, 80.0, pytest.approx(0.5))
    assert separation_violations(_timelines(doc), 3.0) == 1
    # the old reading: nothing said where A was after 30 s, and a gap counted as absent
    gap = _hand_built(idle_at_hole=False)
    assert separation_violations(_timelines(gap), 3.0) == 0
    # the file's checker reads a gap as the robot staying put, and says it filled one
    report = check_schedule_dict(gap)
    assert report["separation_violations"] == 1 and report["gaps"] == 1


def test_explicit_timelines__a_gap_inside_a_stage_keeps_the_robot_at_its_hole():
    t = Timeline(np.array([10.0, 50.0]), np.array([30.0, 60.0]), np.array([4.0, 5.0]),
                 np.array([1.0, 1.0]), np.zeros(2), np.zeros(2, np.int8), np.array([1, 2]))
    e0 = np.empty(0)
    cities = Cities((), CitySet.of(e0, e0, e0, e0), np.empty(0, np.int64))
    sched = WingSchedule("hand", (t,), cities, np.zeros(1), 100.0, 1.0, 80.0)
    (e,) = explicit_timelines(sched)
    assert e.start.tolist() == [0.0, 10.0, 30.0, 50.0, 60.0]
    assert e.end.tolist() == [10.0, 30.0, 50.0, 60.0, 80.0]
    assert e.kind.tolist() == [IDLE, TASK, IDLE, TASK, IDLE]
    assert np.isnan(e.x[0]) and e.x[2] == 4.0 and np.isnan(e.x[4])


@pytest.mark.parametrize("path,value,field", [
    (("robots", 0, "timeline", 0, "x"), math.nan, "robots[0].timeline[0].x"),
    (("robots", 1, "timeline", 1, "y"), math.inf, "robots[1].timeline[1].y"),
    (("robots", 1, "timeline", 2, "end"), math.nan, "robots[1].timeline[2].end"),
    (("robots", 0, "timeline", 0, "start"), "0", "robots[0].timeline[0].start"),
    (("robots", 1, "timeline", 1, "y"), None, "robots[1].timeline[1].y"),
    (("robots", 1, "timeline", 1, "start"), 20.0, "robots[1].timeline[1].start"),
    (("robots", 0, "timeline", 0, "kind"), "drill", "robots[0].timeline[0].kind"),
    (("cell", "alpha"), -1.0, "cell.alpha"),
])
def test_check_schedule_dict__bad_value_is_a_one_line_error_naming_the_field(path, value, field):
    doc = copy.deepcopy(_hand_built(idle_at_hole=True))
    target = doc
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = value
    with pytest.raises(CellSchemaError) as e:
        check_schedule_dict(doc)
    assert e.value.field == field and "\n" not in str(e.value)


@pytest.mark.parametrize("field,value", [("x", math.inf), ("y", math.nan), ("start", math.nan),
                                         ("end", math.inf), ("radius", math.nan)])
def test_separation__rejects_non_finite_times_and_coordinates(field, value):
    good = _timelines(_hand_built(idle_at_hole=True))
    arrays = {f: getattr(good[1], f).copy() for f in Timeline.__slots__}
    arrays[field][1] = value
    with pytest.raises(ScenarioError, match=f"timeline 1, interval 1: {field} is"):
        separation_violations([good[0], Timeline(**arrays)], 3.0)


def test_metrics__an_empty_leftover_stage_has_no_eq_5_3_efficiency():
    assert math.isnan(tool_switch_efficiency([], 420.0, 0, [0.0] * 4, [0] * 4))
    assert math.isnan(two_stage_efficiency(0.0, [0.0] * 4, [0.0] * 4))


@pytest.fixture(scope="module")
def no_leftover_cell(tmp_path_factory) -> str:
    """A sparse mock wing without the holes the nominal plan would relegate: with ch4-1 seed 0
    no failure comes before the robots finish, so the leftover stage is empty."""
    doc = cell_to_dict(wing_cell(4))
    doc["holes"] = doc["holes"][::5]
    cell = cell_from_dict(copy.deepcopy(doc))
    relegated = set(cell.hole_id[nominal_plan(cell).relegated].tolist())
    doc["holes"] = [h for h in doc["holes"] if h["id"] not in relegated]
    assert not nominal_plan(cell_from_dict(copy.deepcopy(doc))).relegated.any()
    path = tmp_path_factory.mktemp("cell") / "no_leftover.json"
    path.write_text(json.dumps(doc))
    return str(path)


@pytest.mark.parametrize("method", ["spia", "rollout", "two-stage"])
def test_cli_schedule__a_case_without_leftovers_writes_null_eq_5_3(tmp_path, no_leftover_cell,
                                                                   method):
    base = ("--base", "5") if method == "rollout" else ()  # not the default SBS's 20 s
    doc = exported_schedule(tmp_path / "s.json", "--method", method, "--cell-file",
                            no_leftover_cell, "--seed", "0", *base)
    assert doc["metrics"]["cities"] == 0 and doc["metrics"]["efficiency"] > 0.9
    assert doc["metrics"].get("efficiency_eq_5_3", None) is None


def test_cli_schedule__writes_format_2_for_the_greedy(tmp_path):
    doc = exported_schedule(tmp_path / "g.json", "--method", "greedy", "--coa", "4")
    assert doc["meta"]["method"] == "greedy"
    assert main(["verify", "wing", str(tmp_path / "g.json"), "--quiet", "--max-frames",
                 "20"]) == 0


# -- issue 26: every check of check_schedule_dict, the tool model, comparable figures -----

@functools.cache
def _text(method: str, coa: int = 1, seed: int = 1) -> str:
    return json.dumps(_doc(method, coa, seed)[2])


def _fresh(method: str = "two-stage") -> dict:
    """A fresh copy of an exported schedule (COA 1, seed 1) to break."""
    return json.loads(_text(method))


def _task_intervals(doc: dict) -> list[dict]:
    return [iv for r in doc["robots"] for iv in r["timeline"] if iv["kind"] == "task"]


def test_check__a_hole_never_drilled_fails_naming_it():
    doc = _fresh()
    iv = _task_intervals(doc)[5]
    hole = next(t for t in doc["tasks"] if t["id"] == iv["task"])["holes"][0]
    iv.update(kind="wait", task=None)
    report = check_schedule_dict(doc)
    assert report["holes_missing"] == [hole] and not report["passed"]
    assert report["problems"][0].startswith(f"hole {hole} is never drilled")


def test_check__a_hole_drilled_twice_fails_naming_it():
    doc = _fresh()
    a, b = _task_intervals(doc)[3:5]
    tasks = {t["id"]: t for t in doc["tasks"]}
    left = tasks[b["task"]]["holes"]
    b["task"] = a["task"]  # b's hole left undrilled, a's drilled twice
    report = check_schedule_dict(doc)
    assert report["holes_repeated"] == tasks[a["task"]]["holes"] and not report["passed"]
    assert report["holes_missing"] == left
    assert any(f"hole {tasks[a['task']]['holes'][0]} is drilled 2 times" in p
               for p in report["problems"])


def test_check__a_task_not_in_tasks_fails_naming_it():
    doc = _fresh()
    _task_intervals(doc)[7]["task"] = 999_999
    report = check_schedule_dict(doc)
    assert report["unknown_tasks"] == [999_999] and not report["passed"]
    assert any("task 999999 is not in tasks" in p for p in report["problems"])


def test_check__a_hole_the_cell_does_not_have_fails():
    doc = _fresh()
    doc["cell"]["holes"] = doc["cell"]["holes"][1:]
    report = check_schedule_dict(doc)
    assert report["holes_unknown"] == [doc["tasks"][0]["holes"][0]] and not report["passed"]


def test_check__a_task_shorter_than_its_service_time_fails():
    doc = _fresh()
    iv = _task_intervals(doc)[2]
    iv["end"] = iv["start"] + 1.0  # the rest of it is now a gap: the robot stays put
    report = check_schedule_dict(doc)
    assert report["service_time_violations"] == 1 and report["gaps"] == 1
    first = report["service_time_first"][0]
    assert (first["task"], first["lasts"]) == (iv["task"], 1.0)
    assert "less than its service_time" in report["problems"][0]
    doc = _fresh()  # a task whose service_time is edited below its holes'
    doc["tasks"][0]["service_time"] = 1.0
    assert "less than its holes'" in check_schedule_dict(doc)["problems"][0]


@pytest.mark.parametrize("where,tool,says", [
    ("task", "1 in", "tool '1 in' is not one of"),
    ("hole", "1/2", "tool '1/2' is not one of"),
    ("task", "other", "needs tool"),
])
def test_check__a_tool_outside_the_four_or_unlike_its_holes_fails(where, tool, says):
    doc = _fresh()
    target = doc["tasks"][0] if where == "task" else doc["cell"]["holes"][0]
    target["tool"] = next(t for t in TOOLS if t != target["tool"]) if tool == "other" else tool
    report = check_schedule_dict(doc)
    assert report["tool_violations"] >= 1 and says in report["problems"][0]


def test_check__a_tool_modelled_stage_drills_only_with_the_tool_held():
    doc = _fresh("spia")
    assert check_schedule_dict(doc)["passed"]
    changes = [iv for r in doc["robots"] for iv in r["timeline"] if iv["kind"] == "tool_change"]
    assert changes
    short = json.loads(json.dumps(doc))
    iv = next(iv for r in short["robots"] for iv in r["timeline"] if iv["kind"] == "tool_change")
    iv["end"] = iv["start"] + 60.0  # then an idle gap to the next interval
    assert "less than model.tool_change_time" in check_schedule_dict(short)["problems"][0]
    changes[0].update(kind="wait")  # the robot never changed its tool
    report = check_schedule_dict(doc)
    assert report["tool_violations"] == 1 and "but the robot holds" in report["problems"][0]
    doc["model"]["leftover"]["tool_changes"] = False  # a model without tools: no holding
    assert check_schedule_dict(doc)["passed"]


def test_check__the_two_stage_switches_tools_for_free_and_the_file_says_so():
    """Issue 26 item 3: the two-stage's leftover stage has no tool model (seed B Ch. 3)."""
    doc = _fresh()
    assert doc["model"]["leftover"] == {"tool_changes": False}
    assert doc["metrics"]["leftover"]["tool_changes"] > 0  # changes it needs but does not model
    assert check_schedule_dict(doc)["passed"]  # and no holding check where none is modelled


def test_leftover_figures__the_two_stage_on_the_tool_model_is_table_5_4s_baseline():
    """COA 3, seed 1 (issue 26): the proven optimum's makespan (14739 s) is longer than the
    two-stage's (14431 s) only because the two-stage switches tools for free; on the tool
    model its leftover stage is Table 5.4's baseline, and the optimum's is shorter."""
    plan = plan_for(3)
    failures = sample_failures("ch4-1", 4, np.random.default_rng(1))
    two = schedule_to_dict(plan, run_case(plan, failures, "two-stage"))["metrics"]
    opt = schedule_to_dict(plan, run_optimum(plan, failures, time_limit=5.0))["metrics"]
    case = case_from_failures(plan, failures)[0]
    baseline = baseline_schedule(case, plan)
    assert two["leftover"]["makespan_tool_model"] == pytest.approx(baseline.makespan.max())
    assert two["leftover"]["tool_changes"] == int(baseline.tool_changes.sum())
    assert two["leftover"]["start"] == opt["leftover"]["start"]
    assert two["makespan"] < opt["makespan"]
    assert opt["leftover"]["makespan_tool_model"] < two["leftover"]["makespan_tool_model"]
    assert opt["leftover"]["makespan"] == pytest.approx(opt["leftover_makespan"])


@pytest.mark.parametrize("mutate,field", [
    (lambda d: d.update(format="assemblyzoo.wing_schedule/9"), "format"),
    (lambda d: d.pop("model"), "model"),
    (lambda d: d["model"]["leftover"].update(tool_changes="yes"), "model.leftover.tool_changes"),
    (lambda d: d["metrics"].pop("leftover"), "metrics.leftover"),
    (lambda d: d["tasks"][1].update(id=d["tasks"][0]["id"]), "tasks[1].id"),
    (lambda d: d["tasks"][0].pop("service_time"), "tasks[0].service_time"),
    (lambda d: d["cell"]["holes"][0].update(tool=3), "cell.holes[0].tool"),
])
def test_check__a_malformed_field_of_format_3_is_named(mutate, field):
    doc = _fresh()
    mutate(doc)
    with pytest.raises(CellSchemaError) as e:
        check_schedule_dict(doc)
    assert e.value.field == field


def test_check__reads_a_version_2_file():
    doc = _fresh()
    doc["format"] = "assemblyzoo.wing_schedule/2"
    del doc["model"], doc["metrics"]["leftover"]
    for h in doc["cell"]["holes"]:
        del h["element"]
    report = check_schedule_dict(doc)
    assert report["passed"] and report["tool_model"] is None
