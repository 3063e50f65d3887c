"""The chair and block cells (seed A §II, §V; docs/scenes.md#chair-scene): tasks as data, scenes,
collisions."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.chair import kinematics as kin
from assemblyzoo.envs.chair import scene as cs
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.collision import CollisionQuery
from assemblyzoo.envs.rendering import mujoco

NAMED = ("body", "jnt", "geom", "site", "cam", "light", "mat", "tex", "actuator", "key")


def assert_every_element_named(model: mujoco.MjModel) -> None:
    for kind in NAMED:
        names = [model.names[a:].split(b"\0", 1)[0].decode()
                 for a in getattr(model, f"name_{kind}adr")]
        names = names[1:] if kind == "body" else names  # the world body
        assert all(names), f"unnamed {kind}"
        assert len(set(names)) == len(names), f"duplicate {kind} names"


def step_without_warnings(model: mujoco.MjModel, steps: int = 300) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, steps)
    assert [int(w.number) for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))
    return data


@pytest.mark.parametrize("name,n_ops,robots_per_op,transfers", [
    ("chair", 11, [3, 3, 4], 10),  # seed A §V-A
    ("stairs-4", 13, [3] * 4, 12),  # Table I: 12 transfers
    ("stairs-9", 28, [3] * 9, 27),
    ("grid-2", 21, [5] * 4, 20),
    ("grid-3x3", 46, [5] * 9, 45),
])
def test_tasks__operation_counts_match_seed_a(name, n_ops, robots_per_op, transfers):
    task = cg.task_by_name(name)
    assert len(task.operations) == n_ops
    assert [o.n_robots for o in task.assembly_operations()] == robots_per_op
    assert len(task.transfers()) == transfers
    # every part is grasped once at its initial pose, and the last operation holds them all
    assert sorted(o.inputs[0] for o in task.operations if len(o.parts) == 1) == sorted(
        p.name for p in task.parts)
    assert set(task.operations[-1].parts) == {p.name for p in task.parts}


def test_tasks__plates_fit_the_gripper_and_grasps_pinch_their_edges():
    for task in (cg.chair_task(), cg.stairs_task(2), cg.grid_task(2)):
        for part in task.parts:
            assert part.thickness < kin.STROKE
            grasps = cg.part_grasps(part)
            assert grasps.shape == (12, 4, 4)
            for g in grasps:
                np.testing.assert_allclose(g[:3, :3] @ g[:3, :3].T, np.eye(3), atol=1e-12)
                np.testing.assert_allclose(g[:3, 1], [0.0, 0.0, 1.0])  # closing = normal
                assert abs(g[0, 3]) <= part.length / 2 and abs(g[1, 3]) <= part.width / 2


def test_task_by_name__rejects_unknown_names():
    for bad in ("table", "stairs-0", "grid-2x3", "stairs-x"):
        with pytest.raises(ValueError):
            cg.task_by_name(bad)


def test_chair_layout__side_left_is_held_through_all_three_operations():
    ops = cg.chair_task().assembly_operations()
    assert all("side_left" in o.parts for o in ops)  # seed A Fig. 6 transfer of the side
    assert [o.inputs[0] for o in ops[1:]] == ["chair_A", "chair_B"]


@pytest.fixture(scope="module")
def chair() -> cs.ChairScene:
    return cs.build_chair_scene("chair")


@pytest.mark.parametrize("name,n_robots", [("chair", 4), ("stairs-4", 4), ("grid-2", 5)])
def test_chair_scenes__compile_step_and_name_everything(name, n_robots):
    scene = cs.build_chair_scene(name)
    assert len(scene.robots) == n_robots
    assert_every_element_named(scene.model)
    data = step_without_warnings(scene.model)
    assert data.ncon == 0
    assert scene.model.nmocap == len(scene.task.parts)


def test_set_parts__moves_parts_to_the_operation_poses(chair):
    data = mujoco.MjData(chair.model)
    last = len(chair.task.operations) - 1
    cs.set_parts(chair, data, last)
    op = chair.task.operations[last]
    for part in op.parts:
        mid = chair.model.body(f"part_{part}").mocapid[0]
        np.testing.assert_allclose(data.mocap_pos[mid], op.pose_of(part).pos)
    cs.set_parts(chair, data, None)
    for part in chair.task.parts:
        mid = chair.model.body(f"part_{part.name}").mocapid[0]
        np.testing.assert_allclose(data.mocap_pos[mid], chair.task.initial_pose(part.name).pos)


def test_collision__youbot_bases_touch_when_overlapping_and_not_when_apart(chair):
    query = CollisionQuery(chair.model, chair.prefixes)
    mujoco.mj_resetDataKeyframe(chair.model, query.data, 0)
    qpos = chair.model.key("home").qpos.copy()
    assert not query.in_collision(qpos)
    i0, i1 = chair.robot_qpos_indices(0), chair.robot_qpos_indices(1)
    qpos[i0[:3]] = [0.0, 2.0, 0.0]  # away from the cell, the other robots and the parts
    qpos[i1[:3]] = [0.5, 2.0, 0.0]  # 0.57 m long bases 0.5 m apart: overlapping
    assert query.robot_robot_collision(qpos)
    pairs = {frozenset((c.geom1, c.geom2)) for c in query.contacts(qpos)}
    assert frozenset(("youbot_0/base_collision", "youbot_1/base_collision")) in pairs
    qpos[i1[:3]] = [0.0, 2.45, 0.0]  # 0.36 m wide bases 0.45 m apart
    assert not query.robot_robot_collision(qpos)
    d, _, _ = query.min_distance(0, 1)
    assert d == pytest.approx(0.45 - 0.36, abs=1e-6)


def test_collision__bases_drive_on_the_floor_but_arms_hit_it(chair):
    query = CollisionQuery(chair.model, chair.prefixes)
    mujoco.mj_resetDataKeyframe(chair.model, query.data, 0)
    qpos = chair.model.key("home").qpos.copy()
    assert not any("floor" in (c.geom1, c.geom2) for c in query.contacts(qpos))
    idx = chair.robot_qpos_indices(0)
    qpos[idx[3:]] = [0.0, 1.5, 1.6, 0.0, 0.0]  # arm folded forward, fingers in the floor
    floor = [c for c in query.contacts(qpos) if "floor" in (c.geom1, c.geom2)]
    assert floor and all("youbot_0" in (c.owner1, c.owner2) for c in floor)
    assert not any("base" in c.geom1 + c.geom2 for c in floor)


def test_collision__robot_against_an_obstacle_is_a_scene_contact(chair):
    query = CollisionQuery(chair.model, chair.prefixes)
    mujoco.mj_resetDataKeyframe(chair.model, query.data, 0)
    qpos = chair.model.key("home").qpos.copy()
    pillar = next(b for b in chair.task.obstacles if b.name == "pillar")
    qpos[chair.robot_qpos_indices(0)[:3]] = [pillar.pos[0], pillar.pos[1], 0.0]
    contacts = query.contacts(qpos)
    assert any({c.geom1, c.geom2} == {"pillar_geom", "youbot_0/base_collision"}
               for c in contacts)
    assert not query.robot_robot_collision(qpos)


@pytest.mark.parametrize("op_offset", [-1, -2, -3])
def test_sample_operation_configuration__is_collision_free_and_seeded(chair, op_offset):
    op_index = len(chair.task.operations) + op_offset
    qpos, held = cs.sample_operation_configuration(chair, op_index, np.random.default_rng(5))
    again, held2 = cs.sample_operation_configuration(chair, op_index, np.random.default_rng(5))
    assert np.array_equal(qpos, again) and held == held2
    assert sum(map(bool, held)) >= 2
    query = CollisionQuery(chair.model, chair.prefixes)
    cs.set_parts(chair, query.data, op_index)
    ignore = [(f"{r}/{b}", f"part_{p}") for r, p in zip(chair.robots, held, strict=True) if p
              for b in cs.GRIPPER_BODIES]
    assert not query.robot_robot_collision(qpos)
    assert query.contacts(qpos, ignore) == []
    assert query.self_contacts(qpos) == []  # issue 17: no robot folded into itself
    data = query.data
    for k, part in enumerate(held):
        if part:  # the tcp is on a grasp of the part it holds
            tcp = data.site(f"{chair.robots[k]}/tcp").xpos
            pose = chair.task.operations[op_index].pose_of(part).matrix()
            grasps = pose @ cg.part_grasps(chair.task.part(part))
            assert np.min(np.linalg.norm(grasps[:, :3, 3] - tcp, axis=1)) < 1e-3


def _bottom_z(pose: cg.Pose, part: cg.Part) -> float:
    """Lowest z (m) of a plate at ``pose`` (corners of its box)."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    half = np.array([part.length, part.width, part.thickness]) / 2
    return float(np.min((corners * half) @ pose.matrix()[:3, :3].T + pose.pos, axis=0)[2])


