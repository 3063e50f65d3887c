"""The 3D collision monitor of seed B Appendix A over an exported wing schedule
(docs/formats.md#schedule-file).

Seed B's active collision avoidance (Appendix A.1.4) watched the robots' poses and checked
safety envelopes for intersection. Here a schedule is checked in this order:

- every check of the file's own checker (``envs/wing/export.check_schedule_dict``): each hole
  of the cell drilled exactly once, task references, service times, the 2D separation rule of
  seed B §3.2.2 / §3.3.3 (centroid distance minus both radii, at least alpha * d_ee) over every
  pair of coincident intervals of two robots, exactly, and tools. An interval with a position
  occupies it, an ``idle`` robot standing at a hole included; null is out of the cell; a gap
  (a version-1 file) is read as the robot staying where its previous interval left it;
- replayed in the MuJoCo scene of the file's own cell (``viewer.scene_for_schedule``: its
  robots, and from format 3 its holes' elements as the fixture) under the same reading: at
  every interval start and midpoint each arm moves by IK to its current end-effector centre
  (drill normal to the skin, a small standoff) or parks when out, and the monitor records
  every contact and the minimum 3D distance between arms (m);
- reach: every interval with a position, not only the frames checked, is solved by IK
  (``unreachable_intervals``); a target outside its arm's reach fails the check unless
  allowed. The planners' reach is the planar disc of docs/wing-cell.md#robots (12.7 ft), the
  arm's 3D reach 12.45 ft (docs/scenes.md#reach-map), so a schedule can put an end effector in
  the band between: a real finding of the check, not one of its tolerances.

The minimum distance (issue 17) is :class:`ArmDistance`: one compiled bounding-sphere bound
over every pair of arm geoms skips the pairs that cannot beat the smallest distance found so far,
and MuJoCo's ``mj_geomDistance`` measures the rest, so the result is that of the geom-by-geom
loop it replaces (:func:`_min_distance_reference`), which the tests keep as the reference.

The ``assemblyzoo verify wing`` command reads such a file and reports this result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import combinations
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

#: (distance m, "robot-robot", time s): the running minimum of the monitor; inf before any.
Best = tuple[float, str, float]

#: A pair is skipped only when its bound clears the running minimum (and 0) by this much (m),
#: far above mj_geomDistance's convex-solver tolerance.
BOUND_SLACK = 1e-3
#: at most this many unreachable intervals are listed (all are counted)
MAX_LISTED = 100


def check_times(schedule: Mapping[str, Any], max_frames: int) -> np.ndarray:
    """Every interval start and midpoint (s), sorted, at most ``max_frames`` of them."""
    ts = {float(iv["start"]) for r in schedule["robots"] for iv in r["timeline"]}
    ts |= {(float(iv["start"]) + float(iv["end"])) / 2 for r in schedule["robots"]
           for iv in r["timeline"]}
    times = np.array(sorted(ts))
    if len(times) > max_frames > 0:
        times = times[np.linspace(0, len(times) - 1, max_frames).round().astype(int)]
    return times


def explicit_schedule(schedule: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``schedule`` with every robot's gaps filled as the checker reads them, and the report of
    ``export.check_schedule_dict`` (coverage, task references, service times, separation,
    tools). Raises ``CellSchemaError`` (a ``ScenarioError``) naming the field of a malformed
    schedule."""
    from assemblyzoo.envs.wing.export import check_schedule_dict, robot_intervals

    report = check_schedule_dict(schedule)  # type: ignore[arg-type]
    intervals, _ = robot_intervals(schedule)
    doc = dict(schedule)
    doc["robots"] = [dict(r, timeline=ivs) for r, ivs in zip(schedule["robots"], intervals,
                                                              strict=True)]
    return doc, report


def unreachable_intervals(doc: Mapping[str, Any], scene: Any, standoff: float
                          ) -> list[dict[str, Any]]:
    """Every interval with a position that its robot's arm cannot reach in the scene (drill
    normal to the skin, tip ``standoff`` m above), every interval, not only the frames
    checked: robot, start, end, kind, task, x, y (ft) and ``distance_ft`` from the base. One
    batched IK per robot over its distinct targets (``kinematics.drill_ik``)."""
    from assemblyzoo.envs.wing import kinematics as kin
    from assemblyzoo.envs.wing.scene import feet_to_world

    by_name = {str(r["name"]): r["timeline"] for r in doc["robots"]}
    bases = {r.name: r.base for r in scene.cell.robots}
    out: list[dict[str, Any]] = []
    for k, name in enumerate(scene.robots):
        ivs = [iv for iv in by_name.get(name, []) if iv.get("x") is not None]
        distinct = sorted({(float(iv["x"]), float(iv["y"])) for iv in ivs})
        if not distinct:
            continue
        xy = np.array(distinct, dtype=np.float64)
        _, ok = kin.drill_ik(feet_to_world(xy[:, 0], xy[:, 1]), scene.base_pos[k].copy(),
                             float(scene.base_yaw[k]), standoff)
        far = {t for t, good in zip(distinct, ok.tolist(), strict=True) if not good}
        bx, by = bases[name]
        out += [{"robot": name, "start": float(iv["start"]), "end": float(iv["end"]),
                 "kind": iv["kind"], "task": iv.get("task"), "x": float(iv["x"]),
                 "y": float(iv["y"]),
                 "distance_ft": math.hypot(float(iv["x"]) - bx, float(iv["y"]) - by)}
                for iv in ivs if (float(iv["x"]), float(iv["y"])) in far]
    out.sort(key=lambda u: (u["start"], u["robot"]))
    return out


