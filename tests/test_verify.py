"""The 3D collision monitor of seed B Appendix A: ``assemblyzoo verify wing FILE.json``."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.custom_cell import cell_from_dict, cell_to_dict
from assemblyzoo.envs.wing.export import schedule_to_dict
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.envs.wing.monitor import check_times, explicit_schedule, monitor_schedule
from assemblyzoo.envs.wing.scene import build_wing_scene
from assemblyzoo.envs.wing.schedule import run_case, run_rollout
from assemblyzoo.envs.wing.spia_case import plan_for
from assemblyzoo.envs.wing.two_stage import PlanParams, nominal_plan
from assemblyzoo.envs.wing.viewer import scene_for_schedule
from assemblyzoo.errors import CellSchemaError, ScenarioError


def synthetic_schedule(plans: dict[str, list[tuple[float, float]]],
                       repair: dict[str, int] | None = None) -> dict:
    """An exported schedule (docs/formats.md#schedule-file, a version-2 file of the mock wing
    of COA 1): 30 s tasks at the given (x, y) ft, each drilling one hole of its own, optional
    repairs."""
    cell = wing_cell(1)
    robots = [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
              for r in cell.robots]
    timelines, tasks = [], []
    for name, points in plans.items():
        t, out = 0.0, []
        for i, (x, y) in enumerate(points):
            if (repair or {}).get(name) == i:
                out.append({"kind": "repair", "task": None, "start": t, "end": t + 60.0,
                            "x": None, "y": None, "radius": 0.0})
                t += 60.0
            tasks.append(_task(len(tasks) + 1, x, y))
            out.append({"kind": "task", "task": len(tasks), "start": t, "end": t + 30.0,
                        "x": x, "y": y, "radius": 0.0})
            t += 30.0
        timelines.append({"name": name, "timeline": out})
    return {"format": "assemblyzoo.wing_schedule/2", "meta": {"coa": 1},
            "cell": {"name": "wing-coa1", "robots": robots, "d_ee": 2.0, "alpha": 1.5,
                     "holes": [{k: t[k] for k in ("id", "x", "y", "service_time", "tool")}
                               for t in tasks]},
            "tasks": tasks, "robots": timelines, "metrics": {}}


def _task(task_id: int, x: float, y: float) -> dict:
    """A 30 s task drilling hole ``task_id`` at (x, y) ft."""
    return {"id": task_id, "x": x, "y": y, "radius": 0.0, "service_time": 30.0, "tool": "3/8",
            "holes": [task_id]}


def _add_task(sched: dict, x: float, y: float) -> int:
    """A new task of ``sched`` drilling a new hole at (x, y) ft; its id."""
    task = _task(len(sched["tasks"]) + 1, x, y)
    sched["tasks"].append(task)
    sched["cell"]["holes"].append({k: task[k] for k in ("id", "x", "y", "service_time",
                                                        "tool")})
    return task["id"]


SAFE = {"r_b1": [(2, 1), (4, 2), (6, 3)], "r_t1": [(6, 9), (8, 8), (10, 7)],
        "r_b2": [(16, 1), (18, 2), (20, 3)], "r_t2": [(22, 7), (24, 6), (26, 5)]}


def test_monitor__a_separated_schedule_has_no_contact():
    result = monitor_schedule(synthetic_schedule(SAFE, repair={"r_b2": 1}))
    assert result["contacts"] == []
    assert result["unreachable"] == []
    explicit, _ = explicit_schedule(synthetic_schedule(SAFE, {"r_b2": 1}))
    assert result["frames_checked"] == len(check_times(explicit, 2000))
    assert result["min_distance_m"] > 0.0
    assert result["min_separation_2d_ft"] >= result["alpha_d_ee_ft"]
    assert result["passed"] and result["separation_violations"] == 0
    assert result["gaps"] == 3  # the robots without the repair finish 60 s early


def test_monitor__two_arms_on_one_hole_collide_in_3d_and_break_the_2d_rule():
    plans = dict(SAFE, r_b1=[(7.0, 5.2)] * 3, r_t1=[(7.0, 5.2)] * 3)
    result = monitor_schedule(synthetic_schedule(plans))
    pairs = {frozenset((c["robot1"], c["robot2"])) for c in result["contacts"]}
    assert pairs == {frozenset(("r_b1", "r_t1"))}
    assert result["min_distance_m"] < 0.0
    assert result["min_distance_pair"] == "r_b1-r_t1"
    assert result["min_separation_2d_ft"] == 0.0
    assert not result["passed"] and result["separation_violations"] == 3


def test_check_times__subsamples_to_the_frame_budget():
    times = check_times(synthetic_schedule(SAFE), 4)
    assert len(times) == 4 and list(times) == sorted(times)


def test_cli_verify__writes_the_json_keys_and_exit_status(tmp_path):
    safe, clash = tmp_path / "safe.json", tmp_path / "clash.json"
    safe.write_text(json.dumps(synthetic_schedule(SAFE)))
    clash.write_text(json.dumps(synthetic_schedule(
        dict(SAFE, r_b1=[(7.0, 5.2)], r_t1=[(7.0, 5.2)]))))
    out = tmp_path / "r.json"
    assert main(["verify", "wing", str(safe), "--json", str(out), "--quiet"]) == 0
    result = json.loads(out.read_text())
    assert {"contacts", "min_distance_m", "frames_checked"} <= set(result)
    assert main(["verify", "wing", str(clash), "--json", str(out), "--quiet"]) == 1
    assert json.loads(out.read_text())["contacts"]


def _run(tmp_path, capsys, schedule) -> tuple[int, dict, str]:
    path, out = tmp_path / "s.json", tmp_path / "r.json"
    path.write_text(json.dumps(schedule))
    rc = main(["verify", "wing", str(path), "--json", str(out), "--quiet"])
    err = capsys.readouterr().err
    return rc, (json.loads(out.read_text()) if out.exists() else {}), err


def test_cli_verify__two_robots_at_one_point_fail_even_without_a_3d_contact(tmp_path, capsys):
    """Issue 15 item 5: 0.0 ft against a 3.0 ft rule exited 0 when the point is out of both
    arms' reach (they park, so nothing touches in 3D)."""
    far = [(14.0, 30.0)] * 3
    rc, result, err = _run(tmp_path, capsys, synthetic_schedule(dict(SAFE, r_b1=far, r_b2=far)))
    assert rc == 1 and result["passed"] is False and result["contacts"] == []
    assert result["separation_violations"] == 3 and result["min_separation_2d_ft"] == 0.0
    v = result["violations"][0]
    assert v["robots"] == ["r_b1", "r_b2"] and v["separation_ft"] == 0.0
    assert err.startswith("error: ") and "3 separation violations" in err
    assert len(err.strip().splitlines()) == 1


