"""IRB-120 kinematics (docs/scenes.md#irb-120): FK against MuJoCo, closed-form IK round trips,
reach."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.envs.scene_utils import asset_path
from assemblyzoo.envs.wing import kinematics as kin


@pytest.fixture(scope="module")
def irb() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(asset_path("robots/irb120/irb120.xml"))
    return model, mujoco.MjData(model)


def _angle_deg(r1: np.ndarray, r2: np.ndarray) -> float:
    c = (np.trace(r1.T @ r2) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def test_irb120__flange_at_design_position_in_zero_pose(irb):
    model, data = irb
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.site("flange").xpos, [0.374, 0.0, 0.630], atol=1e-9)


def test_irb120__joint_axes_and_limits_follow_design(irb):
    model, _ = irb
    axes = [model.joint(f"joint{i}").axis for i in range(1, 7)]
    expected = [[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]]
    np.testing.assert_allclose(axes, expected)
    np.testing.assert_allclose(model.jnt_range, np.column_stack([kin.LOWER, kin.UPPER]),
                               atol=1e-5)


def test_fk__matches_mujoco_tcp_site(irb):
    model, data = irb
    rng = np.random.default_rng(0)
    q = rng.uniform(kin.LOWER, kin.UPPER, size=(50, 6))
    pos, rot = kin.fk(q)
    for i in range(len(q)):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(pos[i], data.site("tcp").xpos, atol=1e-9)
        np.testing.assert_allclose(rot[i], data.site("tcp").xmat.reshape(3, 3), atol=1e-9)


def test_ik__round_trips_random_reachable_targets_within_1mm_and_1deg():
    rng = np.random.default_rng(1)
    q = rng.uniform(kin.LOWER, kin.UPPER, size=(300, 6))
    pos, rot = kin.fk(q)
    sol, ok = kin.ik(pos, rot)
    assert ok.all()
    assert np.all((sol >= kin.LOWER - 1e-9) & (sol <= kin.UPPER + 1e-9))
    p2, r2 = kin.fk(sol)
    assert np.max(np.linalg.norm(p2 - pos, axis=1)) < 1e-3
    assert max(_angle_deg(a, b) for a, b in zip(r2, rot, strict=True)) < 1.0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_ik__solution_reaches_any_fk_pose(u):
    q = kin.LOWER + (np.array(u) + 1.0) / 2.0 * (kin.UPPER - kin.LOWER)
    pos, rot = kin.fk(q)
    sol, ok = kin.ik(pos, rot)
    assert ok[0]
    p2, r2 = kin.fk(sol)
    assert np.linalg.norm(p2[0] - pos[0]) < 1e-3 and _angle_deg(r2[0], rot[0]) < 1.0


def test_ik__reports_unreachable_targets_instead_of_a_wrong_pose():
    rot = kin.drill_down_rotation(np.zeros(3))
    far = np.array([[0.9, 0.0, 0.3], [0.0, 0.0, 1.2], [0.05, 0.0, 0.29]])
    sol, ok = kin.ik(far, rot)
    assert not ok.any()
    assert np.isnan(sol).all()


def test_ik__never_returns_a_pose_that_misses_its_target():
    rng = np.random.default_rng(2)
    pos = rng.uniform([-0.8, -0.8, -0.3], [0.8, 0.8, 1.0], size=(400, 3))
    rot = kin.drill_down_rotation(rng.uniform(-np.pi, np.pi, 400))
    sol, ok = kin.ik(pos, rot)
    assert 0 < ok.sum() < len(ok)  # the box holds reachable and unreachable targets
    p2, r2 = kin.fk(sol[ok])
    np.testing.assert_allclose(p2, pos[ok], atol=1e-6)
    np.testing.assert_allclose(r2, rot[ok], atol=1e-6)


def test_ik__prefers_the_solution_nearest_the_reference():
    q = np.array([0.3, 0.4, -0.5, 0.2, 0.9, -0.4])
    pos, rot = kin.fk(q)
    sol, ok = kin.ik(pos, rot, q_ref=q)
    assert ok[0]
    np.testing.assert_allclose(sol[0], q, atol=1e-9)


def test_drill_ik__puts_the_drill_tip_on_the_hole_pointing_down():
    base, yaw = np.array([0.3, -0.14, 0.25]), np.pi / 2
    holes = np.array([[0.2, 0.1, 0.494], [0.5, 0.2, 0.494]])
    sol, ok = kin.drill_ik(holes, base, yaw)
    assert ok.all()
    p, r = kin.fk(sol)
    world = p @ np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) + base
    np.testing.assert_allclose(world, holes, atol=1e-9)
    np.testing.assert_allclose(r[:, :, 2], [[0.0, 0.0, -1.0]] * 2, atol=1e-9)
