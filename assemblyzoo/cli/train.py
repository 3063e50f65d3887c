"""``assemblyzoo train selector``: fit a heuristic-selection policy on a SPIA dataset and save
it as JSON (seed B §5.4.2; docs/wing-cell.md#heuristic-selection). ``assemblyzoo train rl``: an SB3
agent on a Gymnasium env (training/rl.py)."""

from __future__ import annotations

import argparse
from typing import Any

from assemblyzoo.cli.common import (
    add_address_option,
    check_output_file,
    existing_file,
    non_negative_float,
    non_negative_int,
    positive_int,
    refuse_option,
    rung_arg,
    seed_int,
)
from assemblyzoo.columns import CH5_PROFILE_NAMES

#: MaskablePPO timesteps of ``train per-decision --rl-out`` unless ``--rl-steps``
RL_STEPS = 40_000
#: k-means clusters of ``train selector --method kmeans*`` unless ``--n-clusters``
N_CLUSTERS = 4


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="what", metavar="WHAT", required=True)
    p = sub.add_parser("selector", help="a heuristic selector from a SPIA dataset (Parquet)",
                       description="Fit a selector on every case of the dataset and write it "
                                   "as a JSON policy file.")
    p.add_argument("--data", type=existing_file, required=True,
                   help="the dataset (Parquet, from `dataset spia`)")
    p.add_argument("--method", default="forest",
                   choices=["kmeans", "axis", "forest", "kmeans_relative", "axis_relative",
                            "sbs", "random"], help="the selector (seed B §5.4.2)")
    p.add_argument("--out", required=True, help="the policy file to write (JSON)")
    p.add_argument("--lambda", dest="lam", type=non_negative_float, default=None,
                   help="STLSQ sparsity for the dominant modes of the kmeans and axis methods "
                        "(default: chosen by the sweep)")
    p.add_argument("--n-clusters", type=positive_int, default=None,
                   help=f"k-means clusters of the kmeans methods (default {N_CLUSTERS})")
    p.add_argument("--seed", type=seed_int, default=0, help="random_state of the selector")
    p.add_argument("--json", metavar="PATH|-", default=None,
                   help="write a summary (method, n_cases, train efficiency) to PATH or '-'")
    q = sub.add_parser("per-decision", help="a per-decision SPIA policy by DAgger on rollout "
                                            "values (JSON)",
                       description="Train the per-decision heuristic policy of issue 14 on "
                                   "seeded leftover cases and write it as a JSON file.")
    q.add_argument("--profile", default="ch5-1", choices=CH5_PROFILE_NAMES,
                   help="failure profile set")
    q.add_argument("--cases", type=positive_int, default=200, help="training cases")
    q.add_argument("--first-case", type=non_negative_int, default=200,
                   help="index of the first training case; keep the held-out cases 0..N-1 of "
                        "`bench per-decision` out")
    q.add_argument("--seed", type=seed_int, default=0, help="dataset seed")
    q.add_argument("--rung", type=rung_arg, default="S", metavar="S|M|L|XL|pairs=P",
                   help="size-ladder rung of the training cases (or a generated wing "
                        "pairs=P[,density=D]; default S, the mock wing)")
    q.add_argument("--iterations", type=positive_int, default=3, help="DAgger iterations")
    q.add_argument("--expert-iterations", type=non_negative_int, default=0,
                   help="expert iterations after DAgger's: the expert is the fortified rollout "
                        "over the current policy, not over the SBS (docs/wing-cell.md"
                        "#expert-iteration)")
    q.add_argument("--validation-cases", type=non_negative_int, default=0,
                   help="cases right after the training ones on which every iterate plays; the "
                        "best is the policy kept (DAgger's rule; default 0: the last iterate)")
    q.add_argument("--learner", default="extra-trees", choices=["extra-trees", "neural"],
                   help="the regressor of each outcome's regret: extra-trees, or the neural "
                        "candidate scorer (torch, CPU)")
    q.add_argument("--out", required=True,
                   help="the policy file to write (JSON); finished parts wait in OUT.parts/")
    q.add_argument("--workers", type=positive_int, default=1,
                   help="local processes, or CPUs of a fresh local Ray cluster")
    q.add_argument("--backend", default="local", choices=["local", "ray"],
                   help="where the expert labels are computed")
    add_address_option(q)
    q.add_argument("--chunk", type=positive_int, default=10,
                   help="cases per task and per part file")
    q.add_argument("--resume", action="store_true",
                   help="continue an interrupted run from the finished parts in OUT.parts/")
    q.add_argument("--rl-out", type=zip_path, default=None, metavar="PATH.zip",
                   help="also train MaskablePPO on wing_auction_v0, warm-started by cloning "
                        "the DAgger policy, on the same cases, and save it there (SB3 zip)")
    q.add_argument("--rl-steps", type=positive_int, default=None,
                   help=f"MaskablePPO timesteps with --rl-out (default {RL_STEPS})")
    q.add_argument("--json", metavar="PATH|-", default=None, help="write a training summary")
    q.add_argument("--quiet", action="store_true", help="no progress, no summary")
    _add_rl_parser(sub)


