"""Rotations and rigid transforms for the plate poses of seed A (Dogar et al., ICRA 2015).

The task builders of :mod:`~assemblyzoo.envs.chair.tasks` (the chair of seed A §V-A / Fig. 4
and the Stairs/Grid structures of §V-B) place every plate with :func:`plate_pose` and
:func:`compose`; quaternions are (w, x, y, z) with w >= 0.
Hand-written, not MuJoCo's mju_quat2Mat/mju_mat2Quat/mju_mulQuat: those differ by ~1 ulp on
most task poses, and the cached collision tables are keyed by the exact poses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from assemblyzoo.envs.chair.types import Pose


def quat_to_mat(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def mat_to_quat(r: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) with w >= 0 of rotation matrix ``r``."""
    m = np.asarray(r, dtype=np.float64)
    k = np.array([
        [m[0, 0] - m[1, 1] - m[2, 2], m[1, 0] + m[0, 1], m[2, 0] + m[0, 2], m[2, 1] - m[1, 2]],
        [m[1, 0] + m[0, 1], m[1, 1] - m[0, 0] - m[2, 2], m[2, 1] + m[1, 2], m[0, 2] - m[2, 0]],
        [m[2, 0] + m[0, 2], m[2, 1] + m[1, 2], m[2, 2] - m[0, 0] - m[1, 1], m[1, 0] - m[0, 1]],
        [m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1], m[0, 0] + m[1, 1] + m[2, 2]],
    ]) / 3.0
    vals, vecs = np.linalg.eigh(k)
    x, y, z, w = vecs[:, np.argmax(vals)]
    q = np.array([w, x, y, z]) * (1.0 if w >= 0 else -1.0)
    return tuple(float(v) for v in q)  # type: ignore[return-value]


def plate_pose(centre: ArrayLike, x_axis: ArrayLike, y_axis: ArrayLike) -> Pose:
    """Pose of a plate centred at ``centre`` whose local x, y point along the given axes."""
    x = np.asarray(x_axis, dtype=float)
    y = np.asarray(y_axis, dtype=float)
    x, y = x / np.linalg.norm(x), y / np.linalg.norm(y)
    r = np.column_stack([x, y, np.cross(x, y)])
    return Pose(tuple(float(v) for v in np.asarray(centre, dtype=float)), mat_to_quat(r))  # type: ignore[arg-type]


def compose(frame: Pose, local: Pose) -> Pose:
    """The world pose of ``local`` expressed in ``frame``."""
    t = frame.matrix() @ local.matrix()
    return Pose(tuple(float(v) for v in t[:3, 3]), mat_to_quat(t[:3, :3]))  # type: ignore[arg-type]
