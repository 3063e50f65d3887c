"""``assemblyzoo verify wing FILE.json``: the 3D collision monitor of seed B Appendix A.

The file is checked by ``envs/wing/monitor.py`` (seed B Appendix A.1.4): the 2D separation
rule exactly, by the file's own checker, and a replay in the MuJoCo cell (see there for how
idle, out and gap intervals are read).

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
from pathlib import Path
from typing import Any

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
    from assemblyzoo.envs.wing.monitor import monitor_schedule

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
