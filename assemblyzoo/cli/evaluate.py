"""``assemblyzoo evaluate``: a baseline policy or a policy file on any registered env.

On the wing envs it can play named cases (``--case-seeds``, or ``--dataset-seed S --cases
LO:HI``: case c of dataset seed S is ``spia_dataset.case_seed(S, c)``, as in ``dataset spia``
and ``bench per-decision``), says which heuristic ``--policy sbs`` plays and why, and refuses a
policy file trained on another profile unless ``--allow-mismatch`` (docs/cli.md#evaluate).
Every option is checked before the first episode (docs/cli.md#error-contract).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from assemblyzoo.cli.common import (
    add_json_option,
    check_env_id,
    positive_int,
    refuse_option,
    rung_arg,
    seed_int,
    write_json,
)
from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.errors import UsageError

POLICY_HINT = ("use fixed:K (K in 0..31), sbs, random, alg1, a policy file PATH.json or an SB3 "
               "model PATH.zip")
#: the envs whose cases are wing leftover cases (--profile, --case-seeds, --cases apply)
WING_ENVS = ("assemblyzoo/WingHeuristic-v0", "wing_auction_v0")
DEFAULT_EPISODES = 20


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True,
                        help="a Gymnasium id (assemblyzoo/WingHeuristic-v0) or a PettingZoo "
                             "module (wing_auction_v0)")
    parser.add_argument("--policy", default="sbs",
                        help="fixed:K | sbs | random | alg1 | a policy file PATH.json (train "
                             "selector on WingHeuristic-v0, train per-decision on "
                             "wing_auction_v0) | an SB3 model PATH.zip")
    parser.add_argument("--episodes", type=positive_int, default=None,
                        help=f"episodes to run (default {DEFAULT_EPISODES}; with named cases: "
                             f"one per case)")
    parser.add_argument("--seed", type=seed_int, default=0,
                        help="seed of the first episode (then seed + 1, ...) and of the policy")
    parser.add_argument("--profile", default=None, choices=CH5_PROFILE_NAMES,
                        help="failure profile set of the wing env's cases (default: the env's, "
                             "ch5-1)")
    parser.add_argument("--rung", type=rung_arg, default=None, metavar="S|M|L|XL|pairs=P",
                        help="size-ladder rung of the wing envs' cases (default S, the mock "
                             "wing; docs/wing-cell.md#size-ladder)")
    parser.add_argument("--case-seeds", type=case_seed_list, default=None, metavar="S,S,...",
                        help="wing envs: play these failure instances, one episode each")
    parser.add_argument("--dataset-seed", type=seed_int, default=None, metavar="S",
                        help="wing envs, with --cases: the dataset seed of the cases")
    parser.add_argument("--cases", type=case_range, default=None, metavar="LO:HI",
                        help="wing envs, with --dataset-seed: play cases LO..HI-1 of that "
                             "dataset (as `dataset spia` and `bench per-decision` seed them)")
    parser.add_argument("--allow-mismatch", action="store_true",
                        help="run a policy file trained on another profile or size rung than "
                             "the env's (a warning instead of an error)")
    add_json_option(parser)


def case_seed_list(text: str) -> list[int]:
    """An argparse type: comma-separated failure-instance seeds, each >= 0 (``3,4,5``)."""
    values = [seed_int(part.strip()) for part in text.split(",") if part.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"expected comma-separated seeds, got {text!r}")
    return values


def case_range(text: str) -> tuple[int, int]:
    """An argparse type: ``LO:HI``, the cases LO..HI-1 (0 <= LO < HI)."""
    lo, sep, hi = text.partition(":")
    if not sep or not lo.strip().isdigit() or not hi.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected LO:HI (e.g. 0:20), got {text!r}")
    if int(lo) >= int(hi):
        raise argparse.ArgumentTypeError(f"LO must be below HI, got {text!r}")
    return int(lo), int(hi)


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


def _is_wing(env_id: str) -> bool:
    from assemblyzoo.training.env_policies import env_name

    return env_name(env_id) in WING_ENVS


def check_options(args: argparse.Namespace) -> None:
    """Options that do not apply to this env or policy are errors, never ignored."""
    if not _is_wing(args.env):
        for option, value in (("--profile", args.profile), ("--rung", args.rung),
                              ("--case-seeds", args.case_seeds),
                              ("--dataset-seed", args.dataset_seed), ("--cases", args.cases)):
            if value is not None:
                refuse_option(option, f"applies to the wing envs ({', '.join(WING_ENVS)}), "
                                      f"not {args.env}")
    if (args.cases is None) != (args.dataset_seed is None):
        given, missing = (("--cases", "--dataset-seed") if args.cases is not None
                          else ("--dataset-seed", "--cases"))
        refuse_option(given, f"needs {missing} (cases LO:HI of dataset seed S)")
    if args.episodes is not None and case_seeds(args) is not None:
        refuse_option("--episodes", "does not apply with named cases (one episode per case)",
                      hint="drop --episodes")
    if args.allow_mismatch and not args.policy.endswith((".json", ".zip")):
        refuse_option("--allow-mismatch", f"applies to a policy file; {args.policy} has no "
                                          f"training cases to mismatch")


def case_seeds(args: argparse.Namespace) -> list[int] | None:
    """The failure instances ``--case-seeds`` and ``--dataset-seed``/``--cases`` name, in
    that order (None: the env draws its own)."""
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    seeds = list(args.case_seeds or [])
    if args.cases is not None:
        seeds += [case_seed(args.dataset_seed, c) for c in range(*args.cases)]
    return seeds or None


def run(args: argparse.Namespace) -> int:
    check_env_id(args.env)
    check_policy(args.policy)
    check_options(args)
    from assemblyzoo.training.env_policies import make_policy
    from assemblyzoo.training.evaluate import evaluate

    seeds = case_seeds(args)
    kwargs = {} if args.profile is None else {"profile": args.profile}
    if args.rung is not None:
        kwargs["rung"] = args.rung
    result = evaluate(args.env, make_policy(args.policy, args.seed),
                      args.episodes or DEFAULT_EPISODES, args.seed, kwargs, seeds,
                      args.allow_mismatch)
    result["policy"] = args.policy
    if args.cases is not None:
        result["cases"] = {"dataset_seed": args.dataset_seed, "lo": args.cases[0],
                           "hi": args.cases[1]}
    _report(args, result)
    write_json(result, args.json)
    return 0


def _report(args: argparse.Namespace, result: dict[str, Any]) -> None:
    """Warnings on stderr; unless quiet or JSON on stdout, what the policy plays and the
    scalar results on stdout."""
    for line in result["warnings"]:
        print(f"warning: {line}", file=sys.stderr)
    if args.quiet or args.json == "-":
        return
    note = (result.get("policy_info") or {}).get("note")
    if note:
        print(f"sbs: {note}")
    origin = result.get("policy_origin")
    if origin is not None:
        from assemblyzoo.policies.origin import PolicyOrigin

        print(f"{args.policy}: " + PolicyOrigin.from_training(
            origin, origin.get("assemblyzoo")).describe())
    print(" ".join(f"{k}={v}" for k, v in result.items()
                   if isinstance(v, int | float | str) and not isinstance(v, bool)))
