"""``assemblyzoo bench mobility``: its options, ``--json`` and progress switches over
``training/experiments/mobility_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_json_option,
    finish,
    fraction,
    non_negative_int,
    positive_int,
    profile_sets,
    progress_enabled,
    seed_int,
)
from assemblyzoo.training.experiments import mobility_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profiles", type=profile_sets, default="ch4-1,ch4-2,ch4-3,ch4-4,ch4-5",
                        help="comma-separated failure profile sets")
    parser.add_argument("--cases", type=positive_int, default=300,
                        help="cases per profile (thesis 300)")
    parser.add_argument("--bottom", type=fraction, default=0.15,
                        help="share re-planned (the lowest efficiencies)")
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the failure instances")
    parser.add_argument("--all-coas", action="store_true", help="run COAs 1-5 (default COA 1)")
    parser.add_argument("--increments", type=non_negative_int, default=5,
                        help="placement candidates each way of nominal (thesis 5)")
    parser.add_argument("--events", type=positive_int, default=3,
                        help="events of the iterated runs")
    parser.add_argument("--reach-map", action="store_true",
                        help="ability from the MuJoCo reach map instead of the reach disc")
    parser.add_argument("--plots", default="runs/mobility", help="folder for the figures, "
                        "'' for none")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    profiles = args.profiles if isinstance(args.profiles, list) else profile_sets(args.profiles)
    coas = [1, 2, 3, 4, 5] if args.all_coas else [1]
    params = lib.MobilityBenchArgs(
        profiles=tuple(profiles), cases=args.cases, seed=args.seed, coas=tuple(coas),
        bottom=args.bottom, increments=args.increments, events=args.events, plots=args.plots,
        reach_map=args.reach_map)
    result = lib.run_benchmark(params, progress_enabled(args))
    return finish(args, result, lib.format_table)
