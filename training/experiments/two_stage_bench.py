"""``assemblyzoo bench two-stage``: seed B Ch. 3 experiments (§3.4.1, Tables 3.2-3.3).

N failure instances per COA; each instance is scheduled by the two-stage method, the same
without the market optimiser, and the greedy baseline. The failure-independent part of the
two-stage method (partitions and the offset nominal schedule) is computed once per COA and
timed separately (``plan_ms``); ``ms_*`` time one case from failures to finished schedule.
``--backend ray [--address ADDR]`` runs one Ray task per (COA, chunk of failure instances);
the instances are drawn in this process exactly as on the local backend, so the efficiencies
and violations are the same for the same seed, and each case is timed in its worker.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.progress import progress_bar
from assemblyzoo.seeding import child_sequences

#: seed B Table 3.2 (efficiency) and Table 3.3 (computation time), and §3.4.2's text
THESIS = {
    "two_stage": {"efficiency_mean": 0.985, "efficiency_std": 0.0092, "efficiency_min": 0.931,
                  "ms_mean": 122.5, "ms_max": 300.5, "leftover_cities_mean": 45.0},
    "no_optimisation": {"efficiency_mean": 0.96},
    "greedy": {"efficiency_mean": 0.850, "efficiency_std": 0.0427, "efficiency_min": 0.724,
               "ms_mean": 104.9, "ms_max": 170.31},
}
KEYS = {"two-stage": "two_stage", "no-optimisation": "no_optimisation", "greedy": "greedy"}


#: per-case schedule stats (envs/wing/schedule.py) summarised as means, where the method has them
CASE_STATS = {"sales": "sales_mean", "cities": "leftover_cities_mean",
              "initial_fallback": "initial_fallback_rate",
              "initial_unsafe": "initial_unsafe_mean"}


def _summary(eff: list[float], ms: list[float], violations: int,
             cpu_ms: list[float] | None = None,
             stats: dict[str, list[float]] | None = None) -> dict[str, float]:
    return {
        "efficiency_mean": float(np.mean(eff)),
        "efficiency_std": float(np.std(eff)),
        "efficiency_min": float(np.min(eff)),
        "ms_median": float(np.median(ms)),
        "ms_max": float(np.max(ms)),
        "separation_violations": int(violations),
        **({"cpu_ms_median": float(np.median(cpu_ms))} if cpu_ms else {}),
        **{CASE_STATS[k]: float(np.mean(v)) for k, v in (stats or {}).items() if v},
    }


#: failure instances per task on a backend other than this process (a task also pays for its
#: COA's plan and warm-up once per worker process)
CHUNK = 25

#: this process's nominal plans, keyed by (run token, COA): (plan, plan_ms), warmed up. Only
#: the current run's entries are kept, so every run times its plans afresh in every process.
_PLANS: dict[tuple[str, int], tuple[Any, float]] = {}


def _plan(token: str, coa: int, profile: str, overlap_fraction: float | None = None
          ) -> tuple[Any, float]:
    """The COA's nominal plan and the ms it took, computed once per run in this process, then
    warmed up (numba compilation / cache load) on a throw-away instance, not timed."""
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import METHODS, run_case
    from assemblyzoo.envs.wing.two_stage import PlanParams, nominal_plan

    key = (token, coa)
    if key not in _PLANS:
        for other in [k for k in _PLANS if k[0] != token]:
            del _PLANS[other]
        cell = wing_cell(coa)
        t0 = time.perf_counter()
        params = PlanParams() if overlap_fraction is None else \
            PlanParams(overlap_fraction=overlap_fraction)
        plan = nominal_plan(cell, params)
        plan_ms = 1e3 * (time.perf_counter() - t0)
        warm = sample_failures(profile, cell.n_robots, np.random.default_rng(-1 % 2**32))
        for m in METHODS:
            run_case(plan, warm, m)
        _PLANS[key] = (plan, plan_ms)
    return _PLANS[key]


#: (run token, COA, profile, failures, overlap fraction or None for the default)
ChunkTask = tuple[str, int, str, tuple[Any, ...], float | None]


def run_chunk(task: ChunkTask, progress: Callable[[], None] | None = None) -> dict[str, Any]:
    """One task: every method on each failure instance of ``task``, each case timed on its own
    in the process that runs it. Returns per method the per-case efficiencies, wall and CPU ms
    and violation flags (in instance order), and the COA's ``plan_ms`` in this process."""
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import METHODS, run_case
    from assemblyzoo.planners.scheduling.separation import separation_violations

    token, coa, profile, instances, fraction = task
    plan, plan_ms = _plan(token, coa, profile, fraction)
    threshold = wing_cell(coa).separation_threshold
    out: dict[str, Any] = {"plan_ms": plan_ms, "eff": {}, "ms": {}, "cpu": {}, "bad": {},
                           "stats": {}}
    for m in METHODS:
        for k in ("eff", "ms", "cpu", "bad"):
            out[k][m] = []
        out["stats"][m] = {k: [] for k in CASE_STATS}
    for failures in instances:
        for m in METHODS:
            t, p = time.perf_counter(), time.process_time()
            sched = run_case(plan, failures, m)
            out["ms"][m].append(1e3 * (time.perf_counter() - t))
            out["cpu"][m].append(1e3 * (time.process_time() - p))
            out["eff"][m].append(sched.efficiency)
            out["bad"][m].append(int(separation_violations(sched.timelines, threshold) > 0))
            for k in CASE_STATS:
                if k in sched.stats:
                    out["stats"][m][k].append(float(sched.stats[k]))
        if progress:
            progress()
    return out


