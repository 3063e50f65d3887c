"""``assemblyzoo bench scale``: its options, ``--json`` and progress switches over
``training/experiments/scale_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    finish,
    int_in,
    on_backend,
    positive_int,
    profile_set,
    progress_enabled,
    seed_int,
)
from assemblyzoo.training.experiments import scale_bench as lib


def _sizes(text: str) -> list[tuple[int, float]]:
    """``--sizes``: ``scale_bench.parse_sizes``, every size checked (argparse type)."""
    from assemblyzoo.envs.wing.large_cell import LargeCellSpec

    try:
        sizes = lib.parse_sizes(text)
        for pairs, density in sizes:
            LargeCellSpec(pairs, density)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--sizes: ")) from None
    return sizes


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=_sizes, default=None,
                        help="comma-separated PAIRS:DENSITY sizes (default: the sweep in "
                             "training/scale.py, 2..16 robots, 1 100..20 000 holes)")
    parser.add_argument("--repeats", type=positive_int, default=5,
                        help="failure instances per size")
    parser.add_argument("--profile", type=profile_set, default="ch5-1",
                        help="failure profile set")
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the failure instances")
    parser.add_argument("--heuristic", type=int_in(0, 31), default=27,
                        help="SPIA heuristic id 0..31")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the sizes are timed: local processes or Ray tasks")
    parser.add_argument("--workers", type=positive_int, default=1,
                        help="local processes, or CPUs of a fresh local Ray cluster")
    add_address_option(parser)
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    sizes = args.sizes if isinstance(args.sizes, list) else lib.parse_sizes(args.sizes)
    params = lib.ScaleBenchArgs(sizes=tuple(sizes), repeats=args.repeats,
                                profile=args.profile, seed=args.seed,
                                heuristic_id=args.heuristic)
    result = on_backend(args, args.workers, lambda backend: lib.run_benchmark(
        params, progress_enabled(args), backend))
    return finish(args, result, lib.format_table)