def zip_path(text: str) -> str:
    """An argparse type: a path ending in ``.zip`` (SB3 saves models as zip files)."""
    if not text.endswith(".zip"):
        raise argparse.ArgumentTypeError(f"expected a PATH.zip, got {text!r}")
    return text


def run(args: argparse.Namespace) -> int:
    if args.what == "rl":
        return _run_rl(args)
    if args.what == "per-decision":
        return _train_per_decision(args)
    return _train_selector(args)


def _check_selector_options(args: argparse.Namespace) -> None:
    """``--lambda`` and ``--n-clusters`` apply to the methods that use them only; ``--out``
    is checked before the dataset is read."""
    check_output_file(args.out, "--out", suffixes=(".json",))
    if args.lam is not None and not args.method.startswith(("kmeans", "axis")):
        refuse_option("--lambda", f"applies to the kmeans and axis methods, not {args.method}")
    if args.n_clusters is not None and not args.method.startswith("kmeans"):
        refuse_option("--n-clusters", f"applies to the kmeans methods, not {args.method}")


def _selector_origin(frame: object, eff: object, data: str) -> object:
    """A selector's origin: the dataset's profile(s) and cases and their SBS. A dataset file
    names neither its dataset seed nor its cell, so seed and rung are null; ``first_case``
    is null unless its cases are one run of indices (docs/formats.md#selector-policy)."""
    from assemblyzoo.policies.origin import PolicyOrigin
    from assemblyzoo.policies.single_best import SingleBest
    from assemblyzoo.provenance import provenance

    cases = [int(c) for c in frame["case"]]  # type: ignore[index]
    first = cases[0] if cases == list(range(cases[0], cases[0] + len(cases))) else None
    profile = ",".join(sorted({str(v) for v in frame["profile"]}))  # type: ignore[index]
    sbs = SingleBest.of(eff, profile, None, first)  # type: ignore[arg-type]
    return PolicyOrigin(profile, None, None, first, len(cases), sbs, data, provenance())


