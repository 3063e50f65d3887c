"""``assemblyzoo run``: the main job on its embedded default (issue 9, ``training/main_job.py``).

Generates seeded Profile ``ch5-1`` leftover cases, evaluates the baseline and the 32 SPIA
heuristics, fits and evaluates the heuristic selectors on held-out cases and writes
``<out>/report.html``, ``report.md``, ``results.json`` and the figures. ``--backend ray``
runs the cases as Ray tasks (a local cluster unless ``--address`` names one); ``--resume``
continues an interrupted run in ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    check_backend_options,
    existing_path,
    int_at_least,
    positive_int,
    progress_enabled,
    write_json,
)
from assemblyzoo.errors import UsageError

#: the fewest cases the main job takes: the selectors need training and held-out cases
MIN_CASES = 10


def configure(parser: argparse.ArgumentParser) -> None:
    from assemblyzoo.training.main_job import MainJobArgs

    d = MainJobArgs()
    parser.add_argument("--cases", type=int_at_least(MIN_CASES, " (the selectors need "
                                                                "training and held-out cases)"),
                        default=d.cases, help="leftover cases, 20 %% held out (thesis 1000)")
    parser.add_argument("--profile", default=d.profile, choices=["ch5-1", "ch5-2"],
                        help="failure profile set (seed B Table 5.1)")
    parser.add_argument("--seed", type=int, default=d.seed, help="one seed for everything")
    parser.add_argument("--cell", default=d.cell,
                        help="'mock' (seed B's wing) or a generated wing 'pairs=P[,density=D]'")
    parser.add_argument("--workers", type=positive_int, default=d.workers,
                        help="local processes, or CPUs of a fresh local Ray cluster")
    parser.add_argument("--backend", default=d.backend, choices=["local", "ray"],
                        help="where the cases run: local processes or Ray tasks")
    add_address_option(parser)
    parser.add_argument("--folds", type=int_at_least(2), default=d.folds,
                        help="k of the selection CV")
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
    from assemblyzoo.training.main_job import MainJobArgs, format_summary, run_main_job

    check_backend_options(args)
    if args.cell != "mock":
        from assemblyzoo.envs.wing.large_cell import LargeCellSpec

        try:
            LargeCellSpec.parse(args.cell)
        except ValueError as exc:
            raise UsageError(str(exc), hint="e.g. --cell pairs=4,density=1.5") from None
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out} is a file, not a run folder")
    job = MainJobArgs(profile=args.profile, cases=args.cases, seed=args.seed, cell=args.cell,
                      out=args.out, backend=args.backend, workers=args.workers,
                      address=args.address, folds=args.folds, resume=args.resume,
                      render=not args.no_render, progress=progress_enabled(args),
                      bench_sources=tuple(args.bench_sources or ()))
    result = run_main_job(job)
    if not args.quiet and args.json != "-":
        print(format_summary(result))
    write_json(result, args.json)
    return 0
