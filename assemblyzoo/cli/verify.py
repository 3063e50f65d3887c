"""``assemblyzoo verify wing FILE.json``: the 3D collision monitor of seed B Appendix A.

Seed B's active collision avoidance (Appendix A.1.4) watched the robots' poses and checked
safety envelopes for intersection. Here an exported wing schedule (DESIGN §8) is checked twice:

- the 2D separation rule of seed B §3.2.2 / §3.3.3 (centroid distance minus both radii, at
  least alpha * d_ee) over every pair of coincident intervals of two robots, exactly, by the
  file's own checker (``envs/wing/export.py``): an interval with a position occupies it, an
  ``idle`` robot standing at a hole included; null is out of the cell; a gap (a version-1
  file) is read as the robot staying where its previous interval left it;
- replayed in the MuJoCo cell under the same reading: at every interval start and midpoint
  each arm moves by IK to its current end-effector centre (drill normal to the skin, a small
  standoff) or parks when out, and the monitor records every contact and the minimum 3D
  distance between arms.

JSON keys: ``passed`` (no 2D violation and no 3D contact), ``separation_violations`` (the
number of violating interval pairs), ``violations`` (the first of them: robots, start, end,
separation_ft, kinds, tasks), ``min_separation_2d_ft`` (null when no two robots are ever in
the cell together), ``alpha_d_ee_ft``, ``gaps``, ``contacts``, ``min_distance_m``,
``min_distance_pair``, ``min_distance_time``, ``frames_checked``, ``unreachable``.
Exit status: 0 passed, 1 failed (``CheckFailed``), 2 unreadable or malformed file — missing,
not JSON, a NaN or infinite number, a missing field (``UsageError``).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from assemblyzoo.cli.common import add_json_option, progress_enabled, write_json
from assemblyzoo.errors import CheckFailed, ScenarioError, UsageError

HINT = "give a file written by `assemblyzoo schedule wing --out FILE.json`"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cell", choices=["wing"], help="the cell of the schedule")
    parser.add_argument("schedule", metavar="FILE.json", help="an exported wing schedule")
    parser.add_argument("--max-frames", type=int, default=2000,
                        help="check at most this many instants in 3D (evenly subsampled)")
    parser.add_argument("--standoff", type=float, default=0.005,
                        help="drill tip height above the hole while checking (m)")
    add_json_option(parser)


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
    """Check ``schedule`` in 2D and replay it in 3D (see module docstring)."""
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


def read_schedule(path: str) -> Any:
    """The JSON document at ``path``; ``UsageError`` when it is missing or not JSON."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise UsageError(f"{path}: cannot read the schedule: {err.strerror or err}",
                         hint=HINT) from err
    try:
        return json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise UsageError(f"{path}: cannot read the schedule: not valid JSON ({err})",
                         hint=HINT) from err


def verify(args: argparse.Namespace) -> dict[str, Any]:
    """Check the file of ``args``: raises ``UsageError`` for a bad file, ``CheckFailed`` after
    writing the result when the schedule breaks the separation rule or collides in 3D."""
    schedule = read_schedule(args.schedule)
    try:
        result = monitor_schedule(schedule, args.max_frames, args.standoff,
                                  progress_enabled(args))
    except ScenarioError as err:
        raise UsageError(f"{args.schedule}: {err}", hint=HINT) from err
    write_json(result, args.json)
    if not args.quiet and args.json != "-":
        print(f"{'passed' if result['passed'] else 'FAILED'}: "
              f"{result['separation_violations']} separation violations, min 2D separation "
              f"{result['min_separation_2d_ft']} ft (rule: >= {result['alpha_d_ee_ft']} ft); "
              f"frames checked: {result['frames_checked']}, contacts: "
              f"{len(result['contacts'])}, min arm distance: {result['min_distance_m']} m "
              f"({result['min_distance_pair']}), unreachable: {len(result['unreachable'])}")
    if not result["passed"]:
        first = result["violations"][0] if result["violations"] else None
        where = (f"; first: {first['robots'][0]} and {first['robots'][1]} "
                 f"{first['separation_ft']:.2f} ft apart at {first['start']:.0f} s"
                 if first else "")
        raise CheckFailed(f"{args.schedule}: {result['separation_violations']} separation "
                          f"violations (rule: >= {result['alpha_d_ee_ft']} ft), "
                          f"{len(result['contacts'])} 3D contacts{where}")
    return result


def run(args: argparse.Namespace) -> int:
    """``cli.main`` maps ``UsageError`` to exit 2 and ``CheckFailed`` to exit 1."""
    verify(args)
    return 0
