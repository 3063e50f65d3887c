"""``assemblyzoo bench scenes``: its options, ``--json`` and progress switches over
``training/experiments/scenes_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import add_json_option, finish, int_in, positive_int, seed_int
from assemblyzoo.training.experiments import scenes_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=positive_int, default=200,
                        help="timed calls per figure")
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the random poses")
    parser.add_argument("--coa", type=int_in(1, 5), default=1,
                        help="condition of assembly (1..5)")
    parser.add_argument("--no-render", action="store_true", help="skip the render timing")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    result = lib.run_benchmark(lib.ScenesBenchArgs(repeats=args.repeats, seed=args.seed,
                                                   coa=args.coa, render=not args.no_render))
    return finish(args, result, lib.format_table)
