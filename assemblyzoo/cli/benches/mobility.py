"""``assemblyzoo bench mobility``: its options, ``--json`` and progress switches over
``training/experiments/mobility_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_json_option,
    fraction,
    non_negative_int,
    positive_int,
    profile_sets,
    progress_enabled,
    write_json,
)
from assemblyzoo.training.experiments import mobility_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profiles", type=profile_sets, default="ch4-1,ch4-2,ch4-3,ch4-4,ch4-5",
                        help="comma-separated failure profile sets")
    parser.add_argument("--cases", type=positive_int, default=300,
                        help="cases per profile (thesis 300)")
    parser.add_argument("--bottom", type=fraction, default=0.15,
                        help="share re-planned (the lowest efficiencies)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the failure instances")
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
    result = lib.run_benchmark(profiles, args.cases, args.seed, coas, args.bottom,
                               args.increments, args.events, progress_enabled(args), args.plots,
                               args.reach_map)
    if not args.quiet and args.json != "-":
        print(lib.format_table(result))
    write_json(result, args.json)
    return 0
