"""The 3D collision monitor of seed B Appendix A over an exported wing schedule (DESIGN §8).

Seed B's active collision avoidance (Appendix A.1.4) watched the robots' poses and checked
safety envelopes for intersection. Here a schedule is checked twice:

- the 2D separation rule of seed B §3.2.2 / §3.3.3 (centroid distance minus both radii, at
  least alpha * d_ee) over every pair of coincident intervals of two robots, exactly, by the
  file's own checker (``envs/wing/export.py``): an interval with a position occupies it, an
  ``idle`` robot standing at a hole included; null is out of the cell; a gap (a version-1
  file) is read as the robot staying where its previous interval left it;
- replayed in the MuJoCo cell under the same reading: at every interval start and midpoint
  each arm moves by IK to its current end-effector centre (drill normal to the skin, a small
  standoff) or parks when out, and the monitor records every contact and the minimum 3D
  distance between arms (m).

The ``assemblyzoo verify wing`` command reads such a file and reports this result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import combinations
from typing import Any

import numpy as np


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
    """``schedule`` with every robot's gaps filled as the checker reads them, and the 2D
    separation report of ``export.separation_report``. Raises ``CellSchemaError`` (a
    ``ScenarioError``) naming the field of a malformed schedule."""
    from assemblyzoo.envs.wing.export import robot_intervals, separation_report

    intervals, gaps = robot_intervals(schedule)
    doc = dict(schedule)
    doc["robots"] = [dict(r, timeline=ivs) for r, ivs in zip(schedule["robots"], intervals,
                                                              strict=True)]
    report = separation_report(doc, intervals)
    report["gaps"] = gaps
    return doc, report


def monitor_schedule(schedule: Mapping[str, Any], max_frames: int = 2000,
                     standoff: float = 0.005, progress: bool = False) -> dict[str, Any]:
    """Check ``schedule`` in 2D and replay it in 3D (see the module docstring); the
    JSON-ready keys of ``assemblyzoo verify wing``."""
    from assemblyzoo.envs.collision import CollisionQuery
    from assemblyzoo.envs.wing.scene import arm_targets_qpos
    from assemblyzoo.envs.wing.viewer import scene_for_schedule, targets_at

    doc, sep = explicit_schedule(schedule)
    scene = scene_for_schedule(doc)
    query = CollisionQuery(scene.model, scene.prefixes)
    times = check_times(doc, max_frames)
    contacts: list[dict[str, Any]] = []
    unreachable: list[dict[str, Any]] = []
    best = (np.inf, "", 0.0)
    iterator = times
    if progress:
        from tqdm import tqdm

        iterator = tqdm(times, desc="verify", unit="frame")
    for t in iterator:
        targets = targets_at(doc, scene.robots, float(t))
        qpos, reached = arm_targets_qpos(scene, targets, standoff)
        unreachable += [{"time": float(t), "robot": scene.robots[k]}
                        for k in np.flatnonzero(~reached)]
        for c in query.contacts(qpos):
            contacts.append({"time": float(t), "geom1": c.geom1, "geom2": c.geom2,
                             "robot1": c.owner1, "robot2": c.owner2, "dist": c.dist})
        for a, b in combinations(range(len(scene.robots)), 2):
            d, _, _ = query.min_distance(a, b, distmax=1.0)
            if d < best[0]:
                best = (d, f"{scene.robots[a]}-{scene.robots[b]}", float(t))
    min_sep = sep["min_separation"]
    return {
        "passed": sep["separation_violations"] == 0 and not contacts,
        "separation_violations": sep["separation_violations"],
        "violations": sep["violations"],
        "min_separation_2d_ft": float(min_sep) if math.isfinite(min_sep) else None,
        "alpha_d_ee_ft": sep["alpha_d_ee"],
        "gaps": sep["gaps"],
        "contacts": contacts,
        "min_distance_m": None if not np.isfinite(best[0]) else float(best[0]),
        "min_distance_pair": best[1],
        "min_distance_time": best[2],
        "frames_checked": int(len(times)),
        "unreachable": unreachable,
    }
