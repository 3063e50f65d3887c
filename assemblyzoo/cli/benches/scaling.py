"""``assemblyzoo bench scaling``: its options, ``--json`` and progress switches over
``training/experiments/scaling_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_json_option,
    finish,
    non_negative_float,
    positive_float,
    positive_int,
    progress_enabled,
    refuse_option,
    seed_int,
)
from assemblyzoo.errors import CheckFailed
from assemblyzoo.training.experiments import scaling_bench as lib


def _problems(text: str) -> list[str]:
    """``--problems``: comma-separated task names, each checked (argparse type)."""
    from assemblyzoo.envs.chair.tasks import task_by_name

    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected comma-separated stairs-N / grid-N, got "
                                         f"{text!r}")
    for name in names:
        try:
            task_by_name(name)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return names


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--problems", type=_problems, default=None,
                        help="comma-separated stairs-N / grid-N (default: "
                             f"{','.join(lib.DEFAULT_PROBLEMS)}; not with --family)")
    parser.add_argument("--runs", type=positive_int, default=10, help="Alg. 1 runs per problem")
    parser.add_argument("--seed", type=seed_int, default=0, help="first planner seed")
    parser.add_argument("--time-limit", type=positive_float, default=60.0,
                        help="wall-clock cap of one Alg. 1 run (s)")
    parser.add_argument("--naive-limit", type=non_negative_float, default=60.0,
                        help="wall-clock limit of the naive CSP (s); 0 skips it")
    parser.add_argument("--cpsat-limit", type=non_negative_float, default=60.0,
                        help="CP-SAT time limit (s); 0 skips it")
    parser.add_argument("--budget", type=positive_int, default=10**9,
                        help="work budget per run")
    parser.add_argument("--no-cache", action="store_true", help="recompute the tables")
    parser.add_argument("--family", action="store_true",
                        help="the clutter difficulty family (envs/chair/difficulty.py, proven "
                             "optima) instead of --problems; the naive CSP under --time-limit")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    if args.family and args.problems is not None:
        refuse_option("--problems", "does not apply with --family (the family is its own set "
                      "of problems)", hint="drop one of them")
    names = list(lib.DEFAULT_PROBLEMS) if args.problems is None else args.problems
    params = lib.ScalingBenchArgs(
        problems=tuple(names), runs=args.runs, seed=args.seed, time_limit=args.time_limit,
        naive_limit=args.naive_limit, cpsat_limit=args.cpsat_limit, budget=args.budget,
        no_cache=args.no_cache, family=args.family)
    result = lib.run_benchmark(params, progress_enabled(args))
    status = finish(args, result, lib.format_table)
    if result["below_optimum"]:  # the bench's own check: no planner beats a proven optimum
        raise CheckFailed(f"{result['below_optimum']} Alg. 1 reports have fewer regrasps than "
                          "a proven optimum (a planner or checker bug)")
    return status
