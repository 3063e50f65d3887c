"""``assemblyzoo bench frontier``: its options, ``--json``, ``--plot`` and progress switches over
``training/experiments/frontier_bench.py`` (docs/cli.md#bench-frontier)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

from assemblyzoo.cli.common import (
    add_address_option,
    add_json_option,
    existing_file,
    finish,
    on_backend,
    positive_int,
    progress_enabled,
    refuse_option,
    seed_int,
)
from assemblyzoo.errors import UsageError
from assemblyzoo.training.experiments import frontier_bench as lib


def _listed(text: str, option: str) -> list[str]:
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(not p for p in parts):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
    if len(set(parts)) != len(parts):
        raise argparse.ArgumentTypeError(f"each {option} once, got {text!r}")
    return parts


def rungs(text: str) -> list[str]:
    """``--rungs``: comma-separated rung names of the ladder (``envs/wing/ladder.RUNGS``)."""
    from assemblyzoo.envs.wing.ladder import RUNGS

    out = [p.upper() for p in _listed(text, "rung")]
    for p in out:
        if p not in RUNGS:
            raise argparse.ArgumentTypeError(f"unknown rung {p!r}; choose from "
                                             f"{', '.join(RUNGS)}")
    return out


def profiles(text: str) -> list[str]:
    """``--profiles``: comma-separated Ch. 5 profile sets (seed B Table 5.1)."""
    from assemblyzoo.envs.wing.failures import CH5_PROFILE_NAMES

    out = _listed(text, "profile")
    for p in out:
        if p not in CH5_PROFILE_NAMES:
            raise argparse.ArgumentTypeError(f"unknown Ch. 5 profile {p!r}; choose from "
                                             f"{', '.join(CH5_PROFILE_NAMES)}")
    return out


def _each(text: str, option: str, convert: type, expected: str, valid: Any, rule: str
          ) -> list[Any]:
    """A comma-separated list of ``convert`` values, each passing ``valid`` (else ``rule``)."""
    out = []
    for p in _listed(text, option):
        try:
            v = convert(p)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {p!r}") from None
        if not valid(v):
            raise argparse.ArgumentTypeError(f"{rule}, got {p!r}")
        out.append(v)
    return out


def limits(text: str) -> list[float]:
    """``--cpsat-limits``: comma-separated seconds > 0."""
    out = _each(text, "limit", float, "seconds", lambda v: math.isfinite(v) and v > 0,
                "a limit is a number of seconds > 0")
    if len({f"{v:g}" for v in out}) != len(out):
        raise argparse.ArgumentTypeError(f"each limit once, got {text!r}")
    return out


def budgets(text: str) -> list[int]:
    """``--rollout-budgets``: comma-separated completion counts >= 1."""
    return _each(text, "budget", int, "an integer", lambda v: v >= 1,
                 "a budget is >= 1 completions")


def configure(parser: argparse.ArgumentParser) -> None:
    # the defaults without building FrontierArgs, whose checks import the cell model
    d: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(lib.FrontierArgs)}
    parser.add_argument("--rungs", type=rungs, default=",".join(d["rungs"]),
                        help="comma-separated size rungs: S (the mock wing), M, L, XL (generated "
                             "wings of more robot pairs, envs/wing/ladder.py)")
    parser.add_argument("--profiles", type=profiles, default=",".join(d["profiles"]),
                        help="comma-separated failure profile sets ch5-1, ch5-2")
    parser.add_argument("--cases", type=positive_int, default=d["cases"],
                        help="held-out cases per rung and profile (cases 0..N-1 of --seed)")
    parser.add_argument("--train-cases", type=positive_int, default=d["train_cases"],
                        help="cases N..N+T-1 of --seed that each rung's SBS is chosen on")
    parser.add_argument("--seed", type=seed_int, default=d["seed"], help="dataset seed")
    parser.add_argument("--cpsat-limits", type=limits,
                        default=",".join(f"{v:g}" for v in d["cpsat_limits"]),
                        help="comma-separated CP-SAT seconds per case (hinted and unhinted "
                             "runs at each)")
    parser.add_argument("--rollout-budgets", type=budgets,
                        default=",".join(str(v) for v in d["rollout_budgets"]),
                        help="comma-separated completion budgets of bounded rollouts (the "
                             "unbounded rollout always runs)")
    parser.add_argument("--policy", type=existing_file, action="append", default=[],
                        metavar="FILE", help="a per-decision policy file (repeatable): method "
                                             "policy:<file stem>")
    parser.add_argument("--workers", type=positive_int, default=1,
                        help="local processes, or CPUs of a fresh local Ray cluster (ms per "
                             "case are one core's only with no more workers than idle cores)")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="where the cases run")
    add_address_option(parser)
    parser.add_argument("--chunk", type=positive_int, default=d["chunk"],
                        help="held-out cases per backend task and per part file")
    parser.add_argument("--parts", metavar="DIR", default=None,
                        help="keep the manifest and every finished chunk in DIR, so that an "
                             "interrupted run can continue with --resume")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run whose finished parts are in "
                             "--parts DIR (same options)")
    parser.add_argument("--merge", metavar="DIR", nargs="+", default=None,
                        help="compute nothing: one frontier from the --parts folders of "
                             "finished runs (other rungs or profiles, one method set), the "
                             "cost exponents fitted over them all")
    parser.add_argument("--plot", metavar="DIR", default=None,
                        help="write frontier_<rung>.png into DIR")
    add_json_option(parser)


#: the options that say what to compute, which ``--merge`` reads from the folders instead
COMPUTE_OPTIONS = ("rungs", "profiles", "cases", "train_cases", "seed", "cpsat_limits",
                   "rollout_budgets", "policy", "workers", "backend", "address", "chunk",
                   "parts", "resume")


def _run_merge(args: argparse.Namespace) -> int:
    """``--merge DIR ...``: refuse the computing options (they are the folders'), merge."""
    from assemblyzoo.training.experiments.frontier_merge import merge_parts

    defaults = _defaults()
    for name in COMPUTE_OPTIONS:
        option = "--" + name.replace("_", "-")
        if getattr(args, name, None) != defaults.get(name):
            refuse_option(option, "does not apply with --merge (each folder's run has its own)")
    try:
        result = merge_parts(args.merge)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot is not None:
        from assemblyzoo.training.experiments.frontier_plot import plot_frontiers

        result["plots"] = plot_frontiers(result, args.plot)
    return finish(args, result, lib.format_table)


def _defaults() -> dict[str, Any]:
    """Each computing option's parsed value when not given (what ``--merge`` accepts)."""
    parser = argparse.ArgumentParser()
    configure(parser)
    return {k: v for k, v in vars(parser.parse_args([])).items() if k in COMPUTE_OPTIONS}


def run(args: argparse.Namespace) -> int:
    def parsed(value: object, parse: object) -> list:
        return value if isinstance(value, list) else parse(value)  # type: ignore[operator]

    if args.plot is not None and Path(args.plot).exists() and not Path(args.plot).is_dir():
        raise UsageError(f"--plot {args.plot} is a file, not a folder")
    if args.merge is not None:
        return _run_merge(args)
    if args.resume and args.parts is None:
        refuse_option("--resume", "needs --parts DIR (the folder of the run to continue)")
    if args.parts is not None and Path(args.parts).exists() and not Path(args.parts).is_dir():
        raise UsageError(f"--parts {args.parts} is a file, not a folder")
    lib.read_policies(args.policy)  # a bad file fails here, before any work
    try:
        params = lib.FrontierArgs(
            rungs=tuple(parsed(args.rungs, rungs)), profiles=tuple(parsed(args.profiles,
                                                                          profiles)),
            cases=args.cases, seed=args.seed, train_cases=args.train_cases,
            cpsat_limits=tuple(parsed(args.cpsat_limits, limits)),
            rollout_budgets=tuple(parsed(args.rollout_budgets, budgets)),
            policy_files=tuple(args.policy), chunk=args.chunk)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        result = on_backend(args, args.workers, lambda backend: lib.run_benchmark(
            params, progress_enabled(args), backend, args.parts, args.resume))
    except (KeyboardInterrupt, SystemError) as exc:
        from assemblyzoo.cli import interrupted

        if not interrupted(exc):  # Ctrl-C, also inside compiled code (cli.interrupted)
            raise
        print("interrupted" if args.parts is None else
              f"interrupted; finished parts are in {args.parts}/: rerun the same command with "
              f"--resume to continue", file=sys.stderr)
        return 130
    for part in result["meta"]["recomputed_parts"]:
        print(f"warning: recomputed part {part}", file=sys.stderr)
    if args.plot is not None:
        from assemblyzoo.training.experiments.frontier_plot import plot_frontiers

        result["plots"] = plot_frontiers(result, args.plot)
    return finish(args, result, lib.format_table)
