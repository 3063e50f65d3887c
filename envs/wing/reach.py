"""The MuJoCo reach map as the ability of the Ch. 4 planners (seed B §3.4, §4.4).

``mujoco_reach_fn(cell)`` returns a ``planners.scheduling.base_placement.ReachFn``: robot k at a
base (x, y) ft reaches hole j when the IRB-120 can hold its drill normal to the skin on it
within its joint limits (envs/wing/kinematics.py), instead of the planar reach disc of
docs/wing-cell.md#robots. Results are cached per (robot, base) because the placement search asks for
the same 11 candidate bases of each robot many times.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing import kinematics as kin
from assemblyzoo.envs.wing.scene import FT_TO_M, feet_to_world, robot_bases
from assemblyzoo.envs.wing.types import WingCell

ReachFn = Callable[[int, tuple[float, float], NDArray[np.float64], NDArray[np.float64]],
                   NDArray[np.bool_]]


def mujoco_reach_fn(cell: WingCell) -> ReachFn:
    """A reach function over ``cell``'s robots (base heights and yaws of the MuJoCo scene)."""
    pos, yaw = robot_bases(cell)
    cache: dict[tuple[int, float, float, int], NDArray[np.bool_]] = {}

    def reach(k: int, base: tuple[float, float], hole_x: NDArray[np.float64],
              hole_y: NDArray[np.float64]) -> NDArray[np.bool_]:
        key = (k, round(base[0], 9), round(base[1], 9), len(hole_x))
        if key not in cache:
            b = pos[k].copy()
            b[0], b[1] = base[0] * FT_TO_M, base[1] * FT_TO_M
            holes = feet_to_world(hole_x, hole_y)
            cache[key] = kin.reach_map(holes, b[None, :], yaw[k:k + 1])[0]
        return cache[key]

    return reach
