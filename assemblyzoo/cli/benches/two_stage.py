"""``assemblyzoo bench two-stage``: its options, ``--json`` and progress switches over
``training/experiments/two_stage_bench.py``."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    finish,
    fraction,
    int_list_in,
    non_negative_float,
    on_backend,
    positive_int,
    profile_set,
    progress_enabled,
    seed_int,
)
from assemblyzoo.planners.scheduling.readings import (
    BAND_SPLITS,
    CLEARANCES,
    MARGIN_TESTS,
    RELEGATIONS,
)
from assemblyzoo.training.experiments import two_stage_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cases", type=positive_int, default=100,
                        help="failure instances per COA")
    parser.add_argument("--coas", type=int_list_in(1, 5), default="1,2,3,4,5",
                        help="comma-separated COAs (1..5)")
    parser.add_argument("--profile", type=profile_set, default="ch4-1",
                        help="failure profile set (ch4-1..ch4-5, ch5-1, ch5-2)")
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the failure instances")
    parser.add_argument("--overlap-fraction", type=fraction, default=None,
                        help="share of the overlap region relegated to the leftover stage "
                             "(envs/wing/two_stage.py PlanParams; default: its default)")
    parser.add_argument("--relegation", default=None, choices=RELEGATIONS,
                        help="where the re-balancing work is relegated from (seed B §3.3.1, "
                             "Fig. 3.8; default: PlanParams's)")
    parser.add_argument("--margin-test", default=None, choices=MARGIN_TESTS,
                        help="reading of Alg. 1's margin test (seed B §3.3.2; default: "
                             "PlanParams's)")
    parser.add_argument("--clearance", default=None, choices=CLEARANCES,
                        help="least separation of a market sale: alpha d_ee (Alg. 1 line 22) "
                             "or d_ee (§3.3.3) (default: PlanParams's)")
    parser.add_argument("--band-split", default=None, choices=BAND_SPLITS,
                        help="how the middle spar's band goes to the robots "
                             "(envs/wing/middle_spar.py; default: PlanParams's)")
    parser.add_argument("--band-width", type=non_negative_float, default=None,
                        help="ft, chordwise band around the middle spar (default: PlanParams's)")
    parser.add_argument("--alternatives", action="store_true",
                        help="run every combination of margin test, clearance and relegation "
                             "on the same cases and print them side by side")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the cases run: this process, or Ray tasks (one per COA "
                             "and chunk of failure instances)")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="local processes (None: 1, this process), or CPUs of a fresh "
                             "local Ray cluster (None: all)")
    add_address_option(parser)
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    coas = args.coas if isinstance(args.coas, list) else int_list_in(1, 5)(args.coas)
    workers = args.workers if args.workers is not None else (1 if args.backend == "local"
                                                             else None)
    params = lib.TwoStageBenchArgs(cases=args.cases, coas=tuple(coas),
                                   profile=args.profile, seed=args.seed,
                                   overlap_fraction=args.overlap_fraction,
                                   relegation=args.relegation, margin_test=args.margin_test,
                                   clearance=args.clearance, band_split=args.band_split,
                                   band_width=args.band_width)
    run_fn = lib.run_alternatives if args.alternatives else lib.run_benchmark
    result = on_backend(args, workers, lambda backend: run_fn(
        params, progress_enabled(args), backend))
    return finish(args, result, lib.format_alternatives if args.alternatives
                  else lib.format_table)
