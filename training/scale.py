"""Scale beyond the thesis (issue 9): two-stage and SPIA times as holes and robots grow.

Each size is a generated wing (``envs/wing/large_cell.py``: ``pairs`` robot pairs, hole
``density``). Per size, ``repeats`` failure instances of a profile are drawn from one seeded
``np.random.Generator`` stream per size, and for each the wall-clock time (this process, one
core) of

- ``plan_ms``: the failure-independent part of the two-stage method (fair partitions, offset
  nominal schedule), once per size;
- ``two_stage_ms``: one two-stage case (nominal execution, leftover cities, initial schedule,
  market optimiser, deconfliction — ``run_case(plan, failures, "two-stage")``);
- ``spia_ms``: SPIA (Alg. 2) with ``heuristic_id`` on that case's tool-typed leftovers.

The growth exponent b of ``t = a n^b`` is the least-squares slope of log t on log n, fitted
over the holes sweep (fixed robots), the robots sweep (fixed density) and, for SPIA, against
the number of leftover tasks. Times are wall-clock and machine-dependent
(docs/architecture.md#work-counts-and-budgets allows them in CLI experiments); the schedules
themselves are seeded and deterministic.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.seeding import keyed_sequence

#: (pairs, density): the holes sweep at 4 robots up to ~20 000 holes, the robots sweep at the
#: mock wing's density up to 16 robots, and 16 robots on ~20 000 holes
DEFAULT_SIZES: tuple[tuple[int, float], ...] = (
    (2, 1.0), (2, 2.0), (2, 4.0), (2, 9.3),
    (1, 1.0), (4, 1.0), (8, 1.0),
    (8, 2.4),
)
TOP_HEURISTIC = 27  # seed B's M28 = [2, 2, 2, 2]


@dataclass(frozen=True, slots=True)
class SizeTask:
    """One size of the sweep, as a picklable task for a backend."""

    pairs: int
    density: float
    profile: str
    seed: int
    repeats: int
    heuristic_id: int = TOP_HEURISTIC


def size_seed(seed: int, pairs: int, density: float) -> np.random.SeedSequence:
    """The failure stream of one size: independent of the other sizes and of their order."""
    return keyed_sequence(seed, pairs, int(round(density * 1000)))


def time_size(task: SizeTask) -> dict[str, Any]:
    """Time the two-stage method and SPIA on one generated wing (module docstring), after
    warming this process up once (a fresh Ray worker compiles nothing inside a timing)."""
    warm_up(task.profile)
    return _measure(task)


def _measure(task: SizeTask) -> dict[str, Any]:
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.large_cell import large_wing_cell
    from assemblyzoo.envs.wing.schedule import run_case
    from assemblyzoo.envs.wing.spia_case import case_from_failures
    from assemblyzoo.envs.wing.two_stage import nominal_plan
    from assemblyzoo.planners.scheduling.separation import separation_violations
    from assemblyzoo.planners.scheduling.spia import spia

    cell = large_wing_cell(task.pairs, task.density)
    t = time.perf_counter()
    plan = nominal_plan(cell)
    plan_ms = 1e3 * (time.perf_counter() - t)
    rng = np.random.default_rng(size_seed(task.seed, task.pairs, task.density))
    rows = []
    for _ in range(task.repeats):
        failures = sample_failures(task.profile, cell.n_robots, rng)
        t = time.perf_counter()
        two = run_case(plan, failures, "two-stage")
        two_ms = 1e3 * (time.perf_counter() - t)
        case, _ = case_from_failures(plan, failures, task.profile)
        t = time.perf_counter()
        res = spia(case.problem, task.heuristic_id)
        spia_ms = 1e3 * (time.perf_counter() - t)
        if not res.complete:
            raise RuntimeError(f"SPIA left tasks unscheduled on {cell.name}")
        rows.append({
            "two_stage_ms": two_ms, "spia_ms": spia_ms,
            "two_stage_efficiency": two.efficiency,
            "leftover_tasks": int(len(case.problem.cities)),
            "violations": int(separation_violations(two.timelines, cell.separation_threshold)
                              + separation_violations(res.timelines, case.problem.threshold)),
        })
    med = {k: float(np.median([r[k] for r in rows])) for k in rows[0]}
    return {"cell": cell.name, "pairs": task.pairs, "density": task.density,
            "robots": cell.n_robots, "holes": cell.n_holes, "plan_ms": plan_ms,
            "two_stage_ms": med["two_stage_ms"], "spia_ms": med["spia_ms"],
            "two_stage_ms_max": max(r["two_stage_ms"] for r in rows),
            "spia_ms_max": max(r["spia_ms"] for r in rows),
            "two_stage_efficiency": med["two_stage_efficiency"],
            "leftover_tasks": med["leftover_tasks"],
            "separation_violations": int(sum(r["violations"] for r in rows)),
            "repeats": task.repeats}


def growth_exponent(n: Sequence[float], t: Sequence[float]) -> float | None:
    """Slope b of log t = log a + b log n (least squares); None with fewer than two distinct
    sizes."""
    n_arr, t_arr = np.asarray(n, float), np.asarray(t, float)
    keep = (n_arr > 0) & (t_arr > 0)
    if len(np.unique(n_arr[keep])) < 2:
        return None
    b, _ = np.polyfit(np.log(n_arr[keep]), np.log(t_arr[keep]), 1)
    return float(b)


def fit_exponents(rows: list[dict[str, Any]], base_pairs: int = 2,
                  base_density: float = 1.0) -> dict[str, float | None]:
    """Growth exponents of the sweep: vs holes at ``base_pairs`` pairs, vs robots at
    ``base_density``, and SPIA vs its leftover task count over every size."""
    holes = [r for r in rows if r["pairs"] == base_pairs]
    robots = [r for r in rows if r["density"] == base_density]
    out: dict[str, float | None] = {}
    for key in ("plan_ms", "two_stage_ms", "spia_ms"):
        out[f"{key}_vs_holes"] = growth_exponent([r["holes"] for r in holes],
                                                 [r[key] for r in holes])
        out[f"{key}_vs_robots"] = growth_exponent([r["robots"] for r in robots],
                                                  [r[key] for r in robots])
    out["spia_ms_vs_leftover_tasks"] = growth_exponent([r["leftover_tasks"] for r in rows],
                                                       [r["spia_ms"] for r in rows])
    return out


@functools.cache
def warm_up(profile: str) -> None:
    """Compile the numba kernels (and load their caches) before anything is timed, once per
    process: one and two pairs, so that the code paths between pairs are warm too."""
    for pairs in (1, 2):
        _measure(SizeTask(pairs, 0.5, profile, 0, 2))
