"""``assemblyzoo plan`` writes a plan that a reader can rebuild and check
(docs/formats.md#plan-file)."""

import json

from assemblyzoo.cli import main
from assemblyzoo.envs.chair.plan_export import PLAN_FORMAT, verify_operation


def test_plan_cli__writes_a_verifiable_deterministic_plan(tmp_path, monkeypatch):
    monkeypatch.setenv("ASSEMBLYZOO_CACHE", str(tmp_path / "cache"))
    outs = []
    for k in range(2):
        out = tmp_path / f"plan{k}.json"
        assert main(["plan", "stairs-1", "--seed", "4", "--out", str(out), "--quiet",
                     "--json", str(tmp_path / f"summary{k}.json")]) == 0
        outs.append(json.loads(out.read_text()))
    a, b = outs
    assert a["format"] == PLAN_FORMAT and a["scene"]["task"] == "stairs-1"
    assert [v["qpos"] for op in a["operations"] for v in op["variables"]] == \
        [v["qpos"] for op in b["operations"] for v in op["variables"]]
    assert a["regrasps"] == sum(not t["kept"] for t in a["transfers"]) == \
        a["planner"]["regrasps"]
    assert len(a["transfers"]) == 3
    summary = json.loads((tmp_path / "summary1.json").read_text())
    assert summary["precompute_from_cache"] is True  # second run loads the tables
    for op in a["operations"]:
        assert verify_operation(op) == []
        robots = [v["robot"] for v in op["variables"]]
        assert len(set(robots)) == len(robots)
