"""IRB-120 kinematics: vectorised forward and analytic inverse kinematics, reach map.

Kinematics of docs/scenes.md#irb-120 (the IRB-120 asset, assets/robots/irb120/irb120.xml): joint
origins (0,0,0), (0,0,0.290), (0,0,0.270), (0,0,0.070), (0.302,0,0), (0.072,0,0), axes z, y, y, x,
y, x, so joints 4-6 form a spherical wrist centred on joint 5. The inverse kinematics is closed
form: joint 1 from the wrist centre's azimuth (front or back), joints 2-3 from the planar
two-link triangle (elbow up or down), joints 4-6 from an X-Y-X Euler decomposition (wrist flip),
8 candidates per target; the valid candidate nearest to a reference configuration wins.
Poses are those of the ``tcp`` site (drill tip): its z axis is the tool axis. Lengths in m,
angles in rad, all in the robot base frame unless a base pose is given.

The reach map (seed B §3.4: which holes each robot can drill, drill normal to the skin) is
what the schedulers may use instead of the planar reach disc of docs/wing-cell.md#robots.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

D1, A2, D3 = 0.290, 0.270, 0.070  # shoulder height, upper arm, elbow offset (m)
A3, D6 = 0.302, 0.072  # forearm to wrist centre, wrist centre to flange (m)
TOOL_LENGTH = 0.085  # flange to drill tip, the tcp site (m)
#: Joint limits (rad), docs/scenes.md#irb-120.
LOWER = np.deg2rad([-165.0, -110.0, -110.0, -160.0, -120.0, -400.0])
UPPER = np.deg2rad([165.0, 110.0, 70.0, 160.0, 120.0, 400.0])
#: Reference configuration the IK stays near: the drill pointing down in front of the base.
HOME = np.array([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0])

_FOREARM = np.hypot(A3, D3)
_PHI = np.arctan2(A3, D3)
# tcp site frame = link-6 frame rotated by +90 deg about y (site z = link-6 x).
_RY90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
# link vectors of fk (constants)
_V_A2, _V_D3 = np.array([0.0, 0.0, A2]), np.array([0.0, 0.0, D3])
_V_A3, _V_TCP = np.array([A3, 0.0, 0.0]), np.array([D6 + TOOL_LENGTH, 0.0, 0.0])


def _rot(axis: str, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3, 3) rotations about ``axis`` by angles ``q`` (N,).

    Filled into a (3, 3, N) buffer and returned as its (N, 3, 3) view: the memory layout the
    matrix products below have always seen (``np.array`` of the nested entries, then
    ``np.moveaxis``), so their results stay the same bit for bit.
    """
    c, s = np.cos(q), np.sin(q)
    m = np.zeros((3, 3, *c.shape), dtype=c.dtype)
    if axis == "x":
        m[0, 0] = 1.0
        m[1, 1], m[1, 2], m[2, 1], m[2, 2] = c, -s, s, c
    elif axis == "y":
        m[1, 1] = 1.0
        m[0, 0], m[0, 2], m[2, 0], m[2, 2] = c, s, -s, c
    else:
        m[2, 2] = 1.0
        m[0, 0], m[0, 1], m[1, 0], m[1, 1] = c, -s, s, c
    return m.transpose(*range(2, m.ndim), 0, 1)  # np.moveaxis(m, (0, 1), (-2, -1))


