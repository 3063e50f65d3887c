"""youBot kinematics (docs/scenes.md#youbot, seed A §III): FK against MuJoCo, analytic and
base-sampled IK."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.chair import kinematics as kin
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.envs.scene_utils import asset_path


@pytest.fixture(scope="module")
def youbot() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(asset_path("robots/youbot/youbot.xml"))
    return model, mujoco.MjData(model)


def _random_configs(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n),
                            rng.uniform(kin.LOWER, kin.UPPER, (n, 5))])


def _angle_deg(r1: np.ndarray, r2: np.ndarray) -> float:
    c = (np.trace(r1.T @ r2) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def test_youbot_asset__design_dimensions(youbot):
    model, data = youbot
    np.testing.assert_allclose(model.geom("base_collision").size, [0.285, 0.18, 0.05])
    np.testing.assert_allclose(model.body("arm_link_0").pos, [0.143, 0.0, 0.046])
    stroke = sum(model.joint(f"finger_{s}_joint").range[1] for s in ("left", "right"))
    assert stroke == pytest.approx(kin.STROKE)
    assert cg.PLATE_THICKNESS < kin.STROKE
    kinds = [model.joint(n).type for n in ("base_x", "base_y", "base_yaw")]
    assert kinds == [mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE,
                     mujoco.mjtJoint.mjJNT_HINGE]


def test_fk__matches_mujoco_tcp_site(youbot):
    model, data = youbot
    for config in _random_configs(np.random.default_rng(0), 50):
        data.qpos[:8] = config
        mujoco.mj_kinematics(model, data)
        p, r = kin.fk(config)
        np.testing.assert_allclose(p, data.site("tcp").xpos, atol=1e-9)
        np.testing.assert_allclose(r, data.site("tcp").xmat.reshape(3, 3), atol=1e-9)


def test_arm_ik__round_trips_with_the_base_known():
    rng = np.random.default_rng(1)
    for config in _random_configs(rng, 200):
        p, r = kin.fk(config)
        q = kin.arm_ik(p, r, config[:3])
        assert q is not None
        p2, r2 = kin.fk(np.concatenate([config[:3], q]))
        assert np.linalg.norm(p2 - p) < 1e-3
        # the gripper is symmetric: a half turn about the approach axis is the same grasp
        assert min(_angle_deg(r2, r), _angle_deg(r2 @ np.diag([-1.0, -1.0, 1.0]), r)) < 1.0


def test_youbot_ik__base_sampled_solution_reaches_the_target():
    rng = np.random.default_rng(2)
    solved = 0
    for config in _random_configs(rng, 60):
        p, r = kin.fk(config)
        sol = kin.youbot_ik(p, r, rng)
        if sol is None:
            continue
        solved += 1
        p2, r2 = kin.fk(sol)
        assert np.linalg.norm(p2 - p) < 1e-3
        assert np.allclose(r2[:, 2], r[:, 2], atol=1e-6)  # approach axis exact
        assert np.all((sol[3:] >= kin.LOWER - 1e-9) & (sol[3:] <= kin.UPPER + 1e-9))
    assert solved >= 50


def test_youbot_ik__reports_unreachable_targets():
    rng = np.random.default_rng(3)
    assert kin.youbot_ik(np.array([0.0, 0.0, 1.5]), np.eye(3), rng) is None
    # approach axis out of the arm plane for a fixed base: the arm alone cannot do it
    approach_sideways = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    assert kin.arm_ik(np.array([0.5, 0.1, 0.3]), approach_sideways, np.zeros(3)) is None


def test_youbot_ik__is_reproducible_for_a_seed():
    p, r = kin.fk(np.array([0.2, -0.1, 0.4, 0.3, 0.5, 0.8, 0.6, 0.1]))
    a = kin.youbot_ik(p, r, np.random.default_rng(7))
    b = kin.youbot_ik(p, r, np.random.default_rng(7))
    assert a is not None and np.array_equal(a, b)


def test_grasp_configurations__chair_parts_are_graspable_in_their_racks():
    task = cg.chair_task()
    rng = np.random.default_rng(4)
    for part in task.parts:
        pose = task.initial_pose(part.name).matrix()
        found = 0
        for g in cg.part_grasps(part):
            world = pose @ g
            found += len(kin.grasp_configurations(world[:3, 3], world[:3, :3], rng, 16))
        assert found > 0, part.name
