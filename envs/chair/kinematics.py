"""KUKA youBot kinematics: forward, analytic 5-DOF arm inverse, base-sampled whole-body IK.

Seed A §III samples robot configurations (base pose and arm joints) grasping each part; the
youBot (docs/scenes.md#youbot, assets/robots/youbot/youbot.xml) has a planar base (x, y, yaw) and a
5-DOF arm whose joints 2-4 pitch in one vertical plane through joint 1's axis. A gripper pose
is reachable only if its approach axis lies in that plane, so the base is placed behind the
target along the approach direction (any azimuth for a vertical approach) and the arm solves
a planar 2-link triangle; joint 5 rolls the closing axis. A configuration is
(base_x, base_y, base_yaw, q1..q5), m and rad; the pose is the ``tcp`` site's (z = approach,
y = closing axis).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

BASE_Z = 0.084  # base_link above the floor (m)
J1 = np.array([0.143 + 0.024, 0.0, 0.046 + 0.096])  # joint 1 in the base frame (m)
J2_OFFSET = np.array([0.033, 0.0, 0.019])  # joint 2 from joint 1 (m)
L2, L3, L4 = 0.155, 0.135, 0.130  # effective links; L4 runs from joint 4 to the tcp (m)
J5_FROM_J4 = 0.06  # joint 5 along the last link (m)
LOWER = np.array([-2.9496, -1.1345, -2.6354, -1.789, -2.9234])
UPPER = np.array([2.9496, 1.5708, 2.5482, 1.789, 2.9234])
STROKE = 0.023  # total finger stroke (m)
# constants of fk / arm_ik (the same values the expressions they replace gave)
_E_L2, _E_L3, _E_L4 = (np.array([0.0, 0.0, v]) for v in (L2, L3, L4))
_LOWER_TOL, _UPPER_TOL = LOWER - 1e-9, UPPER + 1e-9


def _rz(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def fk(config: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World tcp position (3,) and rotation (3, 3) of ``config`` (8,)."""
    x, y, yaw, q1, q2, q3, q4, q5 = np.asarray(config, dtype=np.float64)
    rb = _rz(yaw)
    p = np.array([x, y, BASE_Z]) + rb @ J1
    r = rb @ _rz(q1)
    p = p + r @ J2_OFFSET
    p = p + r @ _ry(q2) @ _E_L2
    p = p + r @ _ry(q2 + q3) @ _E_L3
    r4 = r @ _ry(q2 + q3 + q4)
    p = p + r4 @ _E_L4
    return p, r4 @ _rz(q5)


_RZ_PI = _rz(np.pi)


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2.0 * np.pi) - np.pi)


def arm_ik(pos: NDArray[np.float64], rot: NDArray[np.float64], base: NDArray[np.float64],
           tol: float = 1e-6) -> NDArray[np.float64] | None:
    """Arm joints (5,) placing the tcp at ``pos``, ``rot`` from base pose (x, y, yaw), or None.

    None when the approach axis is out of the arm plane, out of reach, or beyond the joint
    limits; a returned solution is re-checked by :func:`fk` within ``tol``.
    """
    pos = np.asarray(pos, dtype=np.float64)
    rot = np.asarray(rot, dtype=np.float64)
    bx, by, yaw = (float(v) for v in base)
    rb = _rz(yaw)
    local_p = rb.T @ (pos - np.array([bx, by, BASE_Z])) - J1
    local_r = rb.T @ rot
    a = local_r[:, 2]
    wrist = local_p - L4 * a
    best, best_cost = None, np.inf
    azimuth = np.arctan2(wrist[1], wrist[0])
    if np.hypot(wrist[0], wrist[1]) < 1e-9:
        azimuth = np.arctan2(a[1], a[0]) if np.hypot(a[0], a[1]) > 1e-9 else 0.0
    for q1 in (_wrap(azimuth), _wrap(azimuth + np.pi)):
        u = np.array([np.cos(q1), np.sin(q1), 0.0])
        rho = float(wrist @ u) - J2_OFFSET[0]
        dz = float(wrist[2]) - J2_OFFSET[2]
        phi4 = np.arctan2(float(a @ u), float(a[2]))
        c3 = (rho**2 + dz**2 - L2**2 - L3**2) / (2 * L2 * L3)
        if abs(c3) > 1.0:
            continue
        beta = np.arctan2(rho, dz)
        for q3 in (np.arccos(c3), -np.arccos(c3)):
            q2 = beta - np.arctan2(L3 * np.sin(q3), L2 + L3 * np.cos(q3))
            q4 = _wrap(phi4 - q2 - q3)
            m = (_rz(q1) @ _ry(q2 + q3 + q4)).T @ local_r
            q5 = np.arctan2(m[1, 0], m[0, 0])
            for roll in (q5, _wrap(q5 + np.pi)):
                q = np.array([q1, _wrap(q2), _wrap(q3), q4, roll], dtype=np.float64)
                if (q < _LOWER_TOL).any() or (q > _UPPER_TOL).any():
                    continue
                p_chk, r_chk = fk(np.concatenate([[bx, by, yaw], q]))
                if roll != q5:  # the gripper is symmetric: a half turn gives the same grasp
                    r_chk = r_chk @ _RZ_PI
                if np.linalg.norm(p_chk - pos) > tol or np.linalg.norm(r_chk - rot) > tol:
                    continue
                cost = float(np.sum(q**2))
                if cost < best_cost:
                    best, best_cost = q, cost
    return best


