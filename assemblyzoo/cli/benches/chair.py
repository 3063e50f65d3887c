"""``assemblyzoo bench chair``: its options, ``--json`` and progress switches over
``training/experiments/chair_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_json_option,
    finish,
    positive_float,
    positive_int,
    progress_enabled,
    seed_int,
)
from assemblyzoo.training.experiments import chair_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs", type=positive_int, default=20,
                        help="Alg. 1 runs (planner seeds)")
    parser.add_argument("--seed", type=seed_int, default=0, help="first planner seed")
    parser.add_argument("--budget", type=positive_int, default=2_000_000,
                        help="work budget per run (assignments + min-conflicts steps)")
    parser.add_argument("--time-limit", type=positive_float, default=60.0,
                        help="wall-clock cap per run (s)")
    parser.add_argument("--method", choices=("min-conflicts", "backtracking"),
                        default="min-conflicts", help="local search of Alg. 1 line 9")
    parser.add_argument("--sampling-seed", type=int, default=0,
                        help="seed of the grasp / base sampling (the problem instance)")
    parser.add_argument("--no-cache", action="store_true", help="recompute the tables")
    parser.add_argument("--plot", default="runs/chair_fig5.png", help="Fig. 5 plot (PNG)")
    parser.add_argument("--repeats", type=positive_int, default=5,
                        help="timing repeats of the per-operation solver comparison")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    params = lib.ChairBenchArgs(
        runs=args.runs, seed=args.seed, budget=args.budget, time_limit=args.time_limit,
        method=args.method, sampling_seed=args.sampling_seed, no_cache=args.no_cache,
        plot=args.plot, repeats=args.repeats)
    result = lib.run_benchmark(params, progress_enabled(args))
    return finish(args, result, lib.format_table)
