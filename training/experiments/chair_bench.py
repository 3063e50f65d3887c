"""``assemblyzoo bench chair``: seed A §V-A, the chair experiment (Fig. 5) and solver ratios.

Precomputes (or loads) the chair's CSP, proves the optimum with CP-SAT, runs seed A Alg. 1
``--runs`` times with seeds ``seed .. seed + runs - 1`` and reports, per run, the time and work
to every improvement; then times our MRV + FC backtracking against python-constraint (if
installed) and CP-SAT on the same per-operation CSPs. Times are wall-clock seconds of this
machine (the planners' budgets are work counts; ``--time-limit`` is a wall-clock cap per run).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.progress import progress_bar

PAPER = {"runs": 20, "optimal_runs": 17, "optimum_regrasps": 1, "all_regrasps_seconds": 4.0,
         "naive": "over the one-hour limit in 5 of 5 runs"}


@dataclass(frozen=True, slots=True)
class ChairBenchArgs:
    """Parameters of :func:`run_benchmark` (the options of ``assemblyzoo bench chair``)."""

    runs: int = 20
    """Alg. 1 runs; planner seeds ``seed .. seed + runs - 1`` (>= 1)"""
    seed: int = 0
    """first planner seed"""
    budget: int = 2_000_000
    """work budget per run (assignments + min-conflicts steps)"""
    time_limit: float = 60.0
    """wall-clock cap per run (s)"""
    method: str = "min-conflicts"
    """local search of Alg. 1 line 9: ``min-conflicts`` or ``backtracking``"""
    sampling_seed: int = 0
    """seed of the grasp / base sampling (the problem instance)"""
    no_cache: bool = False
    """recompute the precomputed tables instead of loading them"""
    plot: str | None = "runs/chair_fig5.png"
    """Fig. 5 plot (PNG); None or empty: no plot"""
    repeats: int = 5
    """timing repeats of the per-operation solver comparison (>= 1)"""


def run_alg1(csp: Any, seed: int, budget: int, time_limit: float, method: str
             ) -> list[dict[str, float]]:
    """One Alg. 1 run: [{regrasps, seconds, work}] for every reported plan."""
    from assemblyzoo.planners.csp.anytime import anytime_regrasp

    curve = []
    t0 = time.perf_counter()
    def stop() -> bool:
        return time.perf_counter() - t0 > time_limit

    for r in anytime_regrasp(csp, np.random.default_rng(seed), budget=budget, method=method,
                             stop=stop):
        curve.append({"regrasps": r.regrasps, "seconds": time.perf_counter() - t0,
                      "work": r.stats.work})
    return curve


def _group_csp(csp: Any, g: int) -> Any:
    from assemblyzoo.planners.csp.model import make_csp

    members = list(csp.group_variables(g))
    pos = {v: k for k, v in enumerate(members)}
    cons = [(pos[i], pos[j], csp.allowed(i, j)) for i, j in csp.edges if i in pos and j in pos]
    return make_csp([csp.domain_sizes[v] for v in members], cons,
                    [csp.unary[v] for v in members])


def _python_constraint_solve(sub: Any) -> bool:
    import constraint

    prob = constraint.Problem(constraint.BacktrackingSolver(forwardcheck=True))
    for v in range(sub.n_vars):
        prob.addVariable(v, np.flatnonzero(sub.unary[v]).tolist())
    for i, j in sub.edges:
        table = sub.allowed(i, j)
        prob.addConstraint(lambda a, b, t=table: bool(t[a, b]), (i, j))
    return prob.getSolution() is not None


def _best_time(fn: Any, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return float(best)


def solver_comparison(csp: Any, repeats: int) -> dict[str, Any]:
    """Seconds (best of ``repeats``) to solve every per-operation CSP, per solver."""
    from assemblyzoo.planners.csp.backtracking import backtracking_search
    from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps
    from assemblyzoo.planners.csp.model import BitIndex

    subs = [_group_csp(csp, g) for g in sorted(set(csp.groups))]
    ours = sum(_best_time(lambda s=s: backtracking_search(s), repeats) for s in subs)
    indexed = [(s, BitIndex(s)) for s in subs]
    search = sum(_best_time(lambda s=s, i=i: backtracking_search(s, index=i), repeats)
                 for s, i in indexed)
    cpsat = sum(_best_time(lambda s=s: cpsat_min_regrasps(s, workers=1), repeats)
                for s in subs)
    try:
        import constraint  # noqa: F401

        pyc = sum(_best_time(lambda s=s: _python_constraint_solve(s), repeats) for s in subs)
    except ImportError:
        pyc = None
    return {"operations": len(subs), "ours_seconds": ours, "ours_search_seconds": search,
            "cpsat_seconds": cpsat,
            "python_constraint_seconds": pyc,
            "cpsat_over_ours": cpsat / ours,
            "python_constraint_over_ours": None if pyc is None else pyc / ours}


def plot_fig5(runs: list[list[dict[str, float]]], optimum: int | None, path: str) -> None:
    """Seed A Fig. 5: mean time (± std) to reach each regrasp count, optimal runs apart."""
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    groups: dict[int, list[list[dict[str, float]]]] = {}
    for curve in runs:
        groups.setdefault(int(curve[-1]["regrasps"]), []).append(curve)
    for final, curves in sorted(groups.items()):
        counts = sorted({p["regrasps"] for c in curves for p in c}, reverse=True)
        mean, std = [], []
        for n in counts:
            ts = [min((p["seconds"] for p in c if p["regrasps"] <= n), default=np.nan)
                  for c in curves]
            mean.append(np.nanmean(ts))
            std.append(np.nanstd(ts))
        label = f"{len(curves)} runs ending at {final} regrasp(s)"
        if final == optimum:
            label += " (optimum)"
        ax.errorbar(mean, counts, xerr=std, fmt="o", capsize=3, label=label)
    ax.set_xlabel("planning time (s)")
    ax.set_ylabel("regrasps in the plan")
    ax.set_title("Chair: seed A Alg. 1, regrasps vs time (cf. seed A Fig. 5)")
    ax.legend(loc="upper right")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_benchmark(args: ChairBenchArgs, progress: bool = False) -> dict[str, Any]:
    """Seed A §V-A (Fig. 5): the JSON-ready result; writes the plot when ``args.plot``."""
    from assemblyzoo.envs.chair.problem import build_problem, task_for
    from assemblyzoo.envs.chair.stairs_grid import scaling_params
    from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps
    from assemblyzoo.training.experiments.scaling_bench import warm_up

    if args.runs < 1:
        raise ValueError(f"--runs must be >= 1, got {args.runs}")
    t0 = time.perf_counter()
    problem = build_problem(task_for("chair"), scaling_params("chair", args.sampling_seed),
                            use_cache=not args.no_cache, progress=progress)
    load_seconds = time.perf_counter() - t0
    cp = cpsat_min_regrasps(problem.csp, time_limit=120, workers=1)
    warm_up()  # numba's kernels compiled before the first timed run, not inside it
    runs = []
    for s in progress_bar(range(args.seed, args.seed + args.runs), enabled=progress,
                  desc="chair Alg. 1 runs"):
        runs.append(run_alg1(problem.csp, s, args.budget, args.time_limit, args.method))
    finals = [c[-1]["regrasps"] for c in runs]
    to_opt = [next(p["seconds"] for p in c if p["regrasps"] == cp.regrasps)
              for c in runs if cp.regrasps is not None and c[-1]["regrasps"] == cp.regrasps]
    result = {
        "benchmark": "chair", "runs": args.runs, "seed": args.seed, "method": args.method,
        "budget": args.budget, "time_limit_seconds": args.time_limit,
        "sampling": problem.params.as_dict(),
        "domain_sizes": list(problem.csp.domain_sizes),
        "optimum_regrasps": cp.regrasps, "cpsat_status": cp.status,
        "cpsat_seconds": cp.wall_seconds,
        "optimal_runs": sum(f == cp.regrasps for f in finals),
        "final_regrasps": finals,
        "all_regrasps_seconds_median": float(np.median([c[0]["seconds"] for c in runs])),
        "time_to_optimum_seconds_median": float(np.median(to_opt)) if to_opt else None,
        "time_to_final_seconds_median": float(np.median([c[-1]["seconds"] for c in runs])),
        "work_to_final_median": float(np.median([c[-1]["work"] for c in runs])),
        "precompute_seconds": problem.precompute_seconds,
        "precompute_from_cache": problem.from_cache, "load_seconds": load_seconds,
        "curves": runs,
        "per_operation_solvers": solver_comparison(problem.csp, args.repeats),
        "paper": PAPER, "plot": args.plot,
    }
    if args.plot:
        plot_fig5(runs, cp.regrasps, args.plot)
    return result


def format_table(r: dict[str, Any]) -> str:
    cmp_ = r["per_operation_solvers"]
    pyc = cmp_["python_constraint_over_ours"]
    opt = r["time_to_optimum_seconds_median"]
    return "\n".join([
        f"Chair (seed A §V-A): {r['runs']} runs of Alg. 1 ({r['method']}), "
        f"precompute {r['precompute_seconds']:.2f} s"
        + (" (cached)" if r["precompute_from_cache"] else ""),
        f"  CP-SAT optimum: {r['optimum_regrasps']} regrasp(s) ({r['cpsat_status']}, "
        f"{r['cpsat_seconds']:.3f} s)   paper: 1",
        f"  runs at the optimum: {r['optimal_runs']} of {r['runs']}   paper: 17 of 20",
        f"  final regrasps per run: {r['final_regrasps']}",
        f"  all-regrasps plan: median {r['all_regrasps_seconds_median'] * 1e3:.2f} ms   "
        "paper: about 4 s",
        "  time to the optimum: " + ("n/a" if opt is None else f"median {opt * 1e3:.1f} ms"),
        f"  per-operation CSPs ({cmp_['operations']}): ours {cmp_['ours_seconds'] * 1e3:.2f} ms"
        f" ({cmp_['ours_search_seconds'] * 1e3:.2f} ms search with the bitset index built),"
        f" CP-SAT x{cmp_['cpsat_over_ours']:.1f}"
        + ("" if pyc is None else f", python-constraint x{pyc:.1f}"),
    ])