def sample_base_poses(pos: NDArray[np.float64], rot: NDArray[np.float64],
                      rng: np.random.Generator, n: int,
                      reach: tuple[float, float] = (0.05, 0.40),
                      max_q1: float = 0.6) -> NDArray[np.float64]:
    """(n, 3) base poses (x, y, yaw) that put the target's approach axis in the arm plane.

    Joint 1's axis is placed at a horizontal distance in ``reach`` (m) behind the target along
    the approach direction (uniform azimuth for a vertical approach); the base yaw leaves
    joint 1 within ±``max_q1`` rad of facing the target.
    """
    a = np.asarray(rot, dtype=np.float64)[:, 2]
    ah = np.array([a[0], a[1]])
    d = rng.uniform(reach[0], reach[1], size=n)
    if np.linalg.norm(ah) > 1e-6:
        sign = rng.choice(np.array([1.0, -1.0]), size=n, p=[0.8, 0.2])
        theta = np.arctan2(ah[1], ah[0]) + np.where(sign > 0, 0.0, np.pi)
    else:
        theta = rng.uniform(-np.pi, np.pi, size=n)
    j1 = np.asarray(pos, dtype=np.float64)[:2] - d[:, None] * np.column_stack(
        [np.cos(theta), np.sin(theta)])
    yaw = (theta - rng.uniform(-max_q1, max_q1, size=n) + np.pi) % (2.0 * np.pi) - np.pi
    base = j1 - J1[0] * np.column_stack([np.cos(yaw), np.sin(yaw)])
    return np.column_stack([base, yaw])


def youbot_ik(pos: NDArray[np.float64], rot: NDArray[np.float64], rng: np.random.Generator,
              n_samples: int = 64) -> NDArray[np.float64] | None:
    """A whole-body configuration (8,) with the tcp at ``pos``, ``rot``, or None (unreachable).

    Tries ``n_samples`` base poses from :func:`sample_base_poses` and returns the first whose
    arm IK succeeds (seed A §III: configurations are sampled per grasp).
    """
    for base in sample_base_poses(pos, rot, rng, n_samples):
        q = arm_ik(pos, rot, base)
        if q is not None:
            return np.concatenate([base, q])
    return None


def grasp_configurations(pos: NDArray[np.float64], rot: NDArray[np.float64],
                         rng: np.random.Generator, n_samples: int = 64
                         ) -> NDArray[np.float64]:
    """(k, 8) every valid configuration among ``n_samples`` base samples (k may be 0)."""
    out = []
    for base in sample_base_poses(pos, rot, rng, n_samples):
        q = arm_ik(pos, rot, base)
        if q is not None:
            out.append(np.concatenate([base, q]))
    return np.array(out).reshape(-1, 8)