@dataclass(frozen=True, slots=True)
class TwoStageBenchArgs:
    """The parameters of ``bench two-stage`` (its CLI options of the same names)."""

    cases: int = 100
    coas: tuple[int, ...] = (1, 2, 3, 4, 5)
    profile: str = "ch4-1"
    seed: int = 0
    overlap_fraction: float | None = None


def run_benchmark(args: TwoStageBenchArgs, progress: bool = False, backend: Any = None
                  ) -> dict[str, Any]:
    """Run the benchmark and return its JSON-ready result.

    ``overlap_fraction`` sets ``PlanParams.overlap_fraction`` (None: its default), the share
    of the overlap region relegated to the leftover stage (seed B §3.3).

    ``backend`` None (or a one-worker local backend) runs every case in this process, one COA
    after the other; any other backend gets one task per (COA, chunk of failure instances).
    The instances are drawn here, in the same order either way, so the efficiencies and
    violations never depend on the backend; ``ms_*`` time single cases in whichever process
    runs them, ``plan_ms`` is the COA's plan time in the process that ran its first chunk.
    """
    cases, coas, profile, seed = args.cases, list(args.coas), args.profile, args.seed
    overlap_fraction = args.overlap_fraction
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import METHODS
    from assemblyzoo.envs.wing.two_stage import PlanParams

    if cases < 1:
        raise ValueError(f"--cases must be >= 1, got {cases}")
    in_process = backend is None or (backend.name == "local" and backend.workers == 1)
    chunk = cases if in_process else min(CHUNK, -(-cases // max(1, backend.workers)))
    token = uuid.uuid4().hex
    seqs = child_sequences(seed, max(coas))
    tasks: list[ChunkTask] = []
    for coa in coas:
        n_robots = wing_cell(coa).n_robots
        rng = np.random.default_rng(seqs[coa - 1])
        instances = [sample_failures(profile, n_robots, rng) for _ in range(cases)]
        tasks += [(token, coa, profile, tuple(instances[lo:lo + chunk]), overlap_fraction)
                  for lo in range(0, cases, chunk)]
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    bar = progress_bar(total=cases * len(coas), enabled=progress, desc="two-stage bench")
    if in_process:
        for i, task in enumerate(tasks):
            results[i] = run_chunk(task, bar.update)
    else:
        for i, res in backend.imap_unordered(run_chunk, tasks):
            results[i] = res
            bar.update(len(tasks[i][3]))
    bar.close()
    _PLANS.clear()
    eff: dict[str, list[float]] = {m: [] for m in METHODS}
    ms: dict[str, list[float]] = {m: [] for m in METHODS}
    cpu: dict[str, list[float]] = {m: [] for m in METHODS}
    bad = dict.fromkeys(METHODS, 0)
    stats: dict[str, dict[str, list[float]]] = {m: {k: [] for k in CASE_STATS} for m in METHODS}
    per_coa: dict[str, Any] = {}
    for coa in coas:
        mine = [r for t, r in zip(tasks, results, strict=True) if t[1] == coa]
        assert all(r is not None for r in mine)
        c = {k: {m: [v for r in mine for v in r[k][m]] for m in METHODS}  # type: ignore[index]
             for k in ("eff", "ms", "cpu", "bad")}
        c_stats = {m: {k: [v for r in mine for v in r["stats"][m][k]]  # type: ignore[index]
                       for k in CASE_STATS} for m in METHODS}
        per_coa[str(coa)] = {KEYS[m]: _summary(c["eff"][m], c["ms"][m], sum(c["bad"][m]),
                                               c["cpu"][m], c_stats[m])
                             for m in METHODS}
        per_coa[str(coa)]["plan_ms"] = mine[0]["plan_ms"]  # type: ignore[index]
        for m in METHODS:
            eff[m] += c["eff"][m]
            ms[m] += c["ms"][m]
            cpu[m] += c["cpu"][m]
            bad[m] += sum(c["bad"][m])
            for k in CASE_STATS:
                stats[m][k] += c_stats[m][k]
    fraction = PlanParams().overlap_fraction if overlap_fraction is None else overlap_fraction
    return {
        "benchmark": "two-stage",
        "cases_per_coa": cases,
        "coas": coas,
        "profile": profile,
        "seed": seed,
        "overlap_fraction": float(fraction),
        "methods": {KEYS[m]: _summary(eff[m], ms[m], bad[m], cpu[m], stats[m]) for m in METHODS},
        "per_coa": per_coa,
        "thesis": THESIS,
        "note": "separation_violations counts schedules with any violation; ms_* time one "
                "case with the COA's nominal plan precomputed (plan_ms per COA); "
                "sales_mean: market sales per case, leftover_cities_mean: cities per case, "
                "initial_fallback_rate: share of cases whose §3.3.1 initial leftover schedule "
                "needed the repair, initial_unsafe_mean: cities it left unsafe per case.",
    }


def format_table(result: dict[str, Any]) -> str:
    """The result beside seed B Tables 3.2-3.3, as text."""
    lines = [f"Seed B Ch. 3 two-stage benchmark: {result['cases_per_coa']} cases x COAs "
             f"{result['coas']}, profile {result['profile']}, seed {result['seed']}",
             f"{'method':<16}{'eff mean':>9}{'± std':>8}{'min':>8}{'thesis':>16}"
             f"{'ms med':>8}{'ms max':>8}{'cpu ms':>8}{'viol':>6}"]
    for key, row in result["methods"].items():
        th = THESIS[key]
        thesis = f"{th['efficiency_mean']:.1%}" + (
            f" ± {th['efficiency_std']:.1%}" if "efficiency_std" in th else "")
        lines.append(f"{key:<16}{row['efficiency_mean']:>9.2%}{row['efficiency_std']:>8.2%}"
                     f"{row['efficiency_min']:>8.2%}{thesis:>16}{row['ms_median']:>8.2f}"
                     f"{row['ms_max']:>8.2f}{row['cpu_ms_median']:>8.2f}"
                     f"{row['separation_violations']:>6d}")
    ts = result["methods"]["two_stage"]
    if "sales_mean" in ts:
        lines.append(f"two-stage leftover stage (overlap fraction {result['overlap_fraction']}): "
                     f"{ts['leftover_cities_mean']:.1f} cities per case (thesis ≈ 45), "
                     f"{ts['sales_mean']:.2f} market sales per case, §3.3.1 start repaired in "
                     f"{ts['initial_fallback_rate']:.0%} of cases, "
                     f"{ts['initial_unsafe_mean']:.3f} unsafe cities per case")
    lines.append("per COA (mean efficiency): " + "; ".join(
        f"COA {c}: " + ", ".join(f"{k} {v['efficiency_mean']:.2%}" for k, v in r.items()
                                 if isinstance(v, dict))
        for c, r in result["per_coa"].items()))
    return "\n".join(lines)