def test_cli_verify__an_idle_robot_standing_at_its_hole_counts(tmp_path, capsys):
    sched = synthetic_schedule(SAFE)
    t_b1 = sched["robots"][0]["timeline"]
    t_b1.append({"kind": "idle", "task": None, "start": 90.0, "end": 200.0, "x": 6.0,
                 "y": 3.0, "radius": 0.0})
    out = {"kind": "idle", "task": None, "x": None, "y": None, "radius": None}
    sched["robots"][1]["timeline"] += [  # r_t1: the point is in its reach
        dict(out, start=90.0, end=150.0),
        {"kind": "task", "task": _add_task(sched, 6.5, 3.0), "start": 150.0, "end": 180.0,
         "x": 6.5, "y": 3.0, "radius": 0.0}, dict(out, start=180.0, end=200.0)]
    rc, result, _ = _run(tmp_path, capsys, sched)
    assert rc == 1 and result["separation_violations"] == 1
    assert result["violations"][0]["kinds"] == ["idle", "task"]
    t_b1[-1].update(x=None, y=None, radius=None)  # out of the cell instead: no conflict
    rc, result, _ = _run(tmp_path, capsys, sched)
    assert rc == 0 and result["passed"]


@pytest.mark.parametrize("value,field", [("NaN", "robots[0].timeline[1].x"),
                                         ("Infinity", "robots[0].timeline[1].x")])
