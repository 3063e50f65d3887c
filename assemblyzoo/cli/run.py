"""``assemblyzoo run``: the main job on its embedded default (issue 9, ``training/main_job.py``).

Generates seeded Profile ``ch5-1`` leftover cases, evaluates the baseline and the 32 SPIA
heuristics, fits and evaluates the heuristic selectors on held-out cases, runs the
per-decision stage on both profiles and writes
``<out>/report.html``, ``report.md``, ``results.json`` and the figures. ``--backend ray``
runs the cases as Ray tasks (a local cluster unless ``--address`` names one); ``--resume``
continues an interrupted run in ``--out``. ``--preset quick`` (the default) sizes the job for
a first run in minutes; ``--preset paper`` is seed B's 1000 cases with the long trainings.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    check_backend_options,
    existing_path,
    int_at_least,
    non_negative_int,
    positive_float,
    positive_int,
    progress_enabled,
    seed_int,
    write_json,
)
from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.errors import UsageError

#: the fewest cases the main job takes: the selectors need training and held-out cases
MIN_CASES = 10
#: the per-decision sizes a preset sets and an option overrides: (option, MainJobArgs field,
#: argparse type, help)
SIZE_OPTIONS: tuple[tuple[str, str, Any, str], ...] = (
    ("--per-decision-cases", "per_decision_cases", positive_int,
     "held-out cases of the per-decision stage, per profile"),
    ("--per-decision-train-cases", "per_decision_train_cases", positive_int,
     "training cases of the per-decision stage"),
    ("--rl-steps", "per_decision_rl_steps", non_negative_int,
     "MaskablePPO timesteps per profile, 0: none"),
    ("--expert-iterations", "per_decision_expert_iterations", non_negative_int,
     "expert iterations after DAgger's in the per-decision stage"),
    ("--optimum-cases", "per_decision_optimum_cases", non_negative_int,
     "per-decision held-out cases also solved by CP-SAT"),
    ("--optimum-limit", "per_decision_optimum_limit", positive_float,
     "CP-SAT seconds per case"),
)


def configure(parser: argparse.ArgumentParser) -> None:
    from assemblyzoo.training.main_job_args import PRESETS, MainJobArgs

    d = MainJobArgs()
    parser.add_argument("--preset", default="quick", choices=list(PRESETS),
                        help="sizes: 'quick' (minutes on a 2-core laptop) or 'paper' (seed B's "
                             "1000 cases and the long trainings; times in the README); the "
                             "options below override single sizes")
    parser.add_argument("--cases", type=int_at_least(MIN_CASES, " (the selectors need "
                                                                "training and held-out cases)"),
                        default=None, help=f"leftover cases, 20 %% held out (quick {d.cases}, "
                                           f"paper {PRESETS['paper']['cases']})")
    parser.add_argument("--profile", default=d.profile, choices=CH5_PROFILE_NAMES,
                        help="failure profile set (seed B Table 5.1)")
    parser.add_argument("--seed", type=seed_int, default=d.seed, help="one seed for everything")
    parser.add_argument("--cell", default=d.cell,
                        help="'mock' (seed B's wing) or a generated wing 'pairs=P[,density=D]'")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="local processes, or CPUs of a fresh local Ray cluster "
                             "(default: every core)")
    parser.add_argument("--backend", default=d.backend, choices=["local", "ray"],
                        help="where the cases run: local processes or Ray tasks")
    add_address_option(parser)
    parser.add_argument("--folds", type=int_at_least(2), default=d.folds,
                        help="k of the selection CV")
    for option, field, kind, text in SIZE_OPTIONS:  # None: the preset's size
        parser.add_argument(option, type=kind, default=None,
                            help=f"{text} (quick {getattr(d, field):g})")
    parser.add_argument("--out", default=d.out, help="run folder")
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted run in --out")
    parser.add_argument("--no-render", action="store_true", help="skip the MuJoCo picture")
    parser.add_argument("--from", dest="bench_sources", action="append", default=None,
                        type=existing_path, metavar="PATH",
                        help="benchmark JSON file or folder to show in the report "
                             "(repeatable; default: --out's parent)")
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    from assemblyzoo.training.main_job import format_summary, preset_args, run_main_job

    check_backend_options(args)
    if args.cell != "mock":
        from assemblyzoo.envs.wing.large_cell import LargeCellSpec

        try:
            LargeCellSpec.parse(args.cell)
        except ValueError as exc:
            raise UsageError(str(exc), hint="e.g. --cell pairs=4,density=1.5") from None
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out} is a file, not a run folder")
    job = preset_args(
        args.preset, profile=args.profile, cases=args.cases, seed=args.seed, cell=args.cell,
        out=args.out, backend=args.backend, workers=args.workers, address=args.address,
        folds=args.folds, resume=args.resume, render=not args.no_render,
        progress=progress_enabled(args), bench_sources=tuple(args.bench_sources or ()),
        **{field: getattr(args, option[2:].replace("-", "_"))
           for option, field, _, _ in SIZE_OPTIONS})
    result = run_main_job(job)
    if not args.quiet and args.json != "-":
        print(format_summary(result))
    write_json(result, args.json)
    return 0
