"""``assemblyzoo bench scaling``: seed A §V-B, Table I (Stairs-N and Grid-NxN).

For each problem: the cached precompute, ``--runs`` runs of Alg. 1 (min-conflicts) each capped
at ``--time-limit`` wall-clock seconds, the naive CSP of seed A §IV in a child process killed at
``--naive-limit`` seconds (``naive_seconds`` null when it did not finish), and CP-SAT's best
plan within ``--cpsat-limit`` seconds. ``seconds_per_transfer`` of a run is the time of its last
improvement divided by the transfers it solved (seed A: "average time ... to solve one
transfer constraint").

Issue 17 columns of every row: ``optimum_regrasps`` (CP-SAT's proven minimum, or the stored
optimum of a clutter instance), ``regrasps_at_seconds`` (what Alg. 1 holds at 0.1 / 1 / 10 / 60
s of its run, mean over runs; checkpoints past ``--time-limit`` are left out: the anytime
curve), ``backtracking`` (Alg. 1 with backtracking as its local search, same runs and cap),
``below_optimum`` (reports with fewer regrasps than the proven optimum: must be 0) and
``precompute_seconds`` (the collision tables; no other time includes them). ``--family`` runs
the clutter difficulty family of ``envs/chair/difficulty.py`` instead, the naive CSP under the
same cap as Alg. 1.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

DEFAULT_PROBLEMS = "stairs-4,stairs-9,stairs-16,stairs-25,grid-2,grid-3"
CHECKPOINTS = (0.1, 1.0, 10.0, 60.0)  # s of an Alg. 1 run: the anytime curve's columns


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
    family: bool = False
    """run the clutter difficulty family (``envs/chair/difficulty.FAMILY``), not ``problems``"""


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


def warm_up() -> None:
    """Compile (or load) the local-search kernels before any run is timed: the first run of a
    process would otherwise spend its cap in numba, not in Alg. 1."""
    from assemblyzoo.planners.csp.anytime import anytime_regrasp
    from assemblyzoo.planners.csp.toy import random_sequential_csp

    for k in range(3):
        csp = random_sequential_csp(np.random.default_rng(k), n_ops=4)
        for method in ("min-conflicts", "backtracking"):
            try:
                list(anytime_regrasp(csp, np.random.default_rng(k), budget=20_000,
                                     method=method))
            except ValueError:  # an unsatisfiable toy draw: the next one warms up
                pass


def alg1_curves(csp: Any, args: ScalingBenchArgs, method: str = "min-conflicts"
                ) -> list[list[tuple[int, float]]]:
    """(regrasps, s) of every report of ``args.runs`` Alg. 1 runs, each capped at
    ``args.time_limit`` s (the cap reaches inside backtracking searches too)."""
    from assemblyzoo.planners.csp.anytime import anytime_regrasp

    curves = []
    for s in range(args.seed, args.seed + args.runs):
        t0 = time.perf_counter()
        curve = []

        def stop(t0: float = t0) -> bool:
            return time.perf_counter() - t0 > args.time_limit

        for r in anytime_regrasp(csp, np.random.default_rng(s), budget=args.budget,
                                 method=method, stop=stop):
            curve.append((r.regrasps, time.perf_counter() - t0))
        curves.append(curve)
    return curves


def at_checkpoints(curves: list[list[tuple[int, float]]], time_limit: float
                   ) -> dict[str, float | None]:
    """Mean over runs of the regrasps held at each checkpoint within ``time_limit`` (None
    where some run had no plan yet)."""
    out: dict[str, float | None] = {}
    for t in (c for c in CHECKPOINTS if c <= time_limit):
        held = [next((g for g, s in reversed(c) if s <= t), None) for c in curves]
        got = [h for h in held if h is not None]
        out[f"{t:g}"] = float(np.mean(got)) if len(got) == len(held) else None
    return out


def _anytime_columns(csp: Any, curves: list[list[tuple[int, float]]], args: ScalingBenchArgs,
                     optimum: int | None) -> dict[str, Any]:
    """The issue 17 columns: the anytime curve, backtracking under the same cap, and the
    reports below the proven optimum (0 unless a planner is wrong)."""
    bt = alg1_curves(csp, args, "backtracking")
    below = 0 if optimum is None else sum(g < optimum for c in curves + bt for g, _ in c)
    return {"optimum_regrasps": optimum,
            "regrasps_at_seconds": at_checkpoints(curves, args.time_limit),
            "backtracking": {"regrasps_at_seconds": at_checkpoints(bt, args.time_limit),
                             "final_regrasps_mean": float(np.mean([c[-1][0] for c in bt]))},
            "below_optimum": below}


def run_problem(name: str, args: ScalingBenchArgs, progress: bool = False,
                problem: Any = None, optimum: int | None = None) -> dict[str, Any]:
    """One row of seed A Table I for the task ``name`` (``args.problems`` is not read), or of
    a given ``problem`` (a clutter instance) with its stored ``optimum``."""
    from assemblyzoo.envs.chair.stairs_grid import TABLE_I, scaling_problem
    from assemblyzoo.planners.csp.anytime import UnsatisfiableError
    from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps

    if problem is None:
        problem = scaling_problem(name, use_cache=not args.no_cache, progress=progress)
    csp = problem.csp
    total = len(csp.transfers)
    solved, per_transfer = [], []
    try:
        curves = alg1_curves(csp, args)
    except UnsatisfiableError as err:  # a row that says why, not a lost table
        return {"problem": name, "transfers_total": total, "error": str(err),
                "transfers_solved_mean": 0.0, "seconds_per_transfer_mean": None,
                "naive_seconds": None, "cpsat_best": None,
                "paper": TABLE_I.get(name if name in TABLE_I else name.split("x")[0])}
    for curve in curves:
        n_solved = total - curve[-1][0]
        solved.append(n_solved)
        per_transfer.append(curve[-1][1] / n_solved if n_solved else None)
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
        if optimum is None and cp.status == "optimal":
            optimum = cp.regrasps
    else:
        row |= {"cpsat_best": None, "cpsat_status": "skipped"}
    row |= _anytime_columns(csp, curves, args, optimum)
    key = name if name in TABLE_I else name.split("x")[0]
    row["paper"] = TABLE_I.get(key)
    return row


def family_rows(args: ScalingBenchArgs, progress: bool = False) -> list[dict[str, Any]]:
    """One row per clutter instance (the naive CSP under Alg. 1's cap)."""
    from dataclasses import replace

    from assemblyzoo.envs.chair.difficulty import FAMILY, clutter_problem
    from assemblyzoo.progress import progress_bar

    same_cap = replace(args, naive_limit=args.time_limit if args.naive_limit > 0 else 0.0)
    rows = []
    for inst in progress_bar(FAMILY, enabled=progress, desc="clutter instances"):
        problem = clutter_problem(inst.base, inst.level, inst.seed)
        row = run_problem(inst.name, same_cap, problem=problem, optimum=inst.optimum)
        rows.append({**row, "base": inst.base, "clutter_level": inst.level,
                     "paper": row["paper"] if inst.level == 0.0 else None})
    return rows


def run_benchmark(args: ScalingBenchArgs, progress: bool = False) -> dict[str, Any]:
    """Seed A §V-B (Table I): one row per problem of ``args.problems``, in order."""
    from assemblyzoo.progress import progress_bar

    warm_up()
    if args.family:
        rows = family_rows(args, progress)
    else:
        rows = [run_problem(name, args, progress)
                for name in progress_bar(args.problems, enabled=progress,
                                          desc="scaling problems")]
    return {"benchmark": "scaling", "rows": rows, "seed": args.seed, "family": args.family,
            "below_optimum": int(sum(r.get("below_optimum", 0) for r in rows)),
            "note": "times are wall-clock seconds on this machine; the paper's are theirs"}


def format_table(result: dict[str, Any]) -> str:
    """Table I beside the paper, then the anytime curve against the proven optimum."""
    lines = ["Seed A Table I: transfers solved (mean of runs) / total, s per transfer, naive s",
             f"{'problem':<15}{'solved':>14}{'paper':>14}{'s/transfer':>12}{'paper':>8}"
             f"{'naive s':>10}{'paper':>8}{'CP-SAT':>8}{'precompute s':>14}"]
    for r in result["rows"]:
        p = r["paper"] or {}
        naive = "-" if r["naive_seconds"] is None else f"{r['naive_seconds']:.2f}"
        pn = p.get("naive_seconds")
        spt = r["seconds_per_transfer_mean"]
        pre = r.get("precompute_seconds")
        lines.append(
            f"{r['problem']:<15}{r['transfers_solved_mean']:>8.1f} of {r['transfers_total']:<3}"
            f"{p.get('transfers_solved_mean', '-'):>8} of {p.get('transfers_total', '-'):<3}"
            f"{'-' if spt is None else f'{spt:.4f}':>12}"
            f"{p.get('seconds_per_transfer_mean', '-'):>8}{naive:>10}"
            f"{'-' if pn is None else pn:>8}{str(r.get('cpsat_best')):>8}"
            f"{'-' if pre is None else f'{pre:.1f}':>14}")
    marks = [f"{t:g}" for t in CHECKPOINTS]
    lines += ["", "Regrasps held at t s (mean of runs): Alg. 1 (min-conflicts) | backtracking; "
              "opt = proven minimum",
              f"{'problem':<15}{'opt':>5}" + "".join(f"{m + ' s':>8}" for m in marks)
              + " |" + "".join(f"{m + ' s':>8}" for m in marks)]

    def cells(at: dict[str, Any]) -> str:
        return "".join(f"{'-' if at.get(m) is None else f'{at[m]:.1f}':>8}" for m in marks)

    for r in result["rows"]:
        if "regrasps_at_seconds" not in r:
            continue
        opt = r.get("optimum_regrasps")
        lines.append(f"{r['problem']:<15}{'-' if opt is None else opt:>5}"
                     f"{cells(r['regrasps_at_seconds'])} |"
                     f"{cells(r['backtracking']['regrasps_at_seconds'])}")
    lines.append(f"reports below a proven optimum: {result.get('below_optimum', 0)}")
    return "\n".join(lines)
