"""``assemblyzoo bench two-stage``: seed B Ch. 3 experiments (§3.4.1, Tables 3.2-3.3).

N failure instances per COA; each instance is scheduled by the two-stage method, the same
without the market optimiser, and the greedy baseline. The failure-independent part of the
two-stage method (partitions and the offset nominal schedule) is computed once per COA and
timed separately (``plan_ms``); ``ms_*`` time one case from failures to finished schedule.
``--backend ray [--address ADDR]`` runs one Ray task per (COA, chunk of failure instances);
the instances are drawn in this process exactly as on the local backend, so the efficiencies
and violations are the same for the same seed, and each case is timed in its worker.

``--relegation``, ``--margin-test`` and ``--clearance`` set the readings of seed B §3.3 the
two-stage method uses (``two_stage.PlanParams``; None: its defaults); ``--alternatives`` runs
every combination of the three on the same failure instances and prints them side by side
(``run_alternatives``), the measurement behind the defaults (docs/decisions.md#wing-cell).
The leftover stage is counted per case as in §3.4.1: cities, holes and holes per city
(thesis: about 45 cities of 2 to 16 holes; "40 cities versus 400 holes", §3.4.2).
"""

from __future__ import annotations

import dataclasses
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
              "holes": "leftover_holes_mean", "initial_fallback": "initial_fallback_rate",
              "initial_unsafe": "initial_unsafe_mean"}
#: the readings of §3.3 that ``--alternatives`` crosses, each with its values (first: old)
ALTERNATIVES: dict[str, tuple[str, ...]] = {
    "margin_test": ("schedule", "buyer"),
    "clearance": ("alpha-d-ee", "d-ee"),
    "relegation": ("spanwise-band", "middle-spar"),
}


def case_stats(sched: Any) -> dict[str, float]:
    """The per-case figures of ``CASE_STATS`` that ``sched`` has: its schedule stats, and the
    leftover holes it counts from its cities."""
    out = {k: float(sched.stats[k]) for k in CASE_STATS if k in sched.stats}
    if "cities" in sched.stats:
        out["holes"] = float(sum(len(h) for h in sched.cities.holes))
    return out


def _summary(eff: list[float], ms: list[float], violations: int,
             cpu_ms: list[float] | None = None,
             stats: dict[str, list[float]] | None = None) -> dict[str, float]:
    stats = stats or {}
    per_city = ({"holes_per_city_mean": float(np.sum(stats["holes"]) / np.sum(stats["cities"]))}
                if stats.get("holes") and np.sum(stats.get("cities", [])) > 0 else {})
    return {
        "efficiency_mean": float(np.mean(eff)),
        "efficiency_std": float(np.std(eff)),
        "efficiency_min": float(np.min(eff)),
        "ms_median": float(np.median(ms)),
        "ms_max": float(np.max(ms)),
        "separation_violations": int(violations),
        **({"cpu_ms_median": float(np.median(cpu_ms))} if cpu_ms else {}),
        **{CASE_STATS[k]: float(np.mean(v)) for k, v in stats.items() if v},
        **per_city,
    }


#: failure instances per task on a backend other than this process (a task also pays for its
#: COA's plan and warm-up once per worker process)
CHUNK = 25

#: this process's nominal plans, keyed by (run token, COA, overrides): (plan, plan_ms), warmed up.
#: Only
#: the current run's entries are kept, so every run times its plans afresh in every process.
_PLANS: dict[tuple[str, int, Overrides], tuple[Any, float]] = {}


#: PlanParams fields a run overrides, as sorted (name, value) pairs (hashable, picklable)
Overrides = tuple[tuple[str, Any], ...]


def _plan(token: str, coa: int, profile: str, overrides: Overrides = ()) -> tuple[Any, float]:
    """The COA's nominal plan and the ms it took, computed once per run in this process, then
    warmed up (numba compilation / cache load) on a throw-away instance, not timed."""
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import METHODS, run_case
    from assemblyzoo.envs.wing.two_stage import PlanParams, nominal_plan

    key = (token, coa, overrides)
    if key not in _PLANS:
        for other in [k for k in _PLANS if k[0] != token]:
            del _PLANS[other]
        cell = wing_cell(coa)
        t0 = time.perf_counter()
        plan = nominal_plan(cell, PlanParams(**dict(overrides)))
        plan_ms = 1e3 * (time.perf_counter() - t0)
        warm = sample_failures(profile, cell.n_robots, np.random.default_rng(-1 % 2**32))
        for m in METHODS:
            run_case(plan, warm, m)
        _PLANS[key] = (plan, plan_ms)
    return _PLANS[key]


