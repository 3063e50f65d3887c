"""``assemblyzoo bench envs``: its options, ``--json`` and progress switches over
``training/experiments/envs_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import add_json_option, seed_int, write_json
from assemblyzoo.training.experiments import envs_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    d = lib.EnvsBenchArgs()
    parser.add_argument("--seconds", type=float, default=d.seconds,
                        help="wall time each env is timed for, in whole episodes "
                             "(default %(default)s s)")
    parser.add_argument("--episodes", type=int, default=d.min_episodes,
                        help="episodes each env plays at least (default %(default)s)")
    parser.add_argument("--seed", type=seed_int, default=d.seed,
                        help="seed of the first episode; episode i uses seed + i")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    params = lib.EnvsBenchArgs(seconds=args.seconds, min_episodes=args.episodes, seed=args.seed)
    result = lib.run_benchmark(params)
    if not args.quiet and args.json != "-":
        for k, v in result["steps_per_second"].items():
            print(f"{k:<36} {v:10.1f} steps/s ({result['steps'][k]} steps, "
                  f"{result['episodes'][k]} episodes, {result['timed_seconds'][k]:.1f} s)")
    write_json(result, args.json)
    return 0
