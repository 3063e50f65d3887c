"""``assemblyzoo schedule wing``: write one wing schedule file (docs/formats.md#schedule-file).

The file's format is documented in ``envs/wing/export.py`` (``assemblyzoo.wing_schedule/2``):
each robot's intervals cover [0, makespan]; strict JSON, null where a metric is undefined.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from assemblyzoo.errors import UsageError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cell", choices=["wing"], help="the cell to schedule")
    parser.add_argument("--coa", type=int, default=1, help="condition of assembly, 1..5")
    parser.add_argument("--cell-file", default=None,
                        help="a custom wing cell JSON file instead of the mock wing")
    parser.add_argument("--profile", default="ch4-1", help="failure profile set")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the failure instance (which robots fail, and when)")
    parser.add_argument("--method", default="two-stage",
                        choices=["two-stage", "no-optimisation", "greedy", "spia", "rollout",
                                 "optimum"],
                        help="the scheduler of the leftover stage (seed B Ch. 3-5; rollout "
                             "and optimum: issue 14)")
    parser.add_argument("--heuristic", type=int, default=27,
                        help="SPIA heuristic id 0..31 (with --method spia)")
    parser.add_argument("--base", type=int, default=5,
                        help="the rollout's base heuristic id 0..31 (with --method rollout; "
                             "default %(default)s, the SBS of ch5-1)")
    parser.add_argument("--time-limit", type=float, default=30.0,
                        help="wall-clock seconds for the exact leftover oracle (with --method "
                             "optimum)")
    parser.add_argument("--out", required=True, help="the schedule file to write (JSON)")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from assemblyzoo.envs.wing.export import schedule_to_dict
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import run_case, run_optimum, run_rollout, run_spia
    from assemblyzoo.envs.wing.two_stage import nominal_plan

    if args.cell_file:
        from assemblyzoo.envs.wing.custom_cell import load_cell

        cell = load_cell(args.cell_file)
    else:
        cell = wing_cell(args.coa)
    plan = nominal_plan(cell)
    failures = sample_failures(args.profile, cell.n_robots, np.random.default_rng(args.seed))
    if args.method == "spia":
        if not 0 <= args.heuristic < 32:
            raise UsageError(f"--heuristic must be in 0..31, got {args.heuristic}")
        sched = run_spia(plan, failures, args.heuristic)
    elif args.method == "rollout":
        if not 0 <= args.base < 32:
            raise UsageError(f"--base must be in 0..31, got {args.base}")
        sched = run_rollout(plan, failures, args.base)
    elif args.method == "optimum":
        if not args.time_limit > 0:
            raise UsageError(f"--time-limit must be positive, got {args.time_limit}")
        sched = run_optimum(plan, failures, args.time_limit)
    else:
        sched = run_case(plan, failures, args.method)
    doc = schedule_to_dict(plan, sched, {"coa": None if args.cell_file else args.coa,
                                         "profile": args.profile, "seed": args.seed,
                                         **({"heuristic": args.heuristic}
                                            if args.method == "spia" else {}),
                                         **({"time_limit": args.time_limit}
                                            if args.method == "optimum" else {}),
                                         **({"base_heuristic": args.base}
                                            if args.method == "rollout" else {})})
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    print(f"{args.method}: efficiency {sched.efficiency:.2%}, makespan {sched.makespan:.0f} s, "
          f"{len(doc['tasks'])} tasks -> {out}")
    return 0