#: (run token, COA, profile, failures, PlanParams overrides)
ChunkTask = tuple[str, int, str, tuple[Any, ...], Overrides]


def run_chunk(task: ChunkTask, progress: Callable[[], None] | None = None) -> dict[str, Any]:
    """One task: every method on each failure instance of ``task``, each case timed on its own
    in the process that runs it. Returns per method the per-case efficiencies, wall and CPU ms
    and violation flags (in instance order), and the COA's ``plan_ms`` in this process."""
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.schedule import METHODS, run_case
    from assemblyzoo.planners.scheduling.separation import separation_violations

    token, coa, profile, instances, overrides = task
    plan, plan_ms = _plan(token, coa, profile, overrides)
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
            for k, v in case_stats(sched).items():
                out["stats"][m][k].append(v)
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
    relegation: str | None = None
    margin_test: str | None = None
    clearance: str | None = None
    band_split: str | None = None
    band_width: float | None = None

    def overrides(self) -> Overrides:
        """The ``PlanParams`` fields this run sets (the others keep their defaults)."""
        given = {"overlap_fraction": self.overlap_fraction, "relegation": self.relegation,
                 "margin_test": self.margin_test, "clearance": self.clearance,
                 "band_split": self.band_split, "band_width": self.band_width}
        return tuple(sorted((k, v) for k, v in given.items() if v is not None))


