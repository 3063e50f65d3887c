"""``assemblyzoo bench spia``: its options, ``--json`` and progress switches over
``training/experiments/spia_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    finish,
    non_negative_int,
    on_backend,
    positive_int,
    progress_enabled,
    seed_int,
)
from assemblyzoo.columns import CH5_PROFILE_NAMES, DEFAULT_TOOL_LAYOUT, TOOL_LAYOUTS

#: ``envs/wing/spia_case.START_TOOL_RULES`` and its default, and the keys of its ``RELEGATION``
#: and their default, spelled here so that the parser imports no numpy stack (a test checks
#: that they agree)
START_TOOL_RULES = ("last-hole", "first-tool", "shared-draw", "draw")
DEFAULT_START_TOOL = "draw"
RELEGATIONS = ("off", "on")
DEFAULT_RELEGATION = "on"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", default="ch5-1", choices=CH5_PROFILE_NAMES,
                        help="failure profile set (seed B Table 5.1)")
    parser.add_argument("--cases", type=positive_int, default=1000, help="leftover cases")
    parser.add_argument("--seed", type=seed_int, default=0, help="dataset seed")
    parser.add_argument("--workers", type=positive_int, default=2,
                        help="worker processes, or CPUs of a fresh local Ray cluster")
    parser.add_argument("--timing-cases", type=positive_int, default=50,
                        help="cases timed with all 32 heuristics (at most --cases)")
    parser.add_argument("--tool-layout", default=DEFAULT_TOOL_LAYOUT, choices=TOOL_LAYOUTS,
                        help="the wing's tool layout (docs/wing-cell.md#tool-layouts)")
    parser.add_argument("--start-tool", default=DEFAULT_START_TOOL, choices=START_TOOL_RULES,
                        help="each robot's current tool at the start of the leftover stage "
                             "(docs/wing-cell.md#start-tools)")
    parser.add_argument("--relegation", default=DEFAULT_RELEGATION, choices=RELEGATIONS,
                        help="relegate Ch. 3's overlap holes to the Ch. 5 leftover cases "
                             "(docs/wing-cell.md#start-tools)")
    parser.add_argument("--ceiling-cases", type=non_negative_int, default=200,
                        help="cases on which the CP-SAT ceiling is proved (0: none)")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the dataset (and, on ray, the timing) runs")
    add_address_option(parser)
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    from assemblyzoo.training.experiments import spia_bench as lib

    params = lib.SpiaBenchArgs(
        profile=args.profile, cases=args.cases, seed=args.seed, workers=args.workers,
        timing_cases=args.timing_cases, tool_layout=args.tool_layout,
        ceiling_cases=args.ceiling_cases, start_tool=args.start_tool,
        relegation=args.relegation)
    result = on_backend(args, args.workers, lambda backend: lib.run_benchmark(
        params, progress_enabled(args), backend))
    return finish(args, result, lib.format_table)
