"""Helpers shared by the cell builders (envs/wing/scene.py, envs/chair/scene.py),
docs/scenes.md#conventions.

Cells are assembled in memory with ``mujoco.MjSpec``: the shared template
assets/common/cell.xml (floor, lights, materials), robots attached from their Menagerie-style
assets under a per-robot prefix, fixtures generated in Python. Nothing is written to disk.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.rendering import mujoco

ROBOT_ASSETS = {"irb120": "robots/irb120/irb120.xml", "youbot": "robots/youbot/youbot.xml"}


def asset_path(relative: str) -> str:
    """Filesystem path of an MJCF file of the ``assemblyzoo.assets`` package (read-only)."""
    return str(resources.files("assemblyzoo.assets").joinpath(relative))


def cell_spec(model_name: str) -> mujoco.MjSpec:
    """A fresh spec of the shared cell template, renamed ``model_name``."""
    spec = mujoco.MjSpec.from_file(asset_path("common/cell.xml"))
    spec.modelname = model_name
    return spec


def yaw_quat(yaw: float) -> list[float]:
    """(w, x, y, z) quaternion of a rotation by ``yaw`` rad about z."""
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def attach_robot(spec: mujoco.MjSpec, robot: str, prefix: str, pos: NDArray[np.float64],
                 yaw: float, rail_axis: NDArray[np.float64] | None = None,
                 rail_range: float = 0.0) -> mujoco.MjsBody:
    """Attach robot ``robot`` ("irb120" or "youbot") under ``prefix`` at ``pos``, ``yaw``.

    With ``rail_axis`` (a world direction) the robot rides a slide joint ``<prefix>rail`` of
    ±``rail_range`` m (seed B Ch. 4 base mobility). Returns the mount body.
    """
    mount = spec.worldbody.add_body(name=f"{prefix}mount", pos=list(map(float, pos)),
                                    quat=yaw_quat(yaw))
    if rail_axis is not None:
        c, s = np.cos(yaw), np.sin(yaw)
        local = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rail_axis
        mount.add_joint(name=f"{prefix}rail", type=mujoco.mjtJoint.mjJNT_SLIDE,
                        axis=list(map(float, local)), range=[-rail_range, rail_range],
                        damping=100.0)
        mount.add_geom(name=f"{prefix}carriage", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[0.09, 0.09, 0.004], pos=[0.0, 0.0, -0.004], contype=0,
                       conaffinity=0, group=2, density=2000.0, rgba=[0.3, 0.3, 0.3, 1.0])
    child = mujoco.MjSpec.from_file(asset_path(ROBOT_ASSETS[robot]))
    spec.attach(child, prefix=prefix, frame=mount.add_frame(name=f"{prefix}mount_frame"))
    return mount


def finish_home_key(spec: mujoco.MjSpec, extra_qpos: dict[str, float] | None = None
                    ) -> mujoco.MjModel:
    """Merge the attached robots' ``home`` keys into one ``home`` key and compile.

    Each attached robot brings ``<prefix>home`` covering its own joints; the merged key takes
    every robot's joints from its own key (``extra_qpos`` overrides by joint name, and sets
    the target of the position actuators on those joints).
    """
    model = spec.compile()
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    for k in range(model.nkey):
        prefix = model.key(k).name[: -len("home")]
        for j in range(model.njnt):
            if model.joint(j).name.startswith(prefix):
                a = model.jnt_qposadr[j]
                qpos[a] = model.key_qpos[k, a]
        for u in range(model.nu):
            if model.actuator(u).name.startswith(prefix):
                ctrl[u] = model.key_ctrl[k, u]
    for name, value in (extra_qpos or {}).items():
        j = model.joint(name).id
        qpos[model.jnt_qposadr[j]] = value
        for u in range(model.nu):  # position actuators on that joint hold the same target
            if (model.actuator_trntype[u] == mujoco.mjtTrn.mjTRN_JOINT
                    and model.actuator_trnid[u, 0] == j):
                ctrl[u] = value
    for key in list(spec.keys):
        spec.delete(key)
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    return spec.compile()


def look_at(pos: NDArray[np.float64], target: NDArray[np.float64]) -> list[float]:
    """``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    fwd = np.asarray(target, dtype=float) - np.asarray(pos, dtype=float)
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return [*map(float, right), *map(float, up)]


def add_camera(spec: mujoco.MjSpec, name: str, pos: NDArray[np.float64],
               target: NDArray[np.float64], fovy: float = 45.0) -> None:
    cam = spec.worldbody.add_camera(name=name, pos=list(map(float, pos)), fovy=fovy)
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = look_at(pos, target)


def joint_qpos_indices(model: mujoco.MjModel, prefix: str) -> NDArray[np.int64]:
    """qpos addresses of the 1-dof joints whose names start with ``prefix``, in model order."""
    return np.array([model.jnt_qposadr[j] for j in range(model.njnt)
                     if model.joint(j).name.startswith(prefix)], dtype=np.int64)
