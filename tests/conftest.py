"""Shared fixtures: the mock wing's nominal plans are built once per session."""

from __future__ import annotations

import functools

import pytest

from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.envs.wing.two_stage import NominalPlan, nominal_plan


@functools.cache
def plan_for(coa: int) -> NominalPlan:
    return nominal_plan(wing_cell(coa))


@pytest.fixture(params=[1, 2, 3, 4, 5], ids=lambda c: f"coa{c}")
def coa_plan(request: pytest.FixtureRequest) -> NominalPlan:
    return plan_for(request.param)


def exported_schedule(out, *args: str) -> dict:
    """``assemblyzoo schedule wing ARGS --out OUT``, checked from the JSON alone: strict JSON,
    each robot's intervals back to back over [0, makespan] (format 2), every hole drilled
    exactly once and separation kept (``export.check_schedule_dict``); the document."""
    import json
    import math
    from itertools import pairwise

    from assemblyzoo.cli import main
    from assemblyzoo.envs.wing.export import FORMAT, check_schedule_dict

    assert main(["schedule", "wing", *args, "--out", str(out)]) == 0
    doc = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in {out}"))
    assert doc["format"] == FORMAT
    makespan = doc["metrics"]["makespan"]
    for robot in doc["robots"]:
        ivs = robot["timeline"]
        assert ivs[0]["start"] == 0.0 and math.isclose(ivs[-1]["end"], makespan, abs_tol=1e-6)
        assert all(math.isclose(a["end"], b["start"], abs_tol=1e-6) for a, b in pairwise(ivs))
    report = check_schedule_dict(doc)
    assert report["holes_missing"] == [] and report["holes_repeated"] == []
    assert report["separation_violations"] == 0 and report["gaps"] == 0 and report["passed"]
    return doc


def without_progress(err: str) -> str:
    """``err`` without the signs of life of ``assemblyzoo.progress`` (lines starting with its
    prefix): what is left is a command's own messages (errors, hints, warnings)."""
    from assemblyzoo.progress import PREFIX

    return "".join(line for line in err.splitlines(keepends=True) if not line.startswith(PREFIX))