@numba.njit(cache=True, nogil=True)
def _close_pairs(xpos: NDArray[np.float64], g1: NDArray[np.int64], g2: NDArray[np.int64],
                 rsum: NDArray[np.float64], cut: float, out: NDArray[np.int64]) -> int:
    """Write into ``out`` the indices k of the geom pairs (g1[k], g2[k]) whose bounding spheres
    (radii summing to rsum[k], centres in ``xpos``) come closer than ``cut``; their count."""
    n = 0
    for k in range(g1.shape[0]):
        a, b = g1[k], g2[k]
        dx = xpos[a, 0] - xpos[b, 0]
        dy = xpos[a, 1] - xpos[b, 1]
        dz = xpos[a, 2] - xpos[b, 2]
        if math.sqrt(dx * dx + dy * dy + dz * dz) - rsum[k] < cut:
            out[n] = k
            n += 1
    return n


def _min_distance_reference(query: Any, robots: tuple[str, ...], t: float, best: Best,
                            distmax: float = 1.0) -> Best:
    """The running minimum ``best`` updated with this frame's arm-arm distances, pair by pair
    and geom by geom (``CollisionQuery.min_distance``): the reference of :class:`ArmDistance`.
    """
    for a, b in combinations(range(len(robots)), 2):
        d, _, _ = query.min_distance(a, b, distmax=distmax)
        if d < best[0]:
            best = (d, f"{robots[a]}-{robots[b]}", float(t))
    return best


class ArmDistance:
    """The running minimum distance between arms of :func:`_min_distance_reference`, fast.

    For a frame it bounds every arm-geom pair from below by the distance of the geoms'
    bounding spheres (MuJoCo's ``geom_rbound`` about ``geom_xpos``: the shapes lie inside, so
    their signed distance is at least the spheres'), in one compiled (numba) pass, and calls
    ``mj_geomDistance`` only on the pairs whose bound does not clear ``min(distmax, best)``
    (and zero) by :data:`BOUND_SLACK`. A skipped pair's distance is at least that minimum, so
    the reference's strict ``<`` updates give the same distance, pair and time.
    """

    def __init__(self, query: Any, robots: tuple[str, ...], distmax: float = 1.0) -> None:
        from assemblyzoo.envs.rendering import mujoco

        self._geom_distance = mujoco.mj_geomDistance
        self.query = query
        self.robots = tuple(robots)
        self.distmax = float(distmax)
        n = len(self.robots)
        geoms = [np.asarray(query.robot_geoms[i], dtype=np.int64) for i in range(n)]
        self.geoms = np.concatenate(geoms) if geoms else np.zeros(0, dtype=np.int64)
        self.rbound = query.model.geom_rbound[self.geoms].astype(np.float64)
        owner = np.repeat(np.arange(n), [len(g) for g in geoms])
        pair_index = np.full((n, n), -1, dtype=np.int64)
        self.pair_names: list[str] = []
        for p, (a, b) in enumerate(combinations(range(n), 2)):
            pair_index[a, b] = p
            self.pair_names.append(f"{self.robots[a]}-{self.robots[b]}")
        #: (G, G) the robot pair (index into ``pair_names``) of two arm geoms, -1 unless the
        #: first geom's robot comes before the second's (each pair once, as the reference).
        self.pair_of = pair_index[owner[:, None], owner[None, :]]
        ii, jj = np.nonzero(self.pair_of >= 0)
        # the same pairs flat, for the compiled bound: geom ids, radius sums, robot pair
        self._g1, self._g2 = self.geoms[ii], self.geoms[jj]
        self._rsum = self.rbound[ii] + self.rbound[jj]
        self._pair = self.pair_of[ii, jj].tolist()
        self._g1_list, self._g2_list = self._g1.tolist(), self._g2.tolist()
        self._out = np.zeros(len(ii), dtype=np.int64)

    def bounds(self, geom_xpos: NDArray[np.float64]) -> NDArray[np.float64]:
        """(G, G) lower bounds (m) of the signed distance of every two arm geoms, in numpy
        (:meth:`update` evaluates the entries with ``pair_of >= 0`` compiled)."""
        pos = geom_xpos[self.geoms]
        diff = pos[:, None, :] - pos[None, :, :]
        return (np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
                - self.rbound[:, None] - self.rbound[None, :])

    def update(self, t: float, best: Best) -> Best:
        """``best`` updated with the frame in ``query.data`` (its geom poses computed).

        Candidates are chosen once per frame against the frame's starting minimum (the
        minimum only falls, so none is missed); each robot pair's distance is then
        ``min(distmax, its candidates' distances)`` and the pairs update ``best`` in the
        reference's order.
        """
        model, data, distmax = self.query.model, self.query.data, self.distmax
        cut = max(min(distmax, best[0]), 0.0) + BOUND_SLACK
        n = _close_pairs(data.geom_xpos, self._g1, self._g2, self._rsum, cut, self._out)
        if n == 0 and best[0] <= distmax:
            return best  # no pair of geoms can come closer than the minimum so far
        d_min = [distmax] * len(self.pair_names)  # the reference's "at least distmax"
        g1, g2, pair = self._g1_list, self._g2_list, self._pair
        for k in self._out[:n].tolist():
            p = pair[k]
            d = self._geom_distance(model, data, g1[k], g2[k], distmax, None)
            if d < d_min[p]:
                d_min[p] = d
        for p, name in enumerate(self.pair_names):
            if d_min[p] < best[0]:
                best = (float(d_min[p]), name, float(t))
        return best


