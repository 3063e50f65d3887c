"""The chair cell of seed A §V-A (Figs. 1, 4, 6) and the block tasks of §V-B as MuJoCo scenes.

Four KUKA youBots (five for Grid, whose cells need five robots) on planar base joints, the
task's plates as mocap bodies ``part_<name>`` (moved to each operation's poses without
recompiling), racks and obstacles as static boxes (docs/scenes.md#chair-scene). Collision bitmasks
come from :mod:`assemblyzoo.envs.collision`; a youBot base does not collide with the floor it drives
on, and a youBot's non-adjacent links collide with each other (self-collision, issue 17).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs import scene_utils as su
from assemblyzoo.envs.chair import kinematics as kin
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.collision import CollisionQuery, Contact, assign_collision_bitmasks
from assemblyzoo.envs.rendering import mujoco

#: Finger opening (m, each side) when holding a plate: 0.5 mm clearance per side.
HOLD_OPENING = cg.PLATE_THICKNESS / 2 + 0.0005
GRIPPER_BODIES = ("finger_left", "finger_right", "arm_link_5")


@dataclass(frozen=True, slots=True)
class ChairScene:
    """A compiled chair / block cell: model, task, youBot names."""

    model: mujoco.MjModel
    task: cg.AssemblyTask
    robots: tuple[str, ...]

    @property
    def prefixes(self) -> tuple[str, ...]:
        return tuple(f"{r}/" for r in self.robots)

    def robot_qpos_indices(self, k: int) -> NDArray[np.int64]:
        """qpos addresses of robot k's (base_x, base_y, base_yaw, q1..q5)."""
        p = self.robots[k]
        names = ["base_x", "base_y", "base_yaw"] + [f"arm_joint_{i}" for i in range(1, 6)]
        return np.array([self.model.joint(f"{p}/{n}").qposadr[0] for n in names])

    def finger_qpos_indices(self, k: int) -> NDArray[np.int64]:
        p = self.robots[k]
        return np.array([self.model.joint(f"{p}/finger_{s}_joint").qposadr[0]
                         for s in ("left", "right")])


def _add_box(spec: mujoco.MjSpec, box: cg.Box, material: str) -> None:
    body = spec.worldbody.add_body(name=box.name, pos=list(box.pos), quat=su.yaw_quat(box.yaw))
    body.add_geom(name=f"{box.name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=list(box.half), material=material)


def chair_scene_spec(task: cg.AssemblyTask, n_robots: int, op_index: int | None = None,
                     mocap_parts: bool = True) -> tuple[mujoco.MjSpec, tuple[str, ...],
                                                        dict[str, float]]:
    """The uncompiled MjSpec of a chair / block cell, its youBot names and home base qpos.

    Parts stand at operation ``op_index``'s poses (the others at their initial poses; None:
    all initial) as mocap bodies (``mocap_parts``, moved later with :func:`set_parts`) or as
    static bodies (an exported operation scene). :func:`build_chair_scene` compiles it; plan
    export writes it out with ``MjSpec.to_xml`` (a compiled model cannot be turned back into
    MJCF with its keys).
    """
    if not 1 <= n_robots <= len(task.robot_homes):
        raise ValueError(f"{task.name} has homes for 1..{len(task.robot_homes)} robots, "
                         f"got {n_robots}")
    op = None if op_index is None else task.operations[op_index]
    spec = su.cell_spec(f"{task.name}_cell" if op is None else f"{task.name}_{op.name}")
    for rack in task.racks:
        _add_box(spec, rack, "fixture_dark")
    for obstacle in task.obstacles:
        _add_box(spec, obstacle, "obstacle")
    for part in task.parts:
        pose = op.pose_of(part.name) if op is not None and part.name in op.parts \
            else task.initial_pose(part.name)
        body = spec.worldbody.add_body(name=f"part_{part.name}", mocap=mocap_parts,
                                       pos=list(pose.pos), quat=list(pose.quat))
        body.add_geom(name=f"part_{part.name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[part.length / 2, part.width / 2, part.thickness / 2],
                      material="part_wood")
    names = tuple(f"youbot_{k}" for k in range(n_robots))
    home_base: dict[str, float] = {}
    for k, name in enumerate(names):
        su.attach_robot(spec, "youbot", f"{name}/", np.zeros(3), 0.0)
        x, y, yaw = task.robot_homes[k]
        home_base |= {f"{name}/base_x": x, f"{name}/base_y": y, f"{name}/base_yaw": yaw}
    assign_collision_bitmasks(spec, [f"{r}/" for r in names],
                              on_floor_suffixes=("base_collision",), self_collide=True)
    lo, hi = _task_extent(task, n_robots)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.15])
    size = max(float(np.max(hi - lo)), 1.5)
    su.add_camera(spec, "overview", centre + size * np.array([0.95, -1.1, 1.0]), centre)
    su.add_camera(spec, "top", centre + np.array([0.0, -0.001, 1.9 * size]), centre)
    return spec, names, home_base


def build_chair_scene(task: cg.AssemblyTask | str = "chair", n_robots: int | None = None
                      ) -> ChairScene:
    """Compile the cell of ``task`` (an AssemblyTask or "chair", "stairs-N", "grid-N")."""
    task = cg.task_by_name(task) if isinstance(task, str) else task
    n = len(task.robot_homes) if n_robots is None else n_robots
    spec, names, home_base = chair_scene_spec(task, n)
    model = su.finish_home_key(spec, home_base)
    return ChairScene(model=model, task=task, robots=names)


