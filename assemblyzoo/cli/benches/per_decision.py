"""``assemblyzoo bench per-decision``: its options, ``--json`` and progress switches over
``training/experiments/per_decision_bench.py``."""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    check_output_file,
    finish,
    non_negative_int,
    on_backend,
    positive_float,
    positive_int,
    progress_enabled,
    refuse_option,
    rung_arg,
    seed_int,
)
from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.jsonio import write_json_file
from assemblyzoo.training.experiments import per_decision_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    d = lib.PerDecisionArgs()
    parser.add_argument("--profile", default=d.profile, choices=CH5_PROFILE_NAMES,
                        help="failure profile set")
    parser.add_argument("--cases", type=positive_int, default=d.cases, help="held-out cases")
    parser.add_argument("--seed", type=seed_int, default=d.seed, help="dataset seed")
    parser.add_argument("--rung", type=rung_arg, default=d.rung, metavar="S|M|L|XL|pairs=P",
                        help="size-ladder rung of every case (default S, the mock wing; "
                             "docs/wing-cell.md#size-ladder)")
    parser.add_argument("--train-cases", type=positive_int, default=d.train_cases,
                        help="training cases, disjoint from the held-out")
    parser.add_argument("--first-train-case", type=non_negative_int, default=None,
                        help="index of the first training case (default: --cases, right "
                             "after the held-out 0..N-1); a later start keeps more of the "
                             "rung's cases unseen for `bench frontier --policy`")
    parser.add_argument("--dagger-iterations", type=positive_int, default=d.dagger_iterations,
                        help="DAgger iterations (the first rolls in with the expert)")
    parser.add_argument("--expert-iterations", type=non_negative_int,
                        default=d.expert_iterations,
                        help="expert iterations after DAgger's (the expert: the fortified "
                             "rollout over the current policy)")
    parser.add_argument("--validation-cases", type=non_negative_int, default=0,
                        help="cases right after the training ones on which every iterate "
                             "plays; the best is the policy kept and scored (default 0: the "
                             "last iterate)")
    parser.add_argument("--learner", default=d.learner, choices=["extra-trees", "neural"],
                        help="the policy's regressor of each outcome's regret")
    parser.add_argument("--curve", action="store_true",
                        help="score every iteration's policy on the held-out cases (and, with "
                             "--expert-iterations, its expert): the learning curve")
    parser.add_argument("--optimum-cases", type=non_negative_int, default=d.optimum_cases,
                        help="held-out cases also solved by CP-SAT")
    parser.add_argument("--optimum-limit", type=positive_float, default=None,
                        help=f"CP-SAT seconds per case, with --optimum-cases (default "
                             f"{d.optimum_limit:g})")
    parser.add_argument("--rl-steps", type=non_negative_int, default=d.rl_steps,
                        help="MaskablePPO timesteps, warm-started from DAgger; 0: no "
                             "learned_rl")
    parser.add_argument("--workers", type=positive_int, default=1,
                        help="local processes, or CPUs of a fresh local Ray cluster (labels, "
                             "PPO and held-out cases run on them; the numbers do not change)")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the labels, trainings and held-out cases run")
    parser.add_argument("--policy-out", metavar="FILE", default=None,
                        help="also write the trained policy there (the file of `train "
                             "per-decision`, for `evaluate --policy` and `bench frontier "
                             "--policy`)")
    add_address_option(parser)
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    if args.optimum_limit is not None and not args.optimum_cases:
        refuse_option("--optimum-limit", "applies with --optimum-cases N (N >= 1)")
    if args.optimum_cases > args.cases:
        refuse_option("--optimum-cases", f"is {args.optimum_cases}, more than the "
                                         f"{args.cases} held-out cases (--cases)")
    check_output_file(args.policy_out, "--policy-out", suffixes=(".json",))
    if args.first_train_case is not None and args.first_train_case < args.cases:
        refuse_option("--first-train-case", f"is {args.first_train_case}, inside the held-out "
                                            f"cases 0..{args.cases - 1} (--cases)")
    limit = lib.PerDecisionArgs().optimum_limit if args.optimum_limit is None else (
        args.optimum_limit)
    params = lib.PerDecisionArgs(args.profile, args.cases, args.seed, args.train_cases,
                                 args.dagger_iterations, args.optimum_cases,
                                 limit, curve=args.curve, rl_steps=args.rl_steps,
                                 rung=args.rung, learner=args.learner,
                                 expert_iterations=args.expert_iterations,
                                 first_train_case=args.first_train_case,
                                 validation_cases=args.validation_cases)
    run_ = on_backend(args, args.workers, lambda backend: lib.run_profiles(
        [params], backend, progress_enabled(args))[0])
    if args.policy_out is not None:
        write_json_file(Path(args.policy_out), run_.policy_doc)
    return finish(args, run_.result, lib.format_table)