class FrameTargets:
    """Every frame's arm poses, computed up front: each robot's target at each frame time (the
    interval holding it, by ``searchsorted`` over the robot's sorted intervals: what
    ``viewer.targets_at`` finds interval by interval), and one IK per distinct target and
    robot (``scene.arm_targets_qpos`` solves the same target again at every frame). A
    timeline whose intervals are not sorted and disjoint is read by ``targets_at`` itself."""

    def __init__(self, doc: Mapping[str, Any], scene: Any, times: NDArray[np.float64],
                 standoff: float) -> None:
        from assemblyzoo.envs.wing import kinematics as kin
        from assemblyzoo.envs.wing.scene import PARK_Q, arm_targets_qpos, feet_to_world
        from assemblyzoo.envs.wing.viewer import targets_at

        self.home = scene.model.key("home").qpos.copy()
        self.slots = [scene.arm_qpos_indices(k) for k in range(len(scene.robots))]
        by_name = {str(r["name"]): r["timeline"] for r in doc["robots"]}
        fast = [self._targets(by_name.get(name), times) for name in scene.robots]
        targets: list[list[tuple[float, float] | None]] = [t for t in fast if t is not None]
        if len(targets) < len(fast):  # unsorted / overlapping / missing: the reader's way
            rows = [targets_at(doc, scene.robots, float(t)) for t in times]
            targets = [[row[k] for row in rows] for k in range(len(scene.robots))]
        self.q: list[list[NDArray[np.float64]]] = []
        self.ok: list[list[bool]] = []
        for k, per_frame in enumerate(targets):
            # one batched IK over the robot's distinct targets (row by row it gives the same
            # solutions to the bit: tests/test_render_speed_equivalence.py)
            distinct = sorted({t for t in per_frame if t is not None})
            row = {t: j for j, t in enumerate(distinct)}
            if distinct:
                xy = np.array(distinct, dtype=np.float64)
                sol, ok = kin.drill_ik(feet_to_world(xy[:, 0], xy[:, 1]),
                                       scene.base_pos[k].copy(), float(scene.base_yaw[k]),
                                       standoff)
            qs, oks = [], []
            for target in per_frame:
                if target is None:
                    qs.append(PARK_Q)
                    oks.append(True)
                else:
                    j = row[target]
                    qs.append(sol[j] if ok[j] else PARK_Q)
                    oks.append(bool(ok[j]))
            self.q.append(qs)
            self.ok.append(oks)
        self._rails: tuple[Any, ...] | None = None
        if getattr(scene, "rails", False):  # a rail moves the base with the qpos: per frame
            self._rails = (scene, targets, standoff, arm_targets_qpos)

    @staticmethod
    def _targets(timeline: Any, times: NDArray[np.float64]
                 ) -> list[tuple[float, float] | None] | None:
        if timeline is None:
            return None
        start = np.array([float(iv["start"]) for iv in timeline])
        end = np.array([float(iv["end"]) for iv in timeline])
        if len(start) and (np.any(np.diff(start) < 0) or np.any(end[:-1] > start[1:])):
            return None
        idx = np.searchsorted(start, times, side="right") - 1
        out: list[tuple[float, float] | None] = []
        for t, i in zip(times, idx, strict=True):
            iv = timeline[i] if i >= 0 and t < end[i] else None
            if iv is None or iv.get("x") is None or iv.get("y") is None:
                out.append(None)
            else:
                out.append((float(iv["x"]), float(iv["y"])))
        return out

    def qpos(self, i: int) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """(full-model qpos, reached per robot) of frame ``i`` (``arm_targets_qpos``'s)."""
        if self._rails is not None:
            scene, targets, standoff, arm_targets_qpos = self._rails
            return arm_targets_qpos(scene, [t[i] for t in targets], standoff)
        out = self.home.copy()
        for k, slot in enumerate(self.slots):
            out[slot] = self.q[k][i]
        return out, np.array([ok[i] for ok in self.ok], dtype=bool)