def run_benchmark(args: TwoStageBenchArgs, progress: bool = False, backend: Any = None
                  ) -> dict[str, Any]:
    """Run the benchmark and return its JSON-ready result.

    ``overlap_fraction``, ``relegation``, ``margin_test``, ``clearance``, ``band_split`` and
    ``band_width`` set the ``PlanParams`` fields of those names (None: their defaults; seed B
    §3.3).

    ``backend`` None (or a one-worker local backend) runs every case in this process, one COA
    after the other; any other backend gets one task per (COA, chunk of failure instances).
    The instances are drawn here, in the same order either way, so the efficiencies and
    violations never depend on the backend; ``ms_*`` time single cases in whichever process
    runs them, ``plan_ms`` is the COA's plan time in the process that ran its first chunk.
    """
    cases, coas, profile, seed = args.cases, list(args.coas), args.profile, args.seed
    overrides = args.overrides()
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
        tasks += [(token, coa, profile, tuple(instances[lo:lo + chunk]), overrides)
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
    params = PlanParams(**dict(overrides))
    return {
        "benchmark": "two-stage",
        "cases_per_coa": cases,
        "coas": coas,
        "profile": profile,
        "seed": seed,
        "overlap_fraction": params.fraction,
        "relegation": params.relegation,
        "margin_test": params.margin_test,
        "clearance": params.clearance,
        "band_split": params.band_split,
        "band_width": params.band_width,
        "table_3_2_distance": table_3_2_distance(
            {KEYS[m]: _summary(eff[m], ms[m], bad[m]) for m in METHODS}),
        "methods": {KEYS[m]: _summary(eff[m], ms[m], bad[m], cpu[m], stats[m]) for m in METHODS},
        "per_coa": per_coa,
        "thesis": THESIS,
        "note": "separation_violations counts schedules with any violation; ms_* time one "
                "case with the COA's nominal plan precomputed (plan_ms per COA); "
                "sales_mean: market sales per case, leftover_cities_mean: cities per case, "
                "leftover_holes_mean: leftover holes per case, holes_per_city_mean: all "
                "leftover holes over all cities, "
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
        lines.append(f"two-stage leftover stage ({result['relegation']}, overlap fraction "
                     f"{result['overlap_fraction']}, margin test {result['margin_test']}, "
                     f"clearance {result['clearance']}): "
                     f"{ts['leftover_cities_mean']:.1f} cities and "
                     f"{ts['leftover_holes_mean']:.0f} holes per case, "
                     f"{ts['holes_per_city_mean']:.1f} holes per city (thesis ≈ 45 cities of "
                     f"2-16 holes), "
                     f"{ts['sales_mean']:.2f} market sales per case, §3.3.1 start repaired in "
                     f"{ts['initial_fallback_rate']:.0%} of cases, "
                     f"{ts['initial_unsafe_mean']:.3f} unsafe cities per case")
    lines.append("per COA (mean efficiency): " + "; ".join(
        f"COA {c}: " + ", ".join(f"{k} {v['efficiency_mean']:.2%}" for k, v in r.items()
                                 if isinstance(v, dict))
        for c, r in result["per_coa"].items()))
    return "\n".join(lines)


#: Table 3.2's figures: (method, summary key)
TABLE_3_2 = tuple((m, k) for m in ("two_stage", "greedy")
                  for k in ("efficiency_mean", "efficiency_std", "efficiency_min"))


def table_3_2_distance(methods: dict[str, dict[str, float]]) -> float:
    """Sum over Table 3.2's six figures (two-stage and greedy mean, std, min) of |ours -
    thesis|, in percentage points: how the defaults are chosen (docs/decisions.md#wing-cell)."""
    return float(sum(100 * abs(methods[m][k] - THESIS[m][k]) for m, k in TABLE_3_2))


def run_alternatives(args: TwoStageBenchArgs, progress: bool = False, backend: Any = None
                     ) -> dict[str, Any]:
    """``run_benchmark`` for every combination of ``ALTERNATIVES`` (the fields ``args`` sets
    are crossed too), on the same failure instances: the side-by-side table of issue 25."""
    import itertools

    rows = []
    for values in itertools.product(*ALTERNATIVES.values()):
        combo: dict[str, Any] = dict(zip(ALTERNATIVES, values, strict=True))
        res = run_benchmark(dataclasses.replace(args, **combo), progress, backend)
        rows.append({**combo, "methods": res["methods"],
                     "table_3_2_distance": res["table_3_2_distance"],
                     "per_coa": {c: {m: r[m]["efficiency_mean"] for m in KEYS.values()}
                                 for c, r in res["per_coa"].items()}})
    return {"benchmark": "two-stage-alternatives", "cases_per_coa": args.cases,
            "coas": list(args.coas), "profile": args.profile, "seed": args.seed,
            "band_split": res["band_split"], "band_width": res["band_width"],
            "rows": rows, "thesis": THESIS}


def format_alternatives(result: dict[str, Any]) -> str:
    """``run_alternatives``'s rows side by side, as text."""
    lines = [f"Seed B Table 3.2 under each reading of §3.3: {result['cases_per_coa']} cases x "
             f"COAs {result['coas']}, profile {result['profile']}, seed {result['seed']} "
             f"(efficiency %: mean ± std / min; thesis two-stage 98.5 ± 0.92 / 93.1, no "
             f"optimisation ≈ 96, greedy 85.0 ± 4.27 / 72.4; dist: summed |ours - thesis| "
             f"over Table 3.2's six figures)",
             f"{'margin':<9}{'clearance':<11}{'relegation':<14}{'two-stage':>21}{'no-opt':>8}"
             f"{'greedy':>21}{'dist':>7}{'cities':>7}{'holes':>6}{'h/c':>5}{'sales':>6}"
             f"{'viol':>5}"]
    for row in result["rows"]:
        ts, no, gr = (row["methods"][k] for k in ("two_stage", "no_optimisation", "greedy"))
        viol = sum(row["methods"][k]["separation_violations"] for k in KEYS.values())
        lines.append(
            f"{row['margin_test']:<9}{row['clearance']:<11}{row['relegation']:<14}"
            f"{_cell(ts):>21}{100 * no['efficiency_mean']:>8.2f}{_cell(gr):>21}"
            f"{row['table_3_2_distance']:>7.2f}{ts['leftover_cities_mean']:>7.1f}"
            f"{ts['leftover_holes_mean']:>6.0f}{ts['holes_per_city_mean']:>5.1f}"
            f"{ts['sales_mean']:>6.2f}{viol:>5d}")
    return "\n".join(lines)


def _cell(row: dict[str, float]) -> str:
    """'mean ± std / min' in %."""
    return (f"{100 * row['efficiency_mean']:.2f} ± {100 * row['efficiency_std']:.2f} / "
            f"{100 * row['efficiency_min']:.2f}")
