"""Pictures of the chair and block cells (seed A Figs. 1, 6, 7, 8): RGB arrays via MuJoCo."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.scene import (
    ChairScene,
    build_chair_scene,
    sample_operation_configuration,
    set_parts,
)
from assemblyzoo.envs.rendering import make_renderer, mujoco, render_rgb


def scene_data(scene: ChairScene, op: int | None = None,
               rng: np.random.Generator | None = None) -> mujoco.MjData:
    """MjData of ``scene`` at its home key, or at operation ``op`` with sampled grasps.

    ``op`` indexes ``scene.task.operations``; the robot configurations are drawn from ``rng``
    (default: a generator seeded with 0, so a picture is reproducible).
    """
    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    if op is not None:
        if not 0 <= op < len(scene.task.operations):
            raise ValueError(f"{scene.task.name} has operations 0..{len(scene.task.operations) - 1}"
                             f", got --op {op}")
        rng = np.random.default_rng(0) if rng is None else rng
        qpos, _ = sample_operation_configuration(scene, op, rng)
        data.qpos[:] = qpos
    set_parts(scene, data, op)
    mujoco.mj_forward(model, data)
    return data


def render(task: cg.AssemblyTask | str | ChairScene = "chair", op: int | None = None,
           camera: str = "overview", width: int = 640, height: int = 480,
           rng: np.random.Generator | None = None) -> NDArray[np.uint8]:
    """uint8 (height, width, 3) picture of a chair / Stairs-N / Grid-N cell, optionally at ``op``.

    ``op`` = -1 shows the last (complete) operation.
    """
    scene = task if isinstance(task, ChairScene) else build_chair_scene(task)
    if op is not None and op < 0:
        op += len(scene.task.operations)
    data = scene_data(scene, op, rng)
    return render_rgb(scene.model, data, camera, width, height)


__all__ = ["make_renderer", "render", "scene_data"]
