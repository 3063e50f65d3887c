"""SPIA and the baseline on generated tool-typed leftover cases; features; datasets."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.wing.features import FEATURES, characteristic_variables
from assemblyzoo.envs.wing.spia_case import (
    LeftoverCase,
    baseline_schedule,
    efficiency_eq_5_3,
    generate_case,
)
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import SpiaProblem, spia
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE
from assemblyzoo.training.datasets import spia_dataset


def _check(case, timelines, tool_changes, jumps=None):
    """Every hole once, separation, and the tool changes: the first leftover tool is free
    (docs/wing-cell.md#tools), so a change is counted between consecutive tasks of different
    tools."""
    p = case.problem
    assert separation_violations(timelines, p.threshold) == 0
    done = sorted(int(t) for tl in timelines for t in tl.task[tl.kind == TASK])
    assert done == list(range(len(p.cities)))
    holes = sorted(int(h) for t in done for h in case.cities.holes[t])
    assert len(holes) == len(set(holes)) == sum(len(h) for h in case.cities.holes)
    for j, tl in enumerate(timelines):
        tools = [int(p.cities.tool[t]) for k, t in zip(tl.kind, tl.task, strict=True) if k == TASK]
        switches = sum(a != b for a, b in zip(tools, tools[1:], strict=False))
        assert int(np.sum(tl.kind == TOOL_CHANGE)) == tool_changes[j]
        assert tool_changes[j] >= switches  # every change of tool between tasks is counted
        if jumps is not None:
            assert tool_changes[j] <= jumps[j]  # every tool change is a layer jump
            kinds = tl.kind
            assert len(kinds) == 0 or kinds[-1] == TASK  # nothing after the last task
        else:
            assert tool_changes[j] == switches


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(profile=st.sampled_from(["ch5-1", "ch5-2"]), seed=st.integers(0, 2**31 - 1),
       heuristic=st.integers(0, 31))
def test_spia__drills_every_leftover_hole_once_keeps_separation_counts_tool_changes(
        profile, seed, heuristic):
    case = generate_case(profile, seed)
    r = spia(case.problem, heuristic)
    assert r.complete
    _check(case, r.timelines, r.tool_changes, r.jumps)
    assert 0 < efficiency_eq_5_3(case, r.makespan, r.tool_changes) <= 1 + 1e-9


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_baseline__drills_every_leftover_hole_once_and_keeps_separation(seed):
    case = generate_case("ch5-1", seed)
    b = baseline_schedule(case)
    _check(case, b.timelines, b.tool_changes)
    assert 0 < b.efficiency <= 1 + 1e-9


def test_generate_case__same_seed_same_case():
    a, b = generate_case("ch5-2", 9), generate_case("ch5-2", 9)
    assert np.array_equal(a.problem.cities.x, b.problem.cities.x)
    assert np.array_equal(a.failure_durations, b.failure_durations)
    assert not np.array_equal(generate_case("ch5-2", 10).problem.cities.x, a.problem.cities.x) or \
        len(a.problem.cities.x) == 0


def test_features__by_hand():
    p = SpiaProblem(CitySet.of([100.0, 50.0, 30.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0],
                               np.zeros(3), [0, 0, 1]),
                    ability=np.array([[1, 1, 0], [0, 1, 1]], dtype=bool),
                    current_tool=np.array([0, 1]), t0=1000.0, threshold=3.0)
    case = LeftoverCase(p, None, np.array([400.0, 600.0]), np.array([2.0, 6.0]), 3600.0,
                        "ch5-1", 0, 1)
    c = dict(zip(FEATURES, characteristic_variables(case), strict=True))
    assert c["c1_total_failure_duration"] == 1000.0
    assert c["c2_mean_failure_x"] == 4.0
    assert c["c3_tool_duration_spread"] == pytest.approx(np.std([150.0, 30.0]))
    assert c["c4_tool_overlap_spread"] == pytest.approx(np.std([1.5, 1.0]))
    assert c["c5_mean_failure_overlap"] == pytest.approx(4 / 3)
    assert c["c6_mean_task_distance"] == pytest.approx((3 + 4 + 5) / 3)
    assert c["c7_failure_density"] == pytest.approx(2 / 2)  # 2 failures in 2 robot-hours


def test_dataset__resumes_after_an_interruption_with_every_case_once(tmp_path, monkeypatch):
    monkeypatch.setattr(spia_dataset, "CHUNK", 2)
    out = tmp_path / "d.parquet"
    full = spia_dataset.generate("ch5-1", 5, 3)
    calls = {"n": 0}
    real = spia_dataset._chunk

    def flaky(args):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt("simulated interruption")
        return real(args)

    monkeypatch.setattr(spia_dataset, "_chunk", flaky)
    with pytest.raises(KeyboardInterrupt):
        spia_dataset.generate("ch5-1", 5, 3, out)
    assert not out.exists() and len(list((tmp_path / "d.parquet.parts").glob("*.parquet"))) == 1
    resumed = spia_dataset.generate("ch5-1", 5, 3, out, resume=True)
    assert calls["n"] == 4  # two more chunks, the finished one is not recomputed
    pd.testing.assert_frame_equal(resumed, full)
    pd.testing.assert_frame_equal(pd.read_parquet(out), full)
    assert resumed["case"].tolist() == [0, 1, 2, 3, 4]
    assert resumed["separation_violations"].sum() == 0
    assert list(resumed.columns) == spia_dataset.columns()


def test_spia_schedule_export__tool_changes_as_intervals_and_checker_passes(tmp_path):
    from tests.conftest import exported_schedule

    doc = exported_schedule(tmp_path / "spia.json", "--method", "spia", "--heuristic", "27",
                            "--profile", "ch5-2", "--seed", "3")
    changes = sum(iv["kind"] == "tool_change" for r in doc["robots"] for iv in r["timeline"])
    assert changes == doc["metrics"]["tool_changes"] and doc["meta"]["heuristic"] == 27
    case = generate_case("ch5-2", 3)
    r = spia(case.problem, 27)
    assert doc["metrics"]["efficiency_eq_5_3"] == pytest.approx(
        efficiency_eq_5_3(case, r.makespan, r.tool_changes))