def _train_selector(args: argparse.Namespace) -> int:
    """``train selector``: fit, write the policy file with its origin, print the SBS."""
    from assemblyzoo.cli.common import write_json
    from assemblyzoo.policies.evaluation import make_selector, score_choices
    from assemblyzoo.policies.features import load_dataset
    from assemblyzoo.policies.persistence import save_policy

    _check_selector_options(args)
    features, eff, frame = load_dataset(args.data)
    params: dict = {}
    if args.method.startswith(("kmeans", "axis")):
        params["lam"] = args.lam
    if args.method.startswith("kmeans"):
        params["n_clusters"] = args.n_clusters or N_CLUSTERS
    selector = make_selector(args.method, random_state=args.seed, **params).fit(features, eff)
    origin: Any = _selector_origin(frame, eff, str(args.data))
    selector.origin_ = origin
    lam = getattr(selector, "lambda_", None)
    training = {**origin.training_dict(),
                "lambda": None if lam is None or lam != lam else float(lam)}
    path = save_policy(selector, args.out, training)
    score = score_choices(eff, selector.select(features), origin.sbs.heuristic)
    summary = {"method": args.method, "n_cases": int(len(frame)), "out": str(path),
               "train_mean_efficiency": score.mean_efficiency,
               "train_closed_gap": score.closed_gap, "train_pick_rate": score.pick_rate,
               "modes": [int(j) + 1 for j in getattr(selector, "modes_", [])],
               "lambda": training["lambda"], "sbs": origin.sbs.to_dict()}
    if args.json != "-":
        print(f"{args.method}: fitted on {len(frame)} cases, training efficiency "
              f"{score.mean_efficiency:.2%} (closed gap {score.closed_gap:.1%} against "
              f"{origin.sbs.describe()}, in-sample) -> {path}")
    write_json(summary, args.json)
    return 0


def _train_per_decision(args: argparse.Namespace) -> int:
    """``train per-decision`` over ``training.per_decision_train`` (issue 14 item 5). Bad
    options fail in argparse; a mismatched ``--resume`` is a ``UsageError`` (exit 2) and Ctrl-C
    exits 130 with the finished parts kept (``assemblyzoo.cli.main``)."""
    import sys

    from assemblyzoo.cli.common import (
        check_backend_options,
        open_backend,
        progress_enabled,
        write_json,
    )
    from assemblyzoo.progress import progress_bar
    from assemblyzoo.training.backends.dataset import parts_folder
    from assemblyzoo.training.per_decision_train import PerDecisionTrainArgs, train_per_decision

    check_backend_options(args)
    _check_per_decision_options(args)
    job = PerDecisionTrainArgs(profile=args.profile, cases=args.cases,
                               first_case=args.first_case, seed=args.seed,
                               iterations=args.iterations, chunk=args.chunk, rung=args.rung,
                               learner=args.learner, expert_iterations=args.expert_iterations,
                               validation_cases=args.validation_cases)
    parts = parts_folder(args.out)
    backend = open_backend(args, args.workers)
    try:
        with progress_bar(total=args.cases * (args.iterations + args.expert_iterations + 1),
                          enabled=progress_enabled(args), desc="per-decision labels",
                          unit="cases") as bar:
            policy, summary = train_per_decision(job, backend, parts, args.resume,
                                                 bar.update, policy_path=args.out)
    except (KeyboardInterrupt, SystemError) as exc:
        from assemblyzoo.cli import interrupted

        if not interrupted(exc):  # Ctrl-C, also inside compiled code (cli.interrupted)
            raise
        print(f"interrupted; finished parts are in {parts}/: rerun the same command with "
              f"--resume to continue", file=sys.stderr)
        return 130
    finally:
        backend.close()
    for part in summary["recomputed_parts"]:
        print(f"warning: recomputed part {part}", file=sys.stderr)
    if args.rl_out is not None:
        summary["rl"] = _train_rl_per_decision(args, policy, summary["sbs_heuristic"])
    if args.json != "-" and not args.quiet:
        from assemblyzoo.policies.single_best import SingleBest

        print(f"base: {SingleBest.from_dict(summary['sbs']).describe()} (the training cases)")
        print(f"per-decision policy: {args.cases} cases, base (SBS) id "
              f"{summary['sbs_heuristic']}, {summary['rows']} rows in "
              f"{summary['seconds']:.1f} s ({summary['resumed_parts']} parts resumed) -> "
              f"{args.out}")
    write_json(summary, args.json)
    return 0


