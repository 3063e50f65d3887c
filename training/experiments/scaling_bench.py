"""``assemblyzoo bench scaling``: seed A §V-B, Table I (Stairs-N and Grid-NxN).

For each problem: the cached precompute, ``--runs`` runs of Alg. 1 (min-conflicts) each capped
at ``--time-limit`` wall-clock seconds, the naive CSP of seed A §IV in a child process killed at
``--naive-limit`` seconds (``naive_seconds`` null when it did not finish), and CP-SAT's best
plan within ``--cpsat-limit`` seconds. ``seconds_per_transfer`` of a run is the time of its last
improvement divided by the transfers it solved (seed A: "average time ... to solve one
transfer constraint").
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

DEFAULT_PROBLEMS = "stairs-4,stairs-9,stairs-16,stairs-25,grid-2,grid-3"


@dataclass(frozen=True, slots=True)
class ScalingBenchArgs:
    """Parameters of :func:`run_benchmark` (the options of ``assemblyzoo bench scaling``)."""

    problems: tuple[str, ...] = tuple(DEFAULT_PROBLEMS.split(","))
    """task names, each ``stairs-N`` or ``grid-N`` (seed A Table I rows)"""
    runs: int = 10
    """Alg. 1 runs per problem; planner seeds ``seed .. seed + runs - 1``"""
    seed: int = 0
    """first planner seed"""
    time_limit: float = 60.0
    """wall-clock cap of one Alg. 1 run (s)"""
    naive_limit: float = 60.0
    """wall-clock limit of the naive CSP (s); 0 skips it"""
    cpsat_limit: float = 60.0
    """CP-SAT time limit (s); 0 skips it"""
    budget: int = 10**9
    """work budget per run"""
    no_cache: bool = False
    """recompute the precomputed tables instead of loading them"""


def _naive_child(csp: Any, queue: Any) -> None:
    from assemblyzoo.planners.csp.naive import naive_csp

    t = time.perf_counter()
    res = naive_csp(csp)
    queue.put((res.status, res.regrasps, time.perf_counter() - t))


def naive_with_limit(csp: Any, limit: float) -> dict[str, Any]:
    """The naive CSP in a forked child, killed after ``limit`` s."""
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_naive_child, args=(csp, queue), daemon=True)
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return {"naive_seconds": None, "naive_regrasps": None, "naive_status": "time limit"}
    status, regrasps, seconds = queue.get(timeout=5)
    return {"naive_seconds": seconds, "naive_regrasps": regrasps, "naive_status": status}


def run_problem(name: str, args: ScalingBenchArgs, progress: bool = False) -> dict[str, Any]:
    """One row of seed A Table I for the task ``name`` (``args.problems`` is not read)."""
    from assemblyzoo.envs.chair.stairs_grid import TABLE_I, scaling_problem
    from assemblyzoo.planners.csp.anytime import UnsatisfiableError, anytime_regrasp
    from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps

    problem = scaling_problem(name, use_cache=not args.no_cache, progress=progress)
    csp = problem.csp
    total = len(csp.transfers)
    solved, per_transfer, curves = [], [], []
    for s in range(args.seed, args.seed + args.runs):
        t0 = time.perf_counter()
        curve = []

        def stop(t0: float = t0) -> bool:
            return time.perf_counter() - t0 > args.time_limit

        try:
            for r in anytime_regrasp(csp, np.random.default_rng(s), budget=args.budget,
                                     stop=stop):
                curve.append((r.regrasps, time.perf_counter() - t0))
        except UnsatisfiableError as err:  # a row that says why, not a lost table
            return {"problem": name, "transfers_total": total, "error": str(err),
                    "transfers_solved_mean": 0.0, "seconds_per_transfer_mean": None,
                    "naive_seconds": None, "cpsat_best": None,
                    "paper": TABLE_I.get(name if name in TABLE_I else name.split("x")[0])}
        n_solved = total - curve[-1][0]
        solved.append(n_solved)
        per_transfer.append(curve[-1][1] / n_solved if n_solved else None)
        curves.append(curve)
    row: dict[str, Any] = {
        "problem": name, "transfers_total": total,
        "transfers_solved_mean": float(np.mean(solved)),
        "transfers_solved": solved,
        "seconds_per_transfer_mean": float(np.mean([p for p in per_transfer if p is not None]))
        if any(p is not None for p in per_transfer) else None,
        "time_limit_seconds": args.time_limit, "runs": args.runs,
        "precompute_seconds": problem.precompute_seconds,
        "precompute_from_cache": problem.from_cache,
        "domain_sizes_max": int(max(csp.domain_sizes)), "variables": csp.n_vars,
        "curves": curves,
    }
    if args.naive_limit > 0:
        row |= naive_with_limit(csp, args.naive_limit)
        row["naive_limit_seconds"] = args.naive_limit
    else:
        row |= {"naive_seconds": None, "naive_status": "skipped"}
    if args.cpsat_limit > 0:
        cp = cpsat_min_regrasps(csp, time_limit=args.cpsat_limit, workers=1)
        row |= {"cpsat_best": None if cp.regrasps is None else total - cp.regrasps,
                "cpsat_status": cp.status,
                "cpsat_upper_bound": None if cp.bound is None else total - cp.bound}
    else:
        row |= {"cpsat_best": None, "cpsat_status": "skipped"}
    key = name if name in TABLE_I else name.split("x")[0]
    row["paper"] = TABLE_I.get(key)
    return row


def run_benchmark(args: ScalingBenchArgs, progress: bool = False) -> dict[str, Any]:
    """Seed A §V-B (Table I): one row per problem of ``args.problems``, in order."""
    from tqdm import tqdm

    rows = [run_problem(name, args, progress)
            for name in tqdm(args.problems, disable=not progress, desc="scaling problems")]
    return {"benchmark": "scaling", "rows": rows, "seed": args.seed,
            "note": "times are wall-clock seconds on this machine; the paper's are theirs"}


def format_table(result: dict[str, Any]) -> str:
    lines = ["Seed A Table I: transfers solved (mean of runs) / total, s per transfer, naive s",
             f"{'problem':<11}{'solved':>14}{'paper':>14}{'s/transfer':>12}{'paper':>8}"
             f"{'naive s':>10}{'paper':>8}{'CP-SAT':>8}"]
    for r in result["rows"]:
        p = r["paper"] or {}
        naive = "-" if r["naive_seconds"] is None else f"{r['naive_seconds']:.2f}"
        pn = p.get("naive_seconds")
        spt = r["seconds_per_transfer_mean"]
        lines.append(
            f"{r['problem']:<11}{r['transfers_solved_mean']:>8.1f} of {r['transfers_total']:<3}"
            f"{p.get('transfers_solved_mean', '-'):>8} of {p.get('transfers_total', '-'):<3}"
            f"{'-' if spt is None else f'{spt:.4f}':>12}"
            f"{p.get('seconds_per_transfer_mean', '-'):>8}{naive:>10}"
            f"{'-' if pn is None else pn:>8}{str(r.get('cpsat_best')):>8}")
    return "\n".join(lines)
