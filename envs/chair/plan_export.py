"""Exported grasp plans (docs/formats.md#plan-file): JSON with each operation's full MJCF scene.

For every operation: its inputs, a self-contained MJCF (cell, racks, obstacles, every part as
a static body at its pose during the operation, the youBots, and a ``plan`` keyframe with the
planned joint positions), and for every variable the robot, the joint positions by joint name
and the grasp (part body, grasp id, tcp pose in the part frame). A reader rebuilds each scene
with ``mujoco.MjModel.from_xml_string``, resets to the ``plan`` key and checks contacts and
the ``<robot>/tcp`` site against the grasp, without this package (:func:`verify_operation`
is such a check).

The MJCF is :func:`assemblyzoo.envs.chair.scene.chair_scene_spec` (the spec the planning
scene compiles: same names and joint layout) with static parts at the operation's poses.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs import scene_utils as su
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import PARK_RADIUS, grasp_frame
from assemblyzoo.envs.chair.problem import GraspProblem, assign_robots
from assemblyzoo.envs.chair.scene import GRIPPER_BODIES, HOLD_OPENING, chair_scene_spec
from assemblyzoo.envs.collision import penetrating_pairs, self_collision_pairs
from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.errors import ScenarioError
from assemblyzoo.planners.csp.model import satisfied_transfers

PLAN_FORMAT = "assemblyzoo-grasp-plan-1"
ARM_JOINTS = ("base_x", "base_y", "base_yaw", "arm_joint_1", "arm_joint_2", "arm_joint_3",
              "arm_joint_4", "arm_joint_5")


def operation_mjcf(task: cg.AssemblyTask, op_index: int, n_robots: int,
                   joint_values: dict[str, float]) -> str:
    """The MJCF of operation ``op_index`` with a ``plan`` key holding ``joint_values``."""
    spec, _, _ = chair_scene_spec(task, n_robots, op_index, mocap_parts=False)
    model = su.finish_home_key(spec, None)
    qpos = model.key("home").qpos.copy()
    for joint, value in joint_values.items():
        qpos[model.joint(joint).qposadr[0]] = value
    spec.add_key(name="plan", qpos=qpos.tolist())
    spec.compile()
    return spec.to_xml()


def _robot_joints(k: int, config: NDArray[np.float64] | None, slot: int, n: int
                  ) -> dict[str, float]:
    if config is None:  # not in this operation: parked outside the cell
        ang = 2 * np.pi * slot / n
        config = np.array([PARK_RADIUS * np.cos(ang), PARK_RADIUS * np.sin(ang), 0, 0, 0.6,
                           1.2, 1.0, 0])
    out = {f"youbot_{k}/{j}": float(v) for j, v in zip(ARM_JOINTS, config, strict=True)}
    out |= {f"youbot_{k}/finger_{s}_joint": HOLD_OPENING for s in ("left", "right")}
    return out


def export_plan(problem: GraspProblem, plan: NDArray[np.int64], n_robots: int,
                extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON-ready plan of docs/formats.md#plan-file for ``plan`` (one value index per CSP
    variable)."""
    task, csp = problem.task, problem.csp
    plan = np.asarray(plan, dtype=np.int64)
    robots = assign_robots(problem, plan, n_robots)
    kept = dict(satisfied_transfers(csp, plan))
    operations = []
    for o, op in enumerate(task.operations):
        members = csp.group_variables(o)
        joints: dict[str, float] = {}
        used = {int(robots[v]) for v in members}
        for k in range(n_robots):
            if k not in used:
                joints |= _robot_joints(k, None, k, n_robots)
        variables = []
        for v in members:
            vals, a, k = problem.values[v], int(plan[v]), int(robots[v])
            joints |= _robot_joints(k, vals.configs[a], k, n_robots)
            part = task.parts[int(vals.part[a])]
            frame = grasp_frame(task, int(vals.part[a]), int(vals.grasp[a]),
                                problem.params.per_edge)
            variables.append({
                "variable": csp.names[v], "assembly": vals.assembly, "value": a,
                "robot": f"youbot_{k}",
                "qpos": {j: joints[f"youbot_{k}/{j}"] for j in ARM_JOINTS},
                "grasp": {"part": part.name, "part_body": f"part_{part.name}",
                          "grasp_id": int(vals.grasp[a]),
                          "label": int(csp.labels[v][a]),
                          "pos": [float(x) for x in frame[:3, 3]],
                          "quat": list(cg.mat_to_quat(frame[:3, :3]))},
            })
        operations.append({"name": op.name, "inputs": list(op.inputs),
                           "variables": variables,
                           "mjcf": operation_mjcf(task, o, n_robots, joints)})
    transfers = []
    for e, t in enumerate(csp.transfers):
        alt = kept.get(e)
        transfers.append({"name": t.name, "kept": alt is not None,
                          "via": None if alt is None else csp.names[t.alternatives[alt][0]]})
    out = {"format": PLAN_FORMAT,
           "scene": {"task": task.name, "key": problem.key,
                     "sampling": problem.params.as_dict(), "n_robots": n_robots},
           "operations": operations, "transfers": transfers,
           "regrasps": sum(1 for t in transfers if not t["kept"])}
    out |= extra or {}
    return out