def test_cli_verify__a_non_finite_coordinate_is_a_one_line_usage_error(tmp_path, capsys, value,
                                                                        field):
    sched = synthetic_schedule(SAFE)
    sched["robots"][0]["timeline"][1]["x"] = float(value)
    text = json.dumps(sched)  # NaN / Infinity, as a careless writer would
    path = tmp_path / "nan.json"
    path.write_text(text)
    assert main(["verify", "wing", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("error: ") and field in err[0] and "finite" in err[0]
    assert err[1].startswith("hint: ") and len(err) == 2


def test_cli_verify__a_missing_file_is_a_usage_error(tmp_path, capsys):
    assert main(["verify", "wing", str(tmp_path / "nope.json"), "--quiet"]) == 2
    assert "cannot read the schedule" in capsys.readouterr().err


@pytest.mark.parametrize("content,field", [
    ("[]", "JSON object"),
    ('{"cell": {}}', "robots"),
    ('{"cell": {"robots": []}, "robots": [{"name": "r_b1"}]}', "timeline"),
    ('{"cell": {"robots": []}, "robots": [{"name": "r_b1", "timeline": [{"start": "0"}]}]}',
     "start"),
    ("not json", "cannot read"),
])
def test_cli_verify__names_the_field_of_a_malformed_schedule(tmp_path, capsys, content, field):
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["verify", "wing", str(path), "--json", "-"]) == 2
    assert field in capsys.readouterr().err


def test_cli_verify__unknown_robot_is_an_error(tmp_path, capsys):
    sched = synthetic_schedule(SAFE)
    sched["robots"][0]["name"] = "r_x9"
    path = tmp_path / "s.json"
    path.write_text(json.dumps(sched))
    assert main(["verify", "wing", str(path), "--quiet"]) == 2
    assert "r_b1" in capsys.readouterr().err


# -- issue 26: every check before the 3D replay, reach, the schedule's own cell -------------

@functools.cache
def _exported(method: str, coa: int = 1, seed: int = 0, relegation: str | None = None) -> str:
    """An exported schedule's JSON text (format 3; rollout with base heuristic 5), on the
    mock wing's default plan or on that of ``relegation`` (``two_stage.PlanParams``)."""
    plan = plan_for(coa) if relegation is None else \
        nominal_plan(wing_cell(coa), PlanParams(relegation=relegation))
    failures = sample_failures("ch4-1", 4, np.random.default_rng(seed))
    sched = run_rollout(plan, failures, 5) if method == "rollout" else run_case(plan, failures,
                                                                                method)
    return json.dumps(schedule_to_dict(plan, sched, {"coa": coa}), allow_nan=False)


def _tasks_of(doc: dict) -> list[dict]:
    return [iv for r in doc["robots"] for iv in r["timeline"] if iv["kind"] == "task"]


def _never_drilled(doc: dict) -> str:
    iv = _tasks_of(doc)[5]
    iv.update(kind="wait", task=None)
    return "is never drilled"


def _drilled_twice(doc: dict) -> str:
    a, b = _tasks_of(doc)[3:5]
    b["task"] = a["task"]
    return "is drilled 2 times"


def _unknown_task(doc: dict) -> str:
    _tasks_of(doc)[7]["task"] = 424242
    return "task 424242 is not in tasks"


@pytest.mark.parametrize("mutate", [_never_drilled, _drilled_twice, _unknown_task])
def test_cli_verify__a_broken_schedule_fails_naming_the_problem(tmp_path, capsys, mutate):
    """Issue 26 item 1: these passed, while check_schedule_dict flagged them."""
    doc = json.loads(_exported("two-stage"))
    says = mutate(doc)
    path, out = tmp_path / "s.json", tmp_path / "r.json"
    path.write_text(json.dumps(doc))
    rc = main(["verify", "wing", str(path), "--json", str(out), "--quiet", "--max-frames", "50"])
    err = capsys.readouterr().err
    result = json.loads(out.read_text())
    assert rc == 1 and not result["passed"] and any(says in p for p in result["problems"])
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert says in err or result["problems"][0] in err


def test_cli_verify__an_exported_schedule_passes_every_check(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(_exported("two-stage"))
    assert main(["verify", "wing", str(path), "--quiet", "--json", str(tmp_path / "r.json")]) == 0
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["problems"] == [] and result["unreachable_count"] == 0
    assert result["holes_missing"] == result["holes_repeated"] == result["unknown_tasks"] == []


def test_cli_verify__a_target_beyond_the_arms_reach_fails_unless_allowed(tmp_path, capsys):
    """Issue 26 item 1: the rollout schedule (COA 1, seed 0) of the spanwise-band plan (the
    default before issue 25) gives r_t2 a front-spar city 12.50 ft from its base: inside the
    planners' 12.7 ft reach disc, outside the arm's 3D reach (12.45 ft,
    docs/scenes.md#reach-map). It passed with 2 unreachable frames."""
    path, out = tmp_path / "r.json", tmp_path / "v.json"
    path.write_text(_exported("rollout", relegation="spanwise-band"))
    assert main(["verify", "wing", str(path), "--quiet", "--json", str(out)]) == 1
    err = capsys.readouterr().err
    assert "1 interval puts an end effector where its arm cannot reach" in err
    result = json.loads(out.read_text())
    (far,) = result["unreachable_intervals"]
    assert far["robot"] == "r_t2" and 12.45 < far["distance_ft"] < 12.7
    assert main(["verify", "wing", str(path), "--quiet", "--json", str(out),
                 "--allow-unreachable"]) == 0
    result = json.loads(out.read_text())
    assert result["passed"] and result["unreachable_count"] == 1 and result["allow_unreachable"]


def _model_bytes(model) -> bytes:
    from assemblyzoo.envs.rendering import mujoco

    buf = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return buf.tobytes()


def test_scene_for_schedule__the_mock_wing_of_the_files_coa_byte_for_byte():
    """Issue 26 item 2: a COA 3 schedule was replayed in COA 1's wing. The file's own cell is
    the mock wing's exact model, from format 3 and from a version-2 file's meta.coa alike."""
    doc = json.loads(_exported("two-stage", coa=3, seed=1))
    reference = _model_bytes(build_wing_scene(3).model)
    assert _model_bytes(scene_for_schedule(doc).model) == reference
    doc["format"] = "assemblyzoo.wing_schedule/2"
    for h in doc["cell"]["holes"]:
        del h["element"]
    assert _model_bytes(scene_for_schedule(doc).model) == reference
    doc["meta"]["coa"] = None  # a version-2 file of a custom cell: nothing to build
    with pytest.raises(CellSchemaError, match="meta.coa"):
        scene_for_schedule(doc)


def _custom_cell(tmp_path, name: str) -> str:
    """A custom cell from the COA 4 mock wing (rib04 missing): ``sparse`` keeps every fifth
    hole, ``moved`` shifts holes and bases by (3, 1) ft (off every mock wing element)."""
    doc = cell_to_dict(wing_cell(4))
    doc["name"] = name
    if name == "sparse":
        doc["holes"] = doc["holes"][::5]
    else:
        for item, key in [(h, "xy") for h in doc["holes"]] + [(r, "base") for r in doc["robots"]]:
            if key == "xy":
                item["x"], item["y"] = item["x"] + 3.0, item["y"] + 1.0
            else:
                item["base"] = [item["base"][0] + 3.0, item["base"][1] + 1.0]
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(doc))
    return str(path)


MOCK_FIXTURE = {f"rib{k:02d}" for k in range(1, 16)} | {
    f"{s}_b{k:02d}" for s in ("front", "middle", "rear") for k in range(1, 15)}


@pytest.mark.parametrize("name", ["sparse", "moved"])
def test_cli_verify__a_custom_cell_is_checked_in_its_own_fixture(tmp_path, capsys, name):
    """Issue 26 item 2: a custom cell was put into the mock wing's COA 1 scene (~2000 contacts
    with rib04, tframe_beam, ...). Now its own elements are the webs."""
    out = tmp_path / "s.json"
    assert main(["schedule", "wing", "--cell-file", _custom_cell(tmp_path, name), "--seed", "1",
                 "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    scene = scene_for_schedule(doc)
    geoms = {scene.model.geom(g).name for g in range(scene.model.ngeom)}
    webs = {g for g in geoms if g in MOCK_FIXTURE or g.startswith("web_")}
    if name == "sparse":  # its holes lie on mock wing elements: those elements, rib04 not
        assert webs and webs <= MOCK_FIXTURE and "rib04" not in webs
    else:
        assert webs == {f"web_{e}" for e in {h["element"] for h in doc["cell"]["holes"]}}
    report = tmp_path / "v.json"
    assert main(["verify", "wing", str(out), "--quiet", "--json", str(report)]) == 0
    result = json.loads(report.read_text())
    assert result["passed"] and result["contacts"] == []


def test_cli_verify__a_version_2_file_of_a_custom_cell_is_refused_naming_what_is_missing(
        tmp_path, capsys):
    doc = json.loads(_exported("two-stage"))
    doc.update(format="assemblyzoo.wing_schedule/2", meta={"coa": None})
    doc["cell"]["name"] = "my-wing"
    for h in doc["cell"]["holes"]:
        del h["element"]
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", "wing", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("error: ") and "cell.holes[0].element" in err[0]


def test_element_web_ends__of_a_mock_rib_and_spar_bay_are_the_mock_webs():
    from assemblyzoo.envs.wing import geometry as wg
    from assemblyzoo.envs.wing.scene import element_web_ends

    cell = wing_cell(1)
    for name, ends in [("rib03", ((wg.rib_x(3), 0.0), (wg.rib_x(3), wg.chord_at_rib(3)))),
                       ("rear_b05", ((wg.rib_x(5), float(wg.chord(wg.rib_x(5)))),
                                     (wg.rib_x(6), float(wg.chord(wg.rib_x(6))))))]:
        k = cell.element_names.index(name)
        a, b = element_web_ends(np.column_stack([cell.x, cell.y])[cell.element == k])
        got = sorted([tuple(a), tuple(b)])
        assert np.allclose(got, sorted(ends), atol=1e-9)


def test_nominal_plan__a_pair_that_reaches_no_hole_is_named():
    """Issue 26 item 4: this was "zero-size array to reduction operation minimum"."""
    doc = cell_to_dict(wing_cell(1))
    doc["holes"] = [h for h in doc["holes"] if h["x"] <= 8.0]
    for r in doc["robots"]:
        if r["pair"] == 1:
            r["base"] = [200.0, r["base"][1]]
    with pytest.raises(ScenarioError, match=r"robot pair 1 \(r_b2, r_t2\).*reach no hole"):
        nominal_plan(cell_from_dict(doc))