def _replay(doc: dict[str, Any], scene: Any, max_frames: int, standoff: float,
            progress: bool) -> dict[str, Any]:
    """The 3D replay of the module docstring: contacts, the minimum arm distance and the
    frames whose target an arm cannot reach."""
    from assemblyzoo.envs.collision import CollisionQuery

    query = CollisionQuery(scene.model, scene.prefixes)
    times = check_times(doc, max_frames)
    contacts: list[dict[str, Any]] = []
    unreachable: list[dict[str, Any]] = []
    best: Best = (np.inf, "", 0.0)
    distance = ArmDistance(query, scene.robots, distmax=1.0)
    iterator = times
    if progress:
        from assemblyzoo.progress import progress_bar

        iterator = progress_bar(times, desc="verify", unit="frames")
    frames = FrameTargets(doc, scene, times, standoff)
    for i, t in enumerate(iterator):
        qpos, reached = frames.qpos(i)
        unreachable += [{"time": float(t), "robot": scene.robots[k]}
                        for k in np.flatnonzero(~reached)]
        for c in query.contacts(qpos):
            contacts.append({"time": float(t), "geom1": c.geom1, "geom2": c.geom2,
                             "robot1": c.owner1, "robot2": c.owner2, "dist": c.dist})
        best = distance.update(float(t), best)  # query.contacts left the frame's geom poses
    return {"contacts": contacts,
            "min_distance_m": None if not np.isfinite(best[0]) else float(best[0]),
            "min_distance_pair": best[1], "min_distance_time": best[2],
            "frames_checked": int(len(times)), "unreachable": unreachable}


def _problems_3d(result: dict[str, Any], allow_unreachable: bool) -> list[str]:
    """One line per failed 3D check: contacts, then unreachable poses (unless allowed)."""
    out = []
    if result["contacts"]:
        c = result["contacts"][0]
        out.append(f"{len(result['contacts'])} 3D contacts; first: {c['geom1']} and "
                   f"{c['geom2']} at {c['time']:.0f} s")
    far = result["unreachable_intervals"]
    if far and not allow_unreachable:
        u = far[0]
        n = result["unreachable_count"]
        out.append(f"{n} interval{'s' if n > 1 else ''} put{'' if n > 1 else 's'} an end "
                   f"effector where its arm cannot reach; first: {u['robot']} at "
                   f"{u['start']:.0f} s, ({u['x']:.2f}, {u['y']:.2f}) ft, {u['distance_ft']:.2f} "
                   f"ft from its base (give --allow-unreachable to report them only)")
    return out


def monitor_schedule(schedule: Mapping[str, Any], max_frames: int = 2000,
                     standoff: float = 0.005, progress: bool = False,
                     allow_unreachable: bool = False) -> dict[str, Any]:
    """Check ``schedule`` in 2D (every check of ``export.check_schedule_dict``) and replay it
    in 3D in its own cell (see the module docstring); the JSON-ready keys of ``assemblyzoo
    verify wing``. ``passed``: no problem of the 2D checks, no contact and, unless
    ``allow_unreachable``, no interval whose target its arm cannot reach."""
    from assemblyzoo.envs.wing.viewer import scene_for_schedule

    doc, report = explicit_schedule(schedule)
    scene = scene_for_schedule(doc)
    far = unreachable_intervals(doc, scene, standoff)
    result: dict[str, Any] = {
        **{k: v for k, v in report.items() if k not in ("min_separation", "alpha_d_ee",
                                                        "passed", "problems")},
        "min_separation_2d_ft": (float(report["min_separation"])
                                 if math.isfinite(report["min_separation"]) else None),
        "alpha_d_ee_ft": report["alpha_d_ee"],
        **_replay(doc, scene, max_frames, standoff, progress),
        "unreachable_count": len(far), "unreachable_intervals": far[:MAX_LISTED],
        "allow_unreachable": bool(allow_unreachable),
    }
    result["problems"] = report["problems"] + _problems_3d(result, allow_unreachable)
    result["passed"] = not result["problems"]
    return result