def test_chair_task__racked_parts_stand_on_the_rack_tops():
    task = cg.chair_task()
    top = 2 * cg.RACK_HALF_HEIGHT
    for part in task.parts:
        assert _bottom_z(task.initial_pose(part.name), part) == pytest.approx(top + 0.001)


def test_chair_task__rails_overhang_both_side_plates_and_armrest_left_keeps_its_inner_edge():
    task = cg.chair_task()
    layout = task.assembly_operations()[-1]
    span = abs(layout.pose_of("side_right").pos[1] - layout.pose_of("side_left").pos[1])
    for rail in ("front_rail", "back_rail"):
        assert task.part(rail).length > span + 2 * cg.PLATE_THICKNESS + 0.1
    # the inner long edge (local +y) of armrest_left is the one op C holds it by: in its rack
    # it points down, so the free top edge is the outer one
    assert task.initial_pose("armrest_left").matrix()[2, 1] == pytest.approx(-1.0)
    assert {b.name for b in task.obstacles} >= {"pillar", "low_wall", "rack_post_a",
                                                 "rack_post_b"}


@pytest.mark.parametrize("name", ["stairs-25", "grid-3"])
def test_block_rows__leave_aisles_for_a_youbot_base_and_stand_on_their_racks(name):
    task = cg.task_by_name(name)
    poses = {p.name: task.initial_pose(p.name) for p in task.parts}
    rows = sorted({round(p.pos[1], 6) for p in poses.values()})
    assert len(rows) > 1
    aisle = min(b - a for a, b in zip(rows, rows[1:], strict=False)) - cg.BLOCK_SIZE
    assert aisle > 0.57 + 0.1  # youBot base length plus clearance
    top = cg.BLOCK_RACK_HEIGHT
    for part in task.parts:
        assert _bottom_z(poses[part.name], part) == pytest.approx(top + 0.001)
        rack = next(r for r in task.racks if abs(r.pos[1] - poses[part.name].pos[1]) < 1e-9)
        assert rack.half[1] < part.length / 2  # vertical edges overhang the rack


