"""Pictures and replays of the wing cell (seed B Figs. 3.8, 3.10) from exported schedules.

An exported schedule (docs/formats.md#schedule-file) gives each robot an ordered ``timeline`` of
intervals (task | wait | tool_change | repair | idle) with the end-effector centre (x, y) in
full-scale ft, or null x / y when the robot is pulled out. At time t each arm is driven by IK to
its current interval's (x, y) with the drill normal to the skin; a pulled-out or finished robot
parks. The scene is the schedule's own cell (``scene_for_schedule``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.rendering import make_renderer, mujoco, render_rgb
from assemblyzoo.envs.wing.scene import (
    HOLE_SITE_GROUP,
    WingScene,
    arm_targets_qpos,
    build_wing_scene,
)
from assemblyzoo.errors import ScenarioError


def scene_for_schedule(schedule: Mapping[str, Any]) -> WingScene:
    """The wing scene of ``schedule``'s own cell (``export.schedule_cell``, docs/formats.md#
    schedule-file): its robot bases and, from format 3, its holes and elements, so a custom or
    generated wing is replayed in its own fixture and a COA-3 mock wing in COA 3's. Raises
    ``ScenarioError`` naming what the file lacks for a scene."""
    from assemblyzoo.envs.wing.export import schedule_cell

    return build_wing_scene(cell=schedule_cell(dict(schedule)))


def schedule_end(schedule: Mapping[str, Any]) -> float:
    """Latest interval end (s) of the schedule."""
    return max((float(iv["end"]) for r in schedule["robots"] for iv in r["timeline"]),
               default=0.0)


def targets_at(schedule: Mapping[str, Any], robots: tuple[str, ...], t: float
               ) -> list[tuple[float, float] | None]:
    """Each scene robot's end-effector target (x, y) ft at time ``t`` (s), or None (parked)."""
    by_name = {str(r["name"]): r["timeline"] for r in schedule["robots"]}
    out: list[tuple[float, float] | None] = []
    for name in robots:
        if name not in by_name:
            raise ScenarioError(f"robots: the schedule has no robot named {name!r} "
                                f"(it has {sorted(by_name)})")
        current = None
        for iv in by_name[name]:
            if float(iv["start"]) <= t < float(iv["end"]):
                current = iv
                break
        if current is None or current.get("x") is None or current.get("y") is None:
            out.append(None)
        else:
            out.append((float(current["x"]), float(current["y"])))
    return out


def schedule_qpos(scene: WingScene, schedule: Mapping[str, Any], t: float
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Model qpos at time ``t`` and which arms reached their targets."""
    return arm_targets_qpos(scene, targets_at(schedule, scene.robots, t))


def render(scene: WingScene | None = None, schedule: Mapping[str, Any] | None = None,
           time: float | None = None, camera: str = "overview", width: int = 640,
           height: int = 480, show_holes: bool = False) -> NDArray[np.uint8]:
    """uint8 (height, width, 3) picture of the wing cell, at ``time`` of ``schedule`` if given.

    Without a schedule the arms stand at their home key (parked). ``show_holes`` draws the
    hole sites (slow on a software renderer).
    """
    if scene is None:
        scene = build_wing_scene() if schedule is None else scene_for_schedule(schedule)
    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    if schedule is not None:
        data.qpos[:] = schedule_qpos(scene, schedule, 0.0 if time is None else time)[0]
    mujoco.mj_forward(model, data)
    option = mujoco.MjvOption()
    option.sitegroup[HOLE_SITE_GROUP] = int(show_holes)
    return render_rgb(model, data, camera, width, height, option=option)


def render_video(schedule: Mapping[str, Any], path: str, n_frames: int = 120, fps: int = 24,
                 camera: str = "overview", width: int = 640, height: int = 480,
                 scene: WingScene | None = None) -> int:
    """Replay ``schedule`` to a video file at ``path`` (imageio) in ``scene`` (default: the
    schedule's own, ``scene_for_schedule``); returns the frame count."""
    try:
        import imageio.v2 as imageio
    except ImportError as err:  # optional: only videos need it
        raise ScenarioError("--video needs imageio and imageio-ffmpeg: "
                            "pip install imageio imageio-ffmpeg") from err
    scene = scene_for_schedule(schedule) if scene is None else scene
    model = scene.model
    data = mujoco.MjData(model)
    renderer = make_renderer(model, width, height)
    times = np.linspace(0.0, schedule_end(schedule), n_frames, endpoint=False)
    try:
        with imageio.get_writer(path, fps=fps, macro_block_size=1) as writer:
            for t in times:
                mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
                data.qpos[:] = schedule_qpos(scene, schedule, float(t))[0]
                mujoco.mj_forward(model, data)
                frame = render_rgb(model, data, camera, width, height, renderer)
                writer.append_data(frame)  # type: ignore[attr-defined]
    finally:
        renderer.close()
    return len(times)


def render_targets(cell: Any, targets_ft: list[tuple[float, float] | None],
                   scene: WingScene | None = None, width: int = 640, height: int = 480
                   ) -> tuple[NDArray[np.uint8], WingScene]:
    """Picture of ``cell`` (its own robot bases) with each arm at its target (ft) or parked.

    Returns the image and the scene, which callers may pass back in while the bases do not
    change (building a scene takes longer than rendering it).
    """
    if scene is None:
        scene = build_wing_scene(cell=cell)
    model = scene.model
    data = mujoco.MjData(model)
    data.qpos[:] = arm_targets_qpos(scene, targets_ft)[0]
    mujoco.mj_forward(model, data)
    return render_rgb(model, data, "overview", width, height), scene