def _check_per_decision_options(args: argparse.Namespace) -> None:
    """Before any work: the output paths (not a folder, not inside another run's
    ``*.parts/``; the parts folder not a file) and the RL options only with ``--rl-out``."""
    from pathlib import Path

    from assemblyzoo.errors import UsageError
    from assemblyzoo.training.backends.dataset import parts_folder

    check_output_file(args.out, "--out", suffixes=(".json",))
    parts = parts_folder(args.out)
    if parts.exists() and not parts.is_dir():
        raise UsageError(f"--out {args.out}: {parts} is a file, not the parts folder",
                         hint="move it away or choose another --out")
    if args.rl_out is None:
        if args.rl_steps is not None:
            refuse_option("--rl-steps", "applies with --rl-out (the MaskablePPO model)")
        return
    check_output_file(args.rl_out, "--rl-out", suffixes=(".zip",))
    if Path(args.rl_out).resolve() == Path(args.out).resolve():
        refuse_option("--rl-out", "must differ from --out")


def _train_rl_per_decision(args: argparse.Namespace, policy: Any, sbs: int) -> dict:
    """MaskablePPO on the same training cases, warm-started from ``policy``; saved to
    ``--rl-out`` with the policy's origin in the zip (``training/sb3_files.py``)."""
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.training.datasets.spia_dataset import case_seed
    from assemblyzoo.training.per_decision_rl import PerDecisionRLArgs, train
    from assemblyzoo.training.sb3_files import write_origin

    seeds = [case_seed(args.seed, args.first_case + c) for c in range(args.cases)]
    steps = args.rl_steps or RL_STEPS
    model, _, summary = train(PerDecisionRLArgs(profile=args.profile, steps=steps,
                                                seed=args.seed), seeds, policy,
                              [rung_case(args.rung, args.profile, s) for s in seeds],
                              base=sbs)
    model.save(args.rl_out)
    write_origin(args.rl_out, "wing_auction_v0", policy.origin)
    return {**summary, "out": args.rl_out}


def _add_rl_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``train rl`` subcommand (training/rl.py)."""
    from assemblyzoo.training.rl import ALGOS, RLArgs

    p = sub.add_parser("rl", help="an SB3 agent on a Gymnasium or PettingZoo env (extra [rl])",
                       description="Train an SB3 / sb3-contrib agent, save it and its "
                                   "evaluation against the baselines. A PettingZoo env "
                                   "(e.g. wing_auction_v0) trains one shared policy for "
                                   "all its agents.")
    d = RLArgs()
    p.add_argument("--env", default=d.env,
                   help="Gymnasium id (assemblyzoo/...) or PettingZoo module (wing_auction_v0)")
    p.add_argument("--algo", default=d.algo, choices=ALGOS, help="the SB3 algorithm")
    p.add_argument("--steps", type=positive_int, default=d.steps,
                   help="environment steps to train for")
    p.add_argument("--seed", type=seed_int, default=d.seed,
                   help="seed of the model and of the training episodes")
    p.add_argument("--out", default=d.out,
                   help="folder for the model (model.zip) and its evaluation (evaluation.json)")
    p.add_argument("--eval-episodes", type=positive_int, default=d.eval_episodes,
                   help="held-out evaluation episodes (seeds 10**6 + seed + i)")
    p.add_argument("--json", metavar="PATH|-", default=None,
                   help="write the evaluation to PATH, or '-' for stdout")


def _run_rl(args: argparse.Namespace) -> int:
    from pathlib import Path

    from assemblyzoo.cli.common import check_env_id, write_json
    from assemblyzoo.errors import UsageError
    from assemblyzoo.training.rl import RLArgs, train

    check_env_id(args.env)
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out} is a file, not a folder")
    for name in ("model.zip", "evaluation.json"):
        check_output_file(str(Path(args.out) / name), "--out")
    result = train(RLArgs(args.env, args.algo, args.steps, args.seed, args.out,
                          args.eval_episodes))
    if args.json != "-":
        from assemblyzoo.jsonio import dumps

        print(dumps({k: v for k, v in result.items() if k != "args"}, indent=1))
    write_json(result, args.json)
    return 0
