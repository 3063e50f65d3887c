"""``assemblyzoo evaluate``: a baseline policy on any registered env."""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblyzoo.cli.common import add_json_option, check_env_id, positive_int, write_json
from assemblyzoo.errors import UsageError

POLICY_HINT = ("use fixed:K (K in 0..31), sbs, random, alg1, a policy file PATH.json or an SB3 "
               "model PATH.zip")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True,
                        help="a Gymnasium id (assemblyzoo/WingHeuristic-v0) or a PettingZoo "
                             "module (wing_auction_v0)")
    parser.add_argument("--policy", default="sbs",
                        help="fixed:K | sbs | random | alg1 | a policy file PATH.json (train "
                             "selector on WingHeuristic-v0, train per-decision on "
                             "wing_auction_v0) | an SB3 model PATH.zip")
    parser.add_argument("--episodes", type=positive_int, default=20, help="episodes to run")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the first episode (then seed + 1, ...) and of the policy")
    add_json_option(parser)


def check_policy(name: str) -> None:
    """The spelling of ``--policy`` (what a policy file holds is checked when it is read)."""
    if name.startswith("fixed:"):
        k = name.split(":", 1)[1]
        if not (k.isdigit() and 0 <= int(k) < 32):
            raise UsageError(f"--policy {name}: the heuristic id K must be in 0..31",
                             hint=POLICY_HINT)
    elif name.endswith((".json", ".zip")):
        if Path(name).is_dir():
            raise UsageError(f"--policy {name} is a folder, not a policy file")
        if not Path(name).is_file():
            raise UsageError(f"--policy {name}: no such file")
    elif name not in ("sbs", "random", "alg1"):
        raise UsageError(f"unknown policy {name!r}", hint=POLICY_HINT)


def run(args: argparse.Namespace) -> int:
    check_env_id(args.env)
    check_policy(args.policy)
    from assemblyzoo.training.env_policies import make_policy
    from assemblyzoo.training.evaluate import evaluate

    result = evaluate(args.env, make_policy(args.policy, args.seed), args.episodes, args.seed)
    result["policy"] = args.policy
    if not args.quiet and args.json != "-":
        print(" ".join(f"{k}={v}" for k, v in result.items()))
    write_json(result, args.json)
    return 0
