"""``assemblyzoo verify wing FILE.json``: the 3D collision monitor of seed B Appendix A.

The file is checked by ``envs/wing/monitor.py`` (seed B Appendix A.1.4), in this order: every
check of the file's own checker (``envs/wing/export.check_schedule_dict``: every hole drilled
exactly once, task references, service times, the 2D separation rule, tools), then a replay
in the MuJoCo scene of the file's own cell (``viewer.scene_for_schedule``): no contact, and
every end-effector target within its arm's reach unless ``--allow-unreachable``
(docs/formats.md#checking-a-schedule).

JSON keys: ``passed``, ``problems`` (one line per failed check, in check order),
``holes_missing``, ``holes_repeated``, ``holes_unknown``, ``unknown_tasks``,
``service_time_violations``, ``service_time_first``, ``separation_violations`` (the number of
violating interval pairs), ``violations`` (the first of them: robots, start, end,
separation_ft, kinds, tasks), ``min_separation_2d_ft`` (null when no two robots are ever in
the cell together), ``alpha_d_ee_ft``, ``tool_violations``, ``tool_first``, ``tool_model``,
``gaps``, ``contacts``, ``min_distance_m``, ``min_distance_pair``, ``min_distance_time``,
``frames_checked``, ``unreachable`` (the checked frames with an arm short of its target),
``unreachable_count`` and ``unreachable_intervals`` (every interval whose target its arm
cannot reach, the first 100 listed), ``allow_unreachable``.
Exit status: 0 passed, 1 failed (``CheckFailed`` naming the first problem), 2 unreadable or
malformed file — missing, not JSON, a NaN or infinite number, a missing field, a file whose
cell cannot be rebuilt in 3D (``UsageError``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from assemblyzoo.cli.common import add_json_option, positive_int, progress_enabled, write_json
from assemblyzoo.errors import CheckFailed, ScenarioError, UsageError

HINT = "give a file written by `assemblyzoo schedule wing --out FILE.json`"
#: m: the drill tip's height above the hole while checking; beyond a few cm the arm's reach,
#: not the schedule, decides what is reachable
MAX_STANDOFF = 0.05


def standoff_m(text: str) -> float:
    """An argparse type: the drill tip height above the hole (m), in [0, MAX_STANDOFF]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number (m), got {text!r}") from None
    if not (math.isfinite(value) and 0.0 <= value <= MAX_STANDOFF):
        raise argparse.ArgumentTypeError(f"must be in [0, {MAX_STANDOFF}] m, got {text}")
    return value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cell", choices=["wing"], help="the cell of the schedule")
    parser.add_argument("schedule", metavar="FILE.json", help="an exported wing schedule")
    parser.add_argument("--max-frames", type=positive_int, default=2000,
                        help="check at most this many instants in 3D (evenly subsampled)")
    parser.add_argument("--standoff", type=standoff_m, default=0.005,
                        help=f"drill tip height above the hole while checking, "
                             f"0..{MAX_STANDOFF} m")
    parser.add_argument("--allow-unreachable", action="store_true",
                        help="report end-effector targets outside their arm's reach without "
                             "failing the check")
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


def _summary(result: dict[str, Any]) -> str:
    """The one-line result that ``verify`` prints."""
    allowed = " (allowed)" if result["allow_unreachable"] and result["unreachable_count"] else ""
    return (f"{'passed' if result['passed'] else 'FAILED'}: "
            f"{len(result['problems'])} problems; {result['separation_violations']} separation "
            f"violations, min 2D separation {result['min_separation_2d_ft']} ft (rule: >= "
            f"{result['alpha_d_ee_ft']} ft); frames checked: {result['frames_checked']}, "
            f"contacts: {len(result['contacts'])}, min arm distance: {result['min_distance_m']}"
            f" m ({result['min_distance_pair']}), unreachable intervals: "
            f"{result['unreachable_count']}{allowed}")


def verify(args: argparse.Namespace) -> dict[str, Any]:
    """Check the file of ``args``: raises ``UsageError`` for a bad file, ``CheckFailed`` naming
    the first problem after writing the result when a check fails (module docstring)."""
    from assemblyzoo.envs.wing.monitor import monitor_schedule

    schedule = read_schedule(args.schedule)
    try:
        result = monitor_schedule(schedule, args.max_frames, args.standoff,
                                  progress_enabled(args), args.allow_unreachable)
    except ScenarioError as err:
        raise UsageError(f"{args.schedule}: {err}", hint=HINT) from err
    write_json(result, args.json)
    if not args.quiet and args.json != "-":
        print(_summary(result))
    problems = result["problems"]
    if problems:
        more = f" (and {len(problems) - 1} more problems)" if len(problems) > 1 else ""
        raise CheckFailed(f"{args.schedule}: {problems[0]}{more}")
    return result


def run(args: argparse.Namespace) -> int:
    """``cli.main`` maps ``UsageError`` to exit 2 and ``CheckFailed`` to exit 1."""
    verify(args)
    return 0
