"""``assemblyzoo bench scenes``: speed of the MuJoCo queries and the IRB-120 reach map.

Figures (issue 3): one robot-robot collision query of the wing cell (``collision_us``), one
IRB-120 IK solve (``ik_ms``; ``ik_youbot_ms`` for a base-sampled youBot solve), one 640 x 480
render of the wing cell (``render_ms``), and for each IRB-120 the fraction of the wing's holes
it reaches in the reach map (drill normal to the skin) against the planar reach disc of
docs/wing-cell.md#robots (seed B §3.4). Wall-clock figures are medians over ``--repeats`` runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class ScenesBenchArgs:
    """Parameters of :func:`run_benchmark` (the options of ``assemblyzoo bench scenes``)."""

    repeats: int = 200
    """timed calls per figure (at least 1 is made)"""
    seed: int = 0
    """seed of the random poses"""
    coa: int = 1
    """condition of assembly of the wing cell (1..5)"""
    render: bool = True
    """time a 640 x 480 render of the wing cell (False: ``render_ms`` is None)"""


def _median_seconds(fn: Callable[[int], object], repeats: int) -> float:
    times = []
    for i in range(repeats):
        t0 = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def run_benchmark(args: ScenesBenchArgs) -> dict[str, Any]:
    """The JSON-ready figures of issue 3 (see the module docstring)."""
    from assemblyzoo.envs.chair import kinematics as ykin
    from assemblyzoo.envs.collision import CollisionQuery
    from assemblyzoo.envs.rendering import make_renderer, mujoco
    from assemblyzoo.envs.wing import kinematics as kin
    from assemblyzoo.envs.wing.scene import arm_targets_qpos, build_wing_scene, cell_reach_map

    rng = np.random.default_rng(args.seed)
    n = max(args.repeats, 1)
    scene = build_wing_scene(args.coa)
    cell = scene.cell
    holes = np.column_stack([cell.x, cell.y])
    # Random drilling configurations: each arm at a random hole it can reach.
    reach = cell_reach_map(cell)
    qposes = []
    for _ in range(n):
        targets: list[tuple[float, float] | None] = [
            (float(h[0]), float(h[1])) for h in
            (holes[rng.choice(np.flatnonzero(reach[k]))] for k in range(len(scene.robots)))]
        qposes.append(arm_targets_qpos(scene, targets)[0])
    query = CollisionQuery(scene.model, scene.prefixes)
    collision_s = _median_seconds(lambda i: query.robot_robot_collision(qposes[i]), n)

    q = rng.uniform(kin.LOWER, kin.UPPER, size=(n, 6))
    pos, rot = kin.fk(q)
    ik_s = _median_seconds(lambda i: kin.ik(pos[i], rot[i]), n)

    yq = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n),
                          rng.uniform(ykin.LOWER, ykin.UPPER, (n, 5))])
    ytargets = [ykin.fk(c) for c in yq]
    yrng = np.random.default_rng(args.seed + 1)
    ik_youbot_s = _median_seconds(lambda i: ykin.youbot_ik(*ytargets[i], yrng), n)

    render_s = None
    if args.render:
        model = scene.model
        data = mujoco.MjData(model)
        renderer = make_renderer(model, 640, 480)
        data.qpos[:] = qposes[0]
        mujoco.mj_forward(model, data)

        def frame(_: int) -> None:
            renderer.update_scene(data, camera="overview")
            renderer.render()

        frame(0)  # warm-up: the first frame uploads the model to the GL context
        render_s = _median_seconds(frame, min(n, 50))
        renderer.close()

    disc = cell.ability()
    per_robot: dict[str, Any] = {}
    for k, name in enumerate(scene.robots):
        per_robot[name] = {
            "reach_map_fraction": float(reach[k].mean()),
            "reach_disc_fraction": float(disc[k].mean()),
            "in_disc_not_in_map": int((disc[k] & ~reach[k]).sum()),
            "in_map_not_in_disc": int((reach[k] & ~disc[k]).sum()),
        }
    result = {
        "collision_us": collision_s * 1e6,
        "ik_ms": ik_s * 1e3,
        "ik_youbot_ms": ik_youbot_s * 1e3,
        "render_ms": None if render_s is None else render_s * 1e3,
        "n_holes": int(cell.n_holes),
        "reach": per_robot,
        "holes_reached_by_none_map": int((~reach.any(axis=0)).sum()),
        "holes_reached_by_none_disc": int((~disc.any(axis=0)).sum()),
        "repeats": n,
        "seed": args.seed,
        "coa": args.coa,
    }
    return result


def format_table(result: dict[str, Any]) -> str:
    lines = [f"collision {result['collision_us']:.1f} us, IRB-120 IK {result['ik_ms']:.3f} ms,"
             f" youBot IK {result['ik_youbot_ms']:.3f} ms, render {result['render_ms']} ms"]
    for name, r in result["reach"].items():
        lines.append(f"  {name}: reach map {r['reach_map_fraction']:.3f} vs disc "
                     f"{r['reach_disc_fraction']:.3f} of {result['n_holes']} holes")
    return "\n".join(lines)
