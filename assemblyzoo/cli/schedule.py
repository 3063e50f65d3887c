"""``assemblyzoo schedule wing``: write one wing schedule file (docs/formats.md#schedule-file).

The file's format is documented in ``envs/wing/export.py`` (``assemblyzoo.wing_schedule/3``):
each robot's intervals cover [0, makespan]; the cell's holes name their elements (the 3D scene
of ``verify`` and ``render``); ``model`` says which stages model tool changes and
``metrics.leftover`` gives every method's leftover stage on one tool model; strict JSON, null
where a metric is undefined. Options that do not apply to ``--method`` or to ``--cell-file``
are errors (docs/cli.md#error-contract).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from assemblyzoo.cli.common import (
    check_output_file,
    int_in,
    positive_float,
    profile_set,
    refuse_option,
    rung_arg,
    seed_int,
)
from assemblyzoo.errors import UsageError

DEFAULT_HEURISTIC = 27  # --heuristic of --method spia
DEFAULT_TIME_LIMIT = 30.0  # s, --time-limit of --method optimum


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cell", choices=["wing"], help="the cell to schedule")
    parser.add_argument("--coa", type=int_in(1, 5), default=None,
                        help="condition of assembly 1..5 of the mock wing (default 1; not with "
                             "--cell-file)")
    parser.add_argument("--cell-file", default=None,
                        help="a custom wing cell JSON file instead of the mock wing")
    parser.add_argument("--rung", type=rung_arg, default=None, metavar="S|M|L|XL|pairs=P",
                        help="a size-ladder rung's wing instead of the mock wing (S, the "
                             "default, is the mock wing; docs/wing-cell.md#size-ladder)")
    parser.add_argument("--profile", type=profile_set, default="ch4-1",
                        help="failure profile set")
    parser.add_argument("--seed", type=seed_int, default=0,
                        help="seed of the failure instance (which robots fail, and when)")
    parser.add_argument("--method", default="two-stage",
                        choices=["two-stage", "no-optimisation", "greedy", "spia", "rollout",
                                 "optimum"],
                        help="the scheduler of the leftover stage (seed B Ch. 3-5; rollout "
                             "and optimum: issue 14)")
    parser.add_argument("--heuristic", type=int_in(0, 31), default=None,
                        help=f"SPIA heuristic id 0..31 (only with --method spia; default "
                             f"{DEFAULT_HEURISTIC})")
    parser.add_argument("--base", type=int, default=None,
                        help="the rollout's base heuristic id 0..31 (with --method rollout; "
                             "default: the SBS of --profile's default training cases, "
                             "computed and printed: training/single_best.py)")
    parser.add_argument("--time-limit", type=positive_float, default=None,
                        help=f"wall-clock seconds for the exact leftover oracle (only with "
                             f"--method optimum; default {DEFAULT_TIME_LIMIT:g})")
    parser.add_argument("--out", required=True, help="the schedule file to write (JSON)")


def default_base(profile: str, coa: int, cell_file: str | None, rung: str = "S") -> int:
    """``--base``'s default: the SBS of ``profile``'s default training cases on ``rung``
    (``training/single_best.py``), printed with why (which cases it was chosen on)."""
    from assemblyzoo.training.single_best import DEFAULT_CASES, default_note, single_best

    d = DEFAULT_CASES
    sbs = single_best(profile, type(d)(d.seed, d.first_case, d.n_cases, rung))
    where = "" if coa == 1 and not cell_file else (
        "; chosen on the mock wing at COA 1, the cell of every training case")
    print(f"rollout base: {default_note(sbs)}{where}")
    return sbs.heuristic


def check_options(args: argparse.Namespace) -> None:
    """Options that do not apply are errors, and the output path is checked, before any work
    (docs/cli.md#error-contract); then the defaults of the options that apply are set."""
    if args.coa is not None and args.cell_file:
        refuse_option("--coa", "does not apply with --cell-file: the cell file is the cell",
                      hint="drop --coa")
    if args.rung not in (None, "S"):
        for option, value in (("--coa", args.coa), ("--cell-file", args.cell_file)):
            if value is not None:
                refuse_option(option, f"does not apply with --rung {args.rung}: the rung is "
                                      f"the cell", hint=f"drop {option}")
    if args.heuristic is not None and args.method != "spia":
        refuse_option("--heuristic", f"applies to --method spia, not {args.method}")
    if args.time_limit is not None and args.method != "optimum":
        refuse_option("--time-limit", f"applies to --method optimum, not {args.method}")
    check_output_file(args.out, "--out")
    if args.coa is None and not args.cell_file and args.rung in (None, "S"):
        args.coa = 1
    if args.heuristic is None and args.method == "spia":
        args.heuristic = DEFAULT_HEURISTIC
    if args.time_limit is None and args.method == "optimum":
        args.time_limit = DEFAULT_TIME_LIMIT


def run(args: argparse.Namespace) -> int:
    check_options(args)
    import numpy as np

    from assemblyzoo.envs.wing.export import schedule_to_dict
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import run_case, run_optimum, run_rollout, run_spia
    from assemblyzoo.envs.wing.spia_case import DEFAULT_START_TOOL, ch5_plan_params
    from assemblyzoo.envs.wing.two_stage import nominal_plan

    if args.base is not None:  # before any work (docs/cli.md#error-contract)
        if args.method != "rollout":
            raise UsageError(f"--base applies to --method rollout, not {args.method}")
        if not 0 <= args.base < 32:
            raise UsageError(f"--base must be in 0..31, got {args.base}")
    if args.cell_file:
        from assemblyzoo.envs.wing.custom_cell import load_cell

        cell = load_cell(args.cell_file)
    elif args.rung not in (None, "S"):
        from assemblyzoo.envs.wing.ladder import rung_wing_cell

        cell = rung_wing_cell(args.rung)
    else:
        cell = wing_cell(args.coa)
    # the Ch. 5 methods schedule the Ch. 5 cases' leftovers, on their own plan (issue 25)
    ch5 = args.method in ("spia", "rollout", "optimum")
    plan = nominal_plan(cell, ch5_plan_params() if ch5 else None)
    # one Generator draws the failures, then the Ch. 5 start tools: the case of generate_case
    rng = np.random.default_rng(args.seed)
    failures = sample_failures(args.profile, cell.n_robots, rng)
    if args.method == "spia":
        sched = run_spia(plan, failures, args.heuristic, DEFAULT_START_TOOL, rng)
    elif args.method == "rollout":
        if args.base is None:
            args.base = default_base(args.profile, args.coa or 1, args.cell_file,
                                     args.rung or "S")
        sched = run_rollout(plan, failures, args.base, DEFAULT_START_TOOL, rng)
    elif args.method == "optimum":
        sched = run_optimum(plan, failures, args.time_limit, start_tool=DEFAULT_START_TOOL,
                            rng=rng)
    else:
        sched = run_case(plan, failures, args.method)
    doc = schedule_to_dict(plan, sched, {"coa": args.coa,
                                         **({"rung": args.rung} if args.rung else {}),
                                         "profile": args.profile, "seed": args.seed,
                                         **({"start_tool": DEFAULT_START_TOOL} if ch5 else {}),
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
