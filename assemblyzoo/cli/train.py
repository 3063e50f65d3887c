"""``assemblyzoo train selector``: fit a heuristic-selection policy on a SPIA dataset and save
it as JSON (seed B §5.4.2; DESIGN §7). ``assemblyzoo train rl``: an SB3 agent on a Gymnasium
env (training/rl.py)."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="what", metavar="WHAT", required=True)
    p = sub.add_parser("selector", help="a heuristic selector from a SPIA dataset (Parquet)",
                       description="Fit a selector on every case of the dataset and write it "
                                   "as a JSON policy file.")
    p.add_argument("--data", required=True, help="the dataset (Parquet, from `dataset spia`)")
    p.add_argument("--method", default="forest",
                   choices=["kmeans", "axis", "forest", "kmeans_relative", "axis_relative",
                            "sbs", "random"])
    p.add_argument("--out", required=True, help="the policy file to write (JSON)")
    p.add_argument("--lambda", dest="lam", type=float, default=None,
                   help="STLSQ sparsity for the dominant modes (default: chosen by the sweep)")
    p.add_argument("--n-clusters", type=int, default=4, help="k-means clusters")
    p.add_argument("--seed", type=int, default=0, help="random_state of the selector")
    p.add_argument("--json", metavar="PATH|-", default=None,
                   help="write a summary (method, n_cases, train efficiency) to PATH or '-'")
    q = sub.add_parser("per-decision", help="a per-decision SPIA policy by DAgger on rollout "
                                            "values (JSON)",
                       description="Train the per-decision heuristic policy of issue 14 on "
                                   "seeded leftover cases and write it as a JSON file.")
    q.add_argument("--profile", default="ch5-1", choices=["ch5-1", "ch5-2"],
                   help="failure profile set (default %(default)s)")
    q.add_argument("--cases", type=int, default=200, help="training cases (default %(default)s)")
    q.add_argument("--first-case", type=int, default=200,
                   help="index of the first training case; keep the held-out cases 0..N-1 of "
                        "`bench per-decision` out (default %(default)s)")
    q.add_argument("--seed", type=int, default=0, help="dataset seed (default %(default)s)")
    q.add_argument("--iterations", type=int, default=3, help="DAgger iterations")
    q.add_argument("--out", required=True,
                   help="the policy file to write (JSON); finished parts wait in OUT.parts/")
    q.add_argument("--workers", type=int, default=1,
                   help="local processes, or CPUs of a fresh local Ray cluster (default 1)")
    q.add_argument("--backend", default="local", choices=["local", "ray"],
                   help="where the expert labels are computed (default %(default)s)")
    q.add_argument("--address", default=None,
                   help="Ray cluster address (e.g. auto); default: start a local one")
    q.add_argument("--chunk", type=int, default=10,
                   help="cases per task and per part file (default %(default)s)")
    q.add_argument("--resume", action="store_true",
                   help="continue an interrupted run from the finished parts in OUT.parts/")
    q.add_argument("--rl-out", default=None, metavar="PATH.zip",
                   help="also train MaskablePPO on wing_auction_v0, warm-started by cloning "
                        "the DAgger policy, on the same cases, and save it there (SB3 zip)")
    q.add_argument("--rl-steps", type=int, default=40_000,
                   help="MaskablePPO timesteps with --rl-out (default %(default)s)")
    q.add_argument("--json", metavar="PATH|-", default=None, help="write a training summary")
    from assemblyzoo.training.rl import add_parser as add_rl_parser

    add_rl_parser(sub)


def run(args: argparse.Namespace) -> int:
    if args.what == "rl":
        from assemblyzoo.training.rl import run as run_rl

        return run_rl(args)
    if args.what == "per-decision":
        return _train_per_decision(args)
    from assemblyzoo.cli.common import write_json
    from assemblyzoo.policies.evaluation import make_selector, score_choices
    from assemblyzoo.policies.features import load_dataset
    from assemblyzoo.policies.persistence import save_policy

    features, eff, frame = load_dataset(args.data)
    params: dict = {}
    if args.method.startswith(("kmeans", "axis")):
        params["lam"] = args.lam
    if args.method.startswith("kmeans"):
        params["n_clusters"] = args.n_clusters
    selector = make_selector(args.method, random_state=args.seed, **params).fit(features, eff)
    profiles = sorted({str(v) for v in frame["profile"]})
    lam = getattr(selector, "lambda_", None)
    training = {"n_cases": int(len(frame)), "profile": ",".join(profiles), "data": str(args.data),
                "lambda": None if lam is None or lam != lam else float(lam)}
    path = save_policy(selector, args.out, training)
    sbs = int(eff.mean(axis=0).argmax())
    score = score_choices(eff, selector.select(features), sbs)
    summary = {"method": args.method, "n_cases": int(len(frame)), "out": str(path),
               "train_mean_efficiency": score.mean_efficiency,
               "train_closed_gap": score.closed_gap, "train_pick_rate": score.pick_rate,
               "modes": [int(j) + 1 for j in getattr(selector, "modes_", [])],
               "lambda": training["lambda"]}
    if args.json != "-":
        print(f"{args.method}: fitted on {len(frame)} cases, training efficiency "
              f"{score.mean_efficiency:.2%} (closed gap {score.closed_gap:.1%}, in-sample) "
              f"-> {path}")
    write_json(summary, args.json)
    return 0


def _train_per_decision(args: argparse.Namespace) -> int:
    """``train per-decision`` over ``training.per_decision_train`` (issue 14 item 5)."""
    import sys

    from tqdm import tqdm

    from assemblyzoo.cli.common import progress_enabled, write_json
    from assemblyzoo.training.backends import make_backend
    from assemblyzoo.training.backends.dataset import parts_folder
    from assemblyzoo.training.per_decision_train import (
        PerDecisionTrainArgs,
        ResumeMismatchError,
        train_per_decision,
    )

    if args.cases < 1 or args.iterations < 1 or args.first_case < 0:
        raise SystemExit("error: --cases and --iterations must be >= 1, --first-case >= 0")
    if args.workers < 1 or args.chunk < 1:
        raise SystemExit(f"error: --workers and --chunk must be >= 1, got {args.workers} and "
                         f"{args.chunk}")
    if args.address is not None and args.backend != "ray":
        raise SystemExit("error: --address needs --backend ray")
    if args.rl_steps < 0 or (args.rl_out is not None and not args.rl_out.endswith(".zip")):
        raise SystemExit("error: --rl-steps must be >= 0 and --rl-out a PATH.zip")
    job = PerDecisionTrainArgs(profile=args.profile, cases=args.cases,
                               first_case=args.first_case, seed=args.seed,
                               iterations=args.iterations, chunk=args.chunk)
    parts = parts_folder(args.out)
    try:
        backend = make_backend(args.backend, args.workers, args.address)
    except ImportError as exc:
        raise SystemExit(f"error: {exc}") from None
    try:
        with tqdm(total=args.cases * (args.iterations + 1), disable=not progress_enabled(args),
                  desc="per-decision labels", unit="case") as bar:
            policy, summary = train_per_decision(job, backend, parts, args.resume,
                                                 bar.update, policy_path=args.out)
    except ResumeMismatchError as exc:
        raise SystemExit(f"error: {exc}") from None
    except KeyboardInterrupt:
        print(f"interrupted; finished parts are in {parts}/: rerun with --resume to continue",
              file=sys.stderr)
        return 130
    finally:
        backend.close()
    for part in summary["recomputed_parts"]:
        print(f"warning: recomputed part {part}", file=sys.stderr)
    if args.rl_out is not None:
        summary["rl"] = _train_rl_per_decision(args, policy, summary["sbs_heuristic"])
    if args.json != "-":
        print(f"per-decision policy: {args.cases} cases, base (SBS) id "
              f"{summary['sbs_heuristic']}, {summary['rows']} rows in "
              f"{summary['seconds']:.1f} s ({summary['resumed_parts']} parts resumed) -> "
              f"{args.out}")
    write_json(summary, args.json)
    return 0


def _train_rl_per_decision(args: argparse.Namespace, policy: object, sbs: int) -> dict:
    """MaskablePPO on the same training cases, warm-started from ``policy``; saved to
    ``--rl-out``."""
    from assemblyzoo.envs.wing.spia_case import generate_case
    from assemblyzoo.training.datasets.spia_dataset import case_seed
    from assemblyzoo.training.per_decision_rl import PerDecisionRLArgs, train

    seeds = [case_seed(args.seed, args.first_case + c) for c in range(args.cases)]
    model, _, summary = train(PerDecisionRLArgs(profile=args.profile, steps=args.rl_steps,
                                                seed=args.seed), seeds, policy,
                              [generate_case(args.profile, s) for s in seeds], base=sbs)
    model.save(args.rl_out)
    return {**summary, "out": args.rl_out}
