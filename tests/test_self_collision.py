"""Self-collision (issue 17): a youBot's non-adjacent links against each other."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.chair import scene as cs
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import SamplingParams, parked_qpos, sample_variable_values
from assemblyzoo.envs.chair.plan_export import (
    ARM_JOINTS,
    _robot_joints,
    operation_mjcf,
    verify_operation,
)
from assemblyzoo.envs.collision import CollisionQuery, self_collision_pairs
from assemblyzoo.envs.rendering import mujoco

#: arm q1..q5 folded onto itself: link 3 bent back so link 4 and the palm sink into link 2
#: and the fingers into link 1 (links two or more away from each other)
FOLDED = [0.0, 0.0, 2.5, 1.7, 0.0]
AWAY = [0.0, 3.0, 0.0]  # a base pose clear of the cell, the parts and the other robots


@pytest.fixture(scope="module")
def chair() -> cs.ChairScene:
    return cs.build_chair_scene("chair")


@pytest.fixture(scope="module")
def query(chair) -> CollisionQuery:
    return CollisionQuery(chair.model, chair.prefixes)


def _qpos(chair: cs.ChairScene, arm: list[float]) -> np.ndarray:
    qpos = parked_qpos(chair)
    idx = chair.robot_qpos_indices(0)
    qpos[idx[:3]], qpos[idx[3:]] = AWAY, arm
    return qpos


def _names(chair, pairs) -> set[frozenset[str]]:
    return {frozenset(chair.model.geom(int(g)).name.split("/")[1] for g in p) for p in pairs}


def test_self_pairs__exclude_same_body_parent_child_and_the_asset_exclude(chair):
    pairs = _names(chair, self_collision_pairs(chair.model, "youbot_0/"))
    assert len(pairs) == 21  # 8 collision geoms: 28 pairs less 7 parent-child
    links = ["base", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4", "palm"]
    for a, b in zip(links, links[1:], strict=False):  # adjacent links, base-link_1 excluded
        assert frozenset((f"{a}_collision", f"{b}_collision")) not in pairs
    for f in ("finger_left", "finger_right"):
        assert frozenset(("palm_collision", f"{f}_collision")) not in pairs
        assert frozenset(("base_collision", f"{f}_collision")) in pairs
    assert frozenset(("arm_link_2_collision", "arm_link_4_collision")) in pairs
    assert frozenset(("finger_left_collision", "finger_right_collision")) in pairs
    assert not any(chair.model.geom(int(g)).name.endswith("_visual")
                   for g in self_collision_pairs(chair.model, "youbot_0/").ravel())


def test_folded_configuration__is_a_self_collision_and_a_normal_one_is_not(chair, query):
    folded = _qpos(chair, FOLDED)
    by_distance = query.self_contacts(folded)
    assert by_distance and all(c.self_contact and not c.robot_robot for c in by_distance)
    assert min(c.dist for c in by_distance) < -0.01  # centimetres deep
    # mj_collision reports the same pairs through the chair cell's bitmasks
    contacts = query.contacts(folded)
    assert query.in_collision(folded) and not query.robot_robot_collision(folded)
    assert ({frozenset((c.geom1, c.geom2)) for c in contacts}
            == {frozenset((c.geom1, c.geom2)) for c in by_distance})
    for normal in (chair.model.key("home").qpos.copy(), _qpos(chair, [0, 0.6, 1.2, 1.0, 0]),
                   _qpos(chair, [0.0, 0.0, 0.0, 0.0, 0.0])):
        assert query.self_contacts(normal) == []
        assert not query.in_collision(normal)


def test_self_contacts__agree_with_mj_collision_on_random_arm_configurations(chair, query):
    rng = np.random.default_rng(3)
    ids = [chair.model.joint(f"youbot_0/arm_joint_{i}").id for i in range(1, 6)]
    lo, hi = chair.model.jnt_range[ids].T
    hits = 0
    for _ in range(300):
        qpos = _qpos(chair, list(rng.uniform(lo, hi)))
        a = {frozenset((c.geom1, c.geom2)) for c in query.self_contacts(qpos)}
        b = {frozenset((c.geom1, c.geom2)) for c in query.contacts(qpos) if c.self_contact}
        assert a == b
        hits += bool(a)
    assert 10 < hits < 290  # both kinds were exercised


def test_sampled_values__never_self_penetrate(chair, query):
    params = SamplingParams(per_edge=3, bases_per_grasp=12, base_tries=64, seed=0)
    rng = np.random.default_rng(17)
    idx = chair.robot_qpos_indices(0)
    n = 0
    for op_index, op in enumerate(chair.task.operations):
        for assembly in op.inputs:
            values = sample_variable_values(chair, op_index, assembly, params, rng, query)
            for cfg in values.configs:
                qpos = parked_qpos(chair)
                qpos[idx] = cfg
                assert query.self_contacts(qpos, robots=[0]) == []
                n += 1
    assert n >= 300


def test_sample_operation_configuration__has_no_self_contacts(chair, query):
    for op_index in range(0, len(chair.task.operations), 3):
        qpos, _ = cs.sample_operation_configuration(chair, op_index,
                                                    np.random.default_rng(op_index))
        assert query.self_contacts(qpos) == []


def _operation(task: cg.AssemblyTask, n: int, arm0: list[float]) -> dict:
    joints: dict[str, float] = {}
    for k in range(n):
        joints |= _robot_joints(k, None, k, n)
    joints |= {f"youbot_0/{j}": v for j, v in zip(ARM_JOINTS, [*AWAY, *arm0], strict=True)}
    return {"name": "folded", "variables": [], "mjcf": operation_mjcf(task, 0, n, joints)}


def test_plan_checker__flags_a_plan_holding_a_folded_configuration():
    task = cg.chair_task()
    assert verify_operation(_operation(task, 4, [0, 0.6, 1.2, 1.0, 0])) == []
    folded = _operation(task, 4, FOLDED)
    problems = verify_operation(folded)
    assert problems and all(p.startswith("self-collision youbot_0/") for p in problems)
    # a file whose bitmasks hide self contacts (the pre-issue-17 export) is still caught
    spec = mujoco.MjSpec.from_string(folded["mjcf"])
    for geom in spec.geoms:
        if geom.name.startswith("youbot_0/") and geom.conaffinity:
            geom.conaffinity &= ~geom.contype
    spec.compile()
    hidden = dict(folded, mjcf=spec.to_xml())
    assert sorted(verify_operation(hidden)) == sorted(problems)


@pytest.mark.slow
def test_precompute__excludes_the_self_penetrating_values_the_old_bitmasks_let_through(
        monkeypatch):
    from assemblyzoo.envs.chair.tables import compute_precompute

    task, params = cg.chair_task(), SamplingParams(seed=0)

    def count() -> tuple[int, int]:
        pre = compute_precompute(task, params)
        scene = cs.build_chair_scene(task, 2)
        query = CollisionQuery(scene.model, scene.prefixes)
        idx, n, bad = scene.robot_qpos_indices(0), 0, 0
        for values in pre.values:
            for cfg in values.configs:
                qpos = parked_qpos(scene)
                qpos[idx] = cfg
                bad += bool(query.self_contacts(qpos, robots=[0]))
                n += 1
        return n, bad

    n_after, bad_after = count()
    old = cs.assign_collision_bitmasks
    monkeypatch.setattr(cs, "assign_collision_bitmasks",
                        lambda *a, **k: old(*a, **{**k, "self_collide": False}))
    n_before, bad_before = count()
    assert bad_before > 0 and bad_after == 0  # issue 17: 5 of 473 before
    assert n_after >= n_before - bad_before
