"""CSP variables and values of a chair / block task (seed A §III "variables" and "values").

One variable per input assembly of each operation (``o x^a``). Its values are youBot
configurations grasping the assembly during the operation: an edge grasp of one of the
assembly's parts (seed A Fig. 3, :func:`~assemblyzoo.envs.chair.tasks.part_grasps`) reached
by whole-body IK from sampled base poses (:mod:`~assemblyzoo.envs.chair.kinematics`), kept
when the robot alone touches nothing but its grasped part (static scene: floor, racks,
obstacles, every part at its pose during the operation, the other robots parked away).

A value's grasp label is ``part index * grasps per part + grasp index``, the same in every
operation, so a transfer constraint t(x, x') is label equality (seed A §III).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair import kinematics as kin
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.scene import GRIPPER_BODIES, HOLD_OPENING, ChairScene, set_parts
from assemblyzoo.envs.collision import CollisionQuery
from assemblyzoo.envs.rendering import mujoco

PARK_RADIUS = 25.0  # m: robots not in an operation wait this far away


@dataclass(frozen=True, slots=True)
class SamplingParams:
    """Discretisation of seed A §III ("we discretize ... by sampling").

    ``per_edge`` grasps on each plate edge; for each grasp ``base_tries`` base poses are drawn
    and at most ``bases_per_grasp`` collision-free IK solutions kept; ``max_values`` caps a
    variable's domain (grasps are then visited in a seeded random order, those on the parts
    the producing operation added first, until the cap is reached), ``None`` for no cap;
    ``seed`` seeds the sampling (the problem instance), not the planner.

    DECISION: a structure's transfer (seed A §II-A) keeps the grasp of one of the producing
    operation's robots, and all but one of those hold the parts that operation added; a
    capped domain drawn uniformly over a large structure's grasps rarely contains them.
    """

    per_edge: int = 3
    bases_per_grasp: int = 6
    base_tries: int = 32
    max_values: int | None = None
    seed: int = 0

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, slots=True)
class VariableValues:
    """The values of one CSP variable: ``configs[a]`` grasps ``part[a]`` with ``grasp[a]``."""

    op_index: int
    assembly: str  # the input assembly it grasps
    configs: NDArray[np.float64]  # (d, 8) base x, y, yaw (m, rad), arm q1..q5 (rad)
    part: NDArray[np.int64]  # (d,) index into task.parts
    grasp: NDArray[np.int64]  # (d,) index into part_grasps(part, per_edge)

    def labels(self, grasps_per_part: int) -> NDArray[np.int64]:
        return self.part * grasps_per_part + self.grasp


def input_parts(task: cg.AssemblyTask, assembly: str) -> tuple[str, ...]:
    """The parts of an input assembly: an earlier operation's output, or a single part."""
    producer = next((o for o in task.operations if o.output == assembly), None)
    return producer.parts if producer is not None else (assembly,)


def newest_parts(task: cg.AssemblyTask, assembly: str) -> tuple[str, ...]:
    """The parts that the operation producing ``assembly`` added to its input structures
    (all of them for a single part)."""
    producer = next((o for o in task.operations if o.output == assembly), None)
    if producer is None:
        return (assembly,)
    older = {p for a in producer.inputs if a not in producer.parts
             for p in input_parts(task, a)}
    return tuple(p for p in producer.parts if p not in older)


def parked_qpos(scene: ChairScene) -> NDArray[np.float64]:
    """The home qpos with every robot parked far outside the cell, fingers at hold opening."""
    q = scene.model.key("home").qpos.copy()
    for k in range(len(scene.robots)):
        idx = scene.robot_qpos_indices(k)
        ang = 2 * np.pi * k / len(scene.robots)
        q[idx[0]], q[idx[1]] = PARK_RADIUS * np.cos(ang), PARK_RADIUS * np.sin(ang)
        q[scene.finger_qpos_indices(k)] = HOLD_OPENING
    return q


def grasp_ignore(scene: ChairScene, k: int, part: str) -> list[tuple[str, str]]:
    """Body pairs allowed to touch: robot k's gripper and its grasped part."""
    return [(f"{scene.robots[k]}/{b}", f"part_{part}") for b in GRIPPER_BODIES]


def sample_variable_values(scene: ChairScene, op_index: int, assembly: str,
                           params: SamplingParams, rng: np.random.Generator,
                           query: CollisionQuery | None = None) -> VariableValues:
    """Seeded collision-free grasping configurations of ``assembly`` in operation ``op_index``."""
    task = scene.task
    op = task.operations[op_index]
    if query is None:
        query = CollisionQuery(scene.model, scene.prefixes)
    mujoco.mj_resetDataKeyframe(scene.model, query.data, scene.model.key("home").id)
    set_parts(scene, query.data, op_index)
    qpos = parked_qpos(scene)
    idx = scene.robot_qpos_indices(0)
    names = [p.name for p in task.parts]
    configs: list[Any] = []
    parts: list[Any] = []
    grasps: list[Any] = []
    candidates = [(part_name, g) for part_name in input_parts(task, assembly)
                  for g in range(4 * params.per_edge)]
    if params.max_values is not None:  # a random subset of grasps, until the cap is reached
        candidates = [candidates[i] for i in rng.permutation(len(candidates))]
        newest = set(newest_parts(task, assembly))
        candidates.sort(key=lambda c: c[0] not in newest)  # stable: newest parts first
    for part_name, g in candidates:
        if params.max_values is not None and len(configs) >= params.max_values:
            break
        tcp = op.pose_of(part_name).matrix() @ cg.part_grasps(task.part(part_name),
                                                                params.per_edge)[g]
        ignore = grasp_ignore(scene, 0, part_name)
        kept = 0
        for base in kin.sample_base_poses(tcp[:3, 3], tcp[:3, :3], rng, params.base_tries):
            q = kin.arm_ik(tcp[:3, 3], tcp[:3, :3], base)
            if q is None:
                continue
            qpos[idx] = np.concatenate([base, q])
            if query.contacts(qpos, ignore):
                continue
            configs.append(qpos[idx].copy())
            parts.append(names.index(part_name))
            grasps.append(g)
            kept += 1
            if kept >= params.bases_per_grasp:
                break
    cfg = np.array(configs, dtype=np.float64).reshape(-1, 8)[: params.max_values]
    part_arr = np.array(parts, dtype=np.int64)[: params.max_values]
    grasp_arr = np.array(grasps, dtype=np.int64)[: params.max_values]
    return VariableValues(op_index, assembly, cfg, part_arr, grasp_arr)


def grasp_frame(task: cg.AssemblyTask, part: int, grasp: int, per_edge: int
                ) -> NDArray[np.float64]:
    """(4, 4) tcp frame of grasp ``grasp`` in the frame of ``task.parts[part]``."""
    return cg.part_grasps(task.parts[part], per_edge)[grasp]
