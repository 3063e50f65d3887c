"""``assemblyzoo plan chair|stairs-N|grid-N``: seed A Alg. 1 on a task, plan to JSON.

Builds (or loads from the cache) the grasp-planning CSP, runs the anytime planner (seed A
Alg. 1) with the given seed and work budget, and writes the plan of docs/formats.md#plan-file with
every operation's MJCF (:mod:`assemblyzoo.envs.chair.plan_export`).
"""

from __future__ import annotations

import argparse
import time

from assemblyzoo.cli.common import (
    add_json_option,
    check_output_file,
    positive_float,
    positive_int,
    progress_enabled,
    seed_int,
    write_json,
)
from assemblyzoo.errors import UsageError


def task_name(text: str) -> str:
    """An argparse type: ``chair``, ``stairs-N`` or ``grid-N`` (``grid-NxN``)."""
    from assemblyzoo.envs.chair.tasks import task_by_name

    try:
        task_by_name(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("task", type=task_name, help="chair, stairs-N or grid-N")
    parser.add_argument("--seed", type=seed_int, default=0, help="planner seed (Alg. 1 run)")
    parser.add_argument("--budget", type=positive_int, default=2_000_000,
                        help="work budget: assignments + min-conflicts steps")
    parser.add_argument("--time-limit", type=positive_float, default=None,
                        help="also stop after this many wall-clock seconds")
    parser.add_argument("--method", choices=("min-conflicts", "backtracking"),
                        default="min-conflicts", help="local search of Alg. 1 line 9")
    parser.add_argument("--sampling-seed", type=int, default=0,
                        help="seed of the grasp / base sampling (the problem instance)")
    parser.add_argument("--no-cache", action="store_true", help="recompute the tables")
    parser.add_argument("--out", default=None, help="plan file (default runs/plan-TASK-sS.json)")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from assemblyzoo.envs.chair.plan_export import export_plan
    from assemblyzoo.envs.chair.problem import build_problem, task_for
    from assemblyzoo.envs.chair.stairs_grid import scaling_params
    from assemblyzoo.planners.csp.anytime import anytime_regrasp

    task = task_for(args.task)
    out = args.out or f"runs/plan-{task.name}-s{args.seed}.json"
    check_output_file(out, suffixes=(".json",))
    problem = build_problem(task, scaling_params(args.task, args.sampling_seed),
                            use_cache=not args.no_cache, progress=progress_enabled(args))
    t0 = time.perf_counter()
    curve = []
    best = None
    def stop() -> bool:
        return args.time_limit is not None and time.perf_counter() - t0 > args.time_limit

    for report in anytime_regrasp(problem.csp, np.random.default_rng(args.seed),
                                  budget=args.budget, method=args.method, stop=stop):
        best = report
        curve.append({"regrasps": report.regrasps, "seconds": time.perf_counter() - t0,
                      "work": report.stats.work})
        if not args.quiet and args.json != "-":
            print(f"{curve[-1]['seconds']:8.3f} s  {report.regrasps:3d} regrasps  "
                  f"work {report.stats.work}")
    if best is None:
        raise UsageError(f"{args.task}: no plan within --budget {args.budget}",
                         hint="raise --budget or --time-limit")
    n_robots = len(task.robot_homes)
    summary = {"task": task.name, "seed": args.seed, "method": args.method,
               "budget": args.budget, "regrasps": best.regrasps,
               "transfers_total": len(problem.csp.transfers),
               "precompute_seconds": problem.precompute_seconds,
               "precompute_from_cache": problem.from_cache, "curve": curve,
               "stats": best.stats.as_dict()}
    plan = export_plan(problem, best.assignment, n_robots, {"planner": summary})
    write_json(plan, out)
    if not args.quiet and args.json != "-":
        print(f"{task.name}: {best.regrasps} of {len(problem.csp.transfers)} potential "
              f"regrasps left; plan written to {out}")
    write_json(summary | {"out": out}, args.json)
    return 0
