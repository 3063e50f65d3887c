"""``assemblyzoo evaluate``: a baseline policy on any registered env."""

from __future__ import annotations

import argparse

from assemblyzoo.cli.common import add_json_option, write_json


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True,
                        help="a Gymnasium id (assemblyzoo/WingHeuristic-v0) or a PettingZoo "
                             "module (wing_auction_v0)")
    parser.add_argument("--policy", default="sbs",
                        help="fixed:K | sbs | random | alg1 | a policy file PATH.json (train "
                             "selector on WingHeuristic-v0, train per-decision on "
                             "wing_auction_v0) | an SB3 model PATH.zip (default %(default)s)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    add_json_option(parser)


def run(args: argparse.Namespace) -> int:
    from assemblyzoo.training.env_policies import make_policy
    from assemblyzoo.training.evaluate import evaluate

    if args.episodes < 1:
        raise SystemExit("--episodes must be >= 1")
    result = evaluate(args.env, make_policy(args.policy, args.seed), args.episodes, args.seed)
    result["policy"] = args.policy
    if not args.quiet and args.json != "-":
        print(" ".join(f"{k}={v}" for k, v in result.items()))
    write_json(result, args.json)
    return 0