def test_grid_and_block_rows__every_block_can_be_held_where_its_operations_need_it():
    """Every block is pickable from its rack and every grid floor tile keeps a free edge."""
    from assemblyzoo.envs.chair.grasps import SamplingParams, sample_variable_values

    task = cg.grid_task(2)
    scene = cs.build_chair_scene(task)
    query = CollisionQuery(scene.model, scene.prefixes)
    params = SamplingParams(per_edge=3, bases_per_grasp=1, base_tries=24)
    rng = np.random.default_rng(0)
    for o, op in enumerate(task.operations):
        if len(op.parts) == 1 or op.name.startswith("cell"):
            wanted = [a for a in op.inputs if a.startswith("floor") or len(op.parts) == 1]
            for a in wanted:
                vals = sample_variable_values(scene, o, a, params, rng, query)
                assert len(vals.configs) > 0, f"{op.name}: {a} cannot be held"


def test_chair_scene_spec__is_the_compiled_scene_and_exports_static_operation_parts():
    task = cg.chair_task()
    scene = cs.build_chair_scene(task)
    spec, names, _ = cs.chair_scene_spec(task, 4)
    model = spec.compile()
    assert names == scene.robots
    assert [model.body(b).name for b in range(model.nbody)] == \
        [scene.model.body(b).name for b in range(scene.model.nbody)]
    last = len(task.operations) - 1
    spec, _, _ = cs.chair_scene_spec(task, 4, last, mocap_parts=False)
    model = spec.compile()
    assert model.nmocap == 0
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for part in task.operations[last].parts:
        np.testing.assert_allclose(data.body(f"part_{part}").xpos,
                                   task.operations[last].pose_of(part).pos, atol=1e-9)