def verify_operation(op: dict[str, Any], tol: float = 1e-5) -> list[str]:
    """Problems of one exported operation: contacts other than a gripper on its own grasped
    part, self-collisions of every youBot (checked over
    :func:`~assemblyzoo.envs.collision.self_collision_pairs`, whatever the file's bitmasks
    say), and tcp poses away from the claimed grasp. Empty when the operation is sound.

    The MJCF comes from a file someone hands in: it is compiled only when self-contained (no
    include, plugin or file reference; else :class:`~assemblyzoo.errors.ScenarioError`)."""
    from assemblyzoo.validation import reject_mjcf_file_references

    where = f"operation {op.get('name', '?')!r}"
    if not isinstance(op.get("mjcf"), str):
        raise ScenarioError(f"{where}: 'mjcf' must be a string of MJCF")
    reject_mjcf_file_references(op["mjcf"], where)
    model = mujoco.MjModel.from_xml_string(op["mjcf"])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("plan").id)
    mujoco.mj_forward(model, data)
    allowed = set()
    problems = []
    for var in op["variables"]:
        for b in GRIPPER_BODIES:
            allowed.add(frozenset((f"{var['robot']}/{b}", var["grasp"]["part_body"])))
        body = model.body(var["grasp"]["part_body"])
        part_t = np.eye(4)
        part_t[:3, :3] = data.xmat[body.id].reshape(3, 3)
        part_t[:3, 3] = data.xpos[body.id]
        g = np.eye(4)
        g[:3, :3] = cg.quat_to_mat(np.array(var["grasp"]["quat"]))
        g[:3, 3] = var["grasp"]["pos"]
        want = part_t @ g
        site = model.site(f"{var['robot']}/tcp").id
        pos, rot = data.site_xpos[site], data.site_xmat[site].reshape(3, 3)
        # the gripper is symmetric: a half turn about the approach axis is the same grasp
        flip = np.diag([-1.0, -1.0, 1.0])
        rot_ok = min(np.abs(rot - want[:3, :3]).max(),
                     np.abs(rot - want[:3, :3] @ flip).max()) < 1e-4
        if np.linalg.norm(pos - want[:3, 3]) > tol or not rot_ok:
            problems.append(f"{var['variable']}: tcp is not at the claimed grasp")
    robots = [model.body(b).name[: -len("base_link")] for b in range(model.nbody)
              if model.body(b).name.endswith("/base_link")]
    for prefix in robots:
        for g1, g2, d in penetrating_pairs(model, data, self_collision_pairs(model, prefix)):
            problems.append(f"self-collision {model.geom(g1).name} / {model.geom(g2).name} "
                            f"({-d * 1000:.1f} mm)")
    for c in data.contact[: data.ncon]:
        b1 = model.body(model.geom_bodyid[c.geom1]).name
        b2 = model.body(model.geom_bodyid[c.geom2]).name
        if b1.partition("/")[0] == b2.partition("/")[0] and b1.partition("/")[0] + "/" in robots:
            continue  # a self contact: reported above
        if frozenset((b1, b2)) not in allowed:
            problems.append(f"contact {model.geom(c.geom1).name} / {model.geom(c.geom2).name}")
    return problems