def _task_extent(task: cg.AssemblyTask, n_robots: int
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Plan-view bounding box (m) of every part pose, rack, obstacle and robot home."""
    pts = [np.array(p.pos[:2]) for o in task.operations for p in o.part_poses]
    pts += [np.array(b.pos[:2]) for b in (*task.racks, *task.obstacles)]
    pts += [np.array(h[:2]) for h in task.robot_homes[:n_robots]]
    arr = np.array(pts)
    return arr.min(axis=0), arr.max(axis=0)


def set_parts(scene: ChairScene, data: mujoco.MjData, op_index: int | None) -> None:
    """Parts of operation ``op_index`` at their operation poses, the others at initial poses."""
    op = None if op_index is None else scene.task.operations[op_index]
    for part in scene.task.parts:
        pose = op.pose_of(part.name) if op is not None and part.name in op.parts \
            else scene.task.initial_pose(part.name)
        mid = scene.model.body(f"part_{part.name}").mocapid[0]
        data.mocap_pos[mid] = pose.pos
        data.mocap_quat[mid] = pose.quat


def _input_parts(task: cg.AssemblyTask, assembly: str) -> tuple[str, ...]:
    producer = next((o for o in task.operations if o.output == assembly), None)
    return producer.parts if producer is not None else (assembly,)


def sample_operation_configuration(scene: ChairScene, op_index: int,
                                   rng: np.random.Generator, tries: int = 60,
                                   per_edge: int = 3, restarts: int = 4
                                   ) -> tuple[NDArray[np.float64], list[str]]:
    """Seeded, collision-free grasp configurations for operation ``op_index`` (seed A §III).

    Robot i grasps input assembly i (a random edge grasp of one of its parts, a random base
    pose, :func:`_greedy_pass`); the best of ``restarts`` passes (most robots holding) wins.
    Returns (qpos, grasped part per robot, "" where none was found: that robot is parked
    outside the cell). A picture-quality sampler, not the CSP planner of seed A §IV.
    """
    best: tuple[NDArray[np.float64], list[str]] | None = None
    for _ in range(max(restarts, 1)):
        qpos, held = _greedy_pass(scene, op_index, rng, tries, per_edge)
        if best is None or sum(map(bool, held)) > sum(map(bool, best[1])):
            best = (qpos, held)
        if all(held[: scene.task.operations[op_index].n_robots]):
            break
    assert best is not None
    return best


def _greedy_pass(scene: ChairScene, op_index: int, rng: np.random.Generator, tries: int,
                 per_edge: int) -> tuple[NDArray[np.float64], list[str]]:
    """One greedy pass: robots in input order, up to ``tries`` grasp samples each.

    A sample is kept when the robot touches neither the scene, nor a robot already placed,
    nor anything but its grasped part; robots without an input stay at home.
    """
    model = scene.model
    op = scene.task.operations[op_index]
    if op.n_robots > len(scene.robots):
        raise ValueError(f"{op.name} needs {op.n_robots} robots, the scene has "
                         f"{len(scene.robots)}")
    query = CollisionQuery(model, scene.prefixes)
    mujoco.mj_resetDataKeyframe(model, query.data, model.key("home").id)
    set_parts(scene, query.data, op_index)
    qpos = model.key("home").qpos.copy()
    # Robots without an input stay at home and count as obstacles; a participant not yet
    # placed is ignored (it will move away from home).
    fixed = set(range(op.n_robots, len(scene.robots)))
    held = [""] * len(scene.robots)
    for k, assembly in enumerate(op.inputs):
        idx = scene.robot_qpos_indices(k)
        home_q = qpos[idx].copy()
        candidates = _input_parts(scene.task, assembly)
        for _ in range(tries):
            part_name = candidates[int(rng.integers(len(candidates)))]
            grasps = cg.part_grasps(scene.task.part(part_name), per_edge)
            g = op.pose_of(part_name).matrix() @ grasps[int(rng.integers(len(grasps)))]
            config = kin.youbot_ik(g[:3, 3], g[:3, :3], rng, n_samples=8)
            if config is None:
                continue
            qpos[idx] = config
            qpos[scene.finger_qpos_indices(k)] = HOLD_OPENING
            ignore = [(f"{scene.robots[k]}/{b}", f"part_{part_name}") for b in GRIPPER_BODIES]
            if not any(_blocks(scene, c, k, fixed) for c in query.contacts(qpos, ignore)):
                held[k] = part_name
                break
        else:
            qpos[idx] = home_q
            qpos[idx[:2]] = _parking_spot(home_q[:2])
        fixed.add(k)
    return qpos, held


def _parking_spot(home_xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """A base position outside the working area, on the ray from the origin through home."""
    r = float(np.hypot(*home_xy))
    direction = home_xy / r if r > 1e-9 else np.array([0.0, -1.0])
    return direction * max(2.5, r + 1.5)


def _blocks(scene: ChairScene, contact: Contact, k: int, fixed: set[int]) -> bool:
    """Does ``contact`` involve robot ``k`` and the scene, itself or an already fixed robot?"""
    sides = (contact.owner1, contact.owner2)
    me = scene.robots[k]
    if me not in sides:
        return False
    other = sides[1] if sides[0] == me else sides[0]
    return other in ("scene", me) or scene.robots.index(other) in fixed
