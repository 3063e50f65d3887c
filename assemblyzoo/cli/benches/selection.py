"""``assemblyzoo bench selection``: its options, ``--json`` and progress switches over
``training/experiments/selection_bench.py``."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from assemblyzoo.cli.common import (
    add_json_option,
    existing_file,
    finish,
    int_at_least,
    positive_int,
    profile_set,
    seed_int,
)
from assemblyzoo.training.experiments import selection_bench as lib


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", type=existing_file, default=None,
                        help="a SPIA dataset (Parquet); default: generate --cases cases of "
                             "--profile")
    parser.add_argument("--profile", type=profile_set, default="ch5-1",
                        help="failure profile (ch5-1, ch5-2)")
    parser.add_argument("--cases", type=positive_int, default=1000, help="cases to generate")
    parser.add_argument("--seed", type=seed_int, default=0, help="dataset, split and selector seed")
    parser.add_argument("--folds", type=int_at_least(2), default=5, help="k of the k-fold CV")
    parser.add_argument("--plot", default=None,
                        help="Fig. 5.6-like PNG (default runs/selection_<profile>_s<seed>.png)")
    parser.add_argument("--extended", action="store_true",
                        help="also a forest on Table 5.3 + the extended tool / reach variables "
                             "(policies.case_features; regenerates every case from its seed)")
    parser.add_argument("--synthetic", action="store_true",
                        help="planted synthetic data instead of SPIA (a smoke test, not seed B)")
    add_json_option(parser)


def _load(args: argparse.Namespace) -> tuple[np.ndarray, np.ndarray, str, str, Any]:
    from assemblyzoo.policies.features import load_dataset, validate_frame

    if args.data:
        x, y, frame = load_dataset(args.data)
        profiles = sorted({str(v) for v in frame["profile"]})
        return x, y, ",".join(profiles), str(args.data), frame
    if args.synthetic:
        from assemblyzoo.policies.synthetic import synthetic_frame

        frame = synthetic_frame(args.cases, args.seed)
        x, y = validate_frame(frame, "synthetic")
        return x, y, "synthetic", "synthetic (planted, not seed B)", frame
    from assemblyzoo.training.datasets import spia_dataset  # the SPIA issue's module

    frame = spia_dataset.generate(args.profile, args.cases, args.seed)
    source = f"generated spia {args.profile} x {args.cases} seed {args.seed}"
    x, y = validate_frame(frame, source)
    return x, y, args.profile, source, frame


def run(args: argparse.Namespace) -> int:
    x, y, profile, source, frame = _load(args)
    plot = args.plot or f"runs/selection_{profile.replace(',', '+')}_s{args.seed}.png"
    extended = None
    if args.extended:
        from assemblyzoo.training.datasets.spia_dataset import extended_features_for_frame

        extended = extended_features_for_frame(frame)
    params = lib.SelectionBenchArgs(profile=profile, seed=args.seed, folds=args.folds,
                                    plot=plot)
    result = lib.run_benchmark(x, y, params, extended=extended)
    result["source"] = source
    return finish(args, result, lib.format_tables)
