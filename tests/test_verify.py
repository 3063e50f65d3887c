"""The 3D collision monitor of seed B Appendix A: ``assemblyzoo verify wing FILE.json``."""

from __future__ import annotations

import json

import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.envs.wing.monitor import check_times, explicit_schedule, monitor_schedule


def synthetic_schedule(plans: dict[str, list[tuple[float, float]]],
                       repair: dict[str, int] | None = None) -> dict:
    """An exported schedule (docs/formats.md#schedule-file): 30 s tasks at the given (x, y) ft,
    optional repairs."""
    cell = wing_cell(1)
    robots = [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
              for r in cell.robots]
    timelines = []
    for name, points in plans.items():
        t, out = 0.0, []
        for i, (x, y) in enumerate(points):
            if (repair or {}).get(name) == i:
                out.append({"kind": "repair", "task": None, "start": t, "end": t + 60.0,
                            "x": None, "y": None, "radius": 0.0})
                t += 60.0
            out.append({"kind": "task", "task": i, "start": t, "end": t + 30.0, "x": x,
                        "y": y, "radius": 0.0})
            t += 30.0
        timelines.append({"name": name, "timeline": out})
    return {"cell": {"robots": robots, "d_ee": 2.0, "alpha": 1.5, "holes": []}, "tasks": [],
            "robots": timelines, "metrics": {}}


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
    sched["robots"][2]["timeline"] += [
        dict(out, start=90.0, end=150.0),
        {"kind": "task", "task": 9, "start": 150.0, "end": 180.0, "x": 6.5, "y": 3.0,
         "radius": 0.0}, dict(out, start=180.0, end=200.0)]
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
    text = json.dumps(synthetic_schedule(SAFE))
    text = text.replace('"x": 4', f'"x": {value}', 1)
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