def fk(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """tcp pose for joint angles ``q`` (N, 6) or (6,): positions (N, 3), rotations (N, 3, 3)."""
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    r1, r2, r3 = _rot("z", q[:, 0]), _rot("y", q[:, 1]), _rot("y", q[:, 2])
    r4, r5, r6 = _rot("x", q[:, 3]), _rot("y", q[:, 4]), _rot("x", q[:, 5])
    p = np.zeros((len(q), 3))
    p[:, 2] = D1
    r = r1 @ r2
    p = p + r @ _V_A2
    r = r @ r3
    p = p + r @ _V_D3
    r = r @ r4
    p = p + r @ _V_A3
    r = r @ r5
    p = p + r @ _V_TCP
    r = r @ r6
    return p, r @ _RY90


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def ik_candidates(pos: NDArray[np.float64], rot: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """All 8 closed-form solutions: q (N, 8, 6) and a validity mask (N, 8).

    A candidate is valid when its triangle exists and it respects the joint limits; joints 4
    and 6 are taken in (-180°, 180°] (joint 6's ±400° allows more turns, never needed here).
    """
    pos = np.atleast_2d(np.asarray(pos, dtype=np.float64))
    rot = np.asarray(rot, dtype=np.float64).reshape(-1, 3, 3)
    n = len(pos)
    r6 = rot @ _RY90.T
    wc = pos - (D6 + TOOL_LENGTH) * r6[:, :, 0]
    rho = np.hypot(wc[:, 0], wc[:, 1])
    az = np.arctan2(wc[:, 1], wc[:, 0])
    h = wc[:, 2] - D1
    q = np.zeros((n, 8, 6))
    ok = np.zeros((n, 8), dtype=bool)
    k = 0
    # Every value below is computed by the same numpy operations on the same operands as the
    # plain per-candidate formulas (bit for bit); those shared by two candidates are computed
    # once, and the wrist-singular branch only where a target is singular.
    for front in (True, False):
        q1 = az if front else _wrap(az + np.pi)
        r = rho if front else -rho
        c = (r**2 + h**2 - A2**2 - _FOREARM**2) / (2.0 * A2 * _FOREARM)
        tri = np.abs(c) <= 1.0 + 1e-12
        c = np.clip(c, -1.0, 1.0)
        rz1 = _rot("z", q1)
        t_hr = np.arctan2(h, r)
        acos_c = np.arccos(c)
        for elbow in (1.0, -1.0):
            q3 = _wrap(elbow * acos_c - _PHI)
            c3, s3 = np.cos(q3), np.sin(q3)
            ux = c3 * A3 + s3 * D3
            uz = -s3 * A3 + c3 * D3
            q2 = _wrap(np.arctan2(A2 + uz, ux) - t_hr)
            r03 = rz1 @ _rot("y", q2 + q3)
            m = np.swapaxes(r03, 1, 2) @ r6
            # X-Y-X Euler angles of m = Rx(q4) Ry(q5) Rx(q6); b from atan2 stays accurate
            # near the wrist singularity q5 = 0, where q4 = 0 is taken and Ry(q5) Rx(q6)
            # is read off exactly (the neglected entry m[1, 0] is below 1e-6).
            m00, m01, m02 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
            m10, m11, m12, m20 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 2, 0]
            b = np.arctan2(np.hypot(m10, m20), m00)
            sing = b < 1e-6
            any_sing = bool(sing.any())
            if any_sing:
                q5_sing = np.arctan2(-m20, m00)
                q6_sing = np.arctan2(-m12, m11)
            for flip in (1.0, -1.0):
                s = flip  # sign of sin(q5): atan2 of the entries divided by it
                q5 = flip * b
                q4 = np.arctan2(s * m10, -s * m20)
                q6 = np.arctan2(s * m01, s * m02)
                if any_sing:
                    q5 = np.where(sing, q5_sing, q5)
                    q4 = np.where(sing, 0.0, q4)
                    q6 = np.where(sing, q6_sing, q6)
                qk = q[:, k]
                qk[:, 0], qk[:, 1], qk[:, 2] = q1, q2, q3
                qk[:, 3], qk[:, 4], qk[:, 5] = q4, q5, q6
                ok[:, k] = tri
                k += 1
    within = np.all((q >= LOWER - 1e-9) & (q <= UPPER + 1e-9), axis=2)
    return q, ok & within


def ik(pos: NDArray[np.float64], rot: NDArray[np.float64],
       q_ref: NDArray[np.float64] | None = None, tol: float = 1e-6
       ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Inverse kinematics of the tcp pose(s): q (N, 6) and reachable (N,).

    Unreachable targets are reported as ``False`` (their q rows are NaN), never as a wrong
    pose: every returned solution is re-checked by :func:`fk` to within ``tol`` (m, rad).
    """
    pos = np.atleast_2d(np.asarray(pos, dtype=np.float64))
    rot = np.asarray(rot, dtype=np.float64).reshape(-1, 3, 3)
    ref = HOME if q_ref is None else np.asarray(q_ref, dtype=np.float64)
    cand, ok = ik_candidates(pos, rot)
    n = len(pos)
    p, r = fk(cand.reshape(-1, 6))
    perr = np.linalg.norm(p.reshape(n, 8, 3) - pos[:, None], axis=2)
    rerr = np.linalg.norm(r.reshape(n, 8, 3, 3) - rot[:, None], axis=(2, 3))
    ok = ok & (perr < tol) & (rerr < tol)
    cost = np.where(ok, np.sum((cand - ref) ** 2, axis=2), np.inf)
    best = np.argmin(cost, axis=1)
    q = cand[np.arange(n), best]
    reachable = ok[np.arange(n), best]
    q[~reachable] = np.nan
    return q, reachable


def drill_down_rotation(azimuth: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3, 3) tcp rotations with the tool axis straight down (-z) and x along ``azimuth``."""
    az = np.atleast_1d(np.asarray(azimuth, dtype=np.float64))
    c, s = np.cos(az), np.sin(az)
    z = np.zeros_like(az)
    x_axis = np.stack([c, s, z], axis=1)
    z_axis = np.tile([0.0, 0.0, -1.0], (len(az), 1))
    y_axis = np.cross(z_axis, x_axis)
    return np.stack([x_axis, y_axis, z_axis], axis=2)


def to_base_frame(points: NDArray[np.float64], base_pos: NDArray[np.float64],
                  base_yaw: float) -> NDArray[np.float64]:
    """World points (N, 3) into the frame of a base at ``base_pos`` (3,) with ``base_yaw``."""
    c, s = np.cos(base_yaw), np.sin(base_yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (np.asarray(points, dtype=np.float64) - base_pos) @ rz


def drill_ik(holes: NDArray[np.float64], base_pos: NDArray[np.float64], base_yaw: float,
             standoff: float = 0.0, q_ref: NDArray[np.float64] | None = None
             ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """IK with the drill tip ``standoff`` m above each world hole (N, 3), tool axis down."""
    local = to_base_frame(holes, base_pos, base_yaw)
    local[:, 2] += standoff
    rot = drill_down_rotation(np.arctan2(local[:, 1], local[:, 0]))
    return ik(local, rot, q_ref)


def reach_map(holes: NDArray[np.float64], bases: NDArray[np.float64],
              yaws: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(R, N): robot ``k`` (base (3,) in ``bases``, yaw in ``yaws``) drills hole ``j`` (world m).

    Seed B §3.4: a hole is reachable when the drill can stand normal to the skin (tool axis
    down) with its tip on the hole, within the joint limits of docs/scenes.md#irb-120.
    """
    return np.stack([drill_ik(holes, b, float(y))[1] for b, y in zip(bases, yaws, strict=True)])
