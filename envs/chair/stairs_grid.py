"""Stairs-N and Grid-NxN scaling problems (seed A §V-B, Figs. 7-8, Table I).

The block geometry is :func:`~assemblyzoo.envs.chair.tasks.stairs_task` /
:func:`~assemblyzoo.envs.chair.tasks.grid_task`; this module gives their grasp-planning
CSPs (same pipeline as the chair) with a capped sampling, and seed A's Table I.

- Stairs-N: N operations of 3 robots; 3 potential transfers per step, 3N in all.
- Grid-NxN: N^2 operations of 5 robots; 5 per cell, 5 N^2 in all.

DECISION: a block structure variable can grasp any block of the structure, so its domain
grows with N; ``max_values`` caps every domain (seeded subsample of grasps) so that the
precompute stays linear in the number of operations.
"""

from __future__ import annotations

from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import SamplingParams
from assemblyzoo.envs.chair.problem import GraspProblem, build_problem

#: seed A Table I: transfers solved (mean) / total, seconds per transfer, naive seconds
#: (None: over the one-hour limit).
TABLE_I: dict[str, dict[str, float | int | None]] = {
    "stairs-4": {"transfers_solved_mean": 12, "transfers_total": 12,
                 "seconds_per_transfer_mean": 0.1, "naive_seconds": 1.1},
    "stairs-9": {"transfers_solved_mean": 27, "transfers_total": 27,
                 "seconds_per_transfer_mean": 0.9, "naive_seconds": 11.2},
    "stairs-16": {"transfers_solved_mean": 32.9, "transfers_total": 48,
                  "seconds_per_transfer_mean": 80.7, "naive_seconds": None},
    "stairs-25": {"transfers_solved_mean": 27.2, "transfers_total": 75,
                  "seconds_per_transfer_mean": 143.4, "naive_seconds": None},
    "grid-2": {"transfers_solved_mean": 20, "transfers_total": 20,
               "seconds_per_transfer_mean": 1.1, "naive_seconds": 24.9},
    "grid-3": {"transfers_solved_mean": 40.5, "transfers_total": 45,
               "seconds_per_transfer_mean": 98.3, "naive_seconds": None},
}

ROBOTS_PER_OPERATION = {"stairs": 3, "grid": 5}


def scaling_params(name: str, seed: int = 0) -> SamplingParams:
    """The sampling of the scaling problems, capped domains (module DECISION).

    Grid cells need denser sampling: five youBots at one cell leave few collision-free
    combinations, and at Stairs' sampling Grid-2x2 keeps two forced regrasps (CP-SAT).
    """
    if name == "chair":
        return SamplingParams(seed=seed)
    if name.startswith("grid"):
        return SamplingParams(per_edge=3, bases_per_grasp=12, base_tries=64, max_values=180,
                              seed=seed)
    return SamplingParams(per_edge=3, bases_per_grasp=6, base_tries=32, max_values=120,
                          seed=seed)


def expected_transfers(task: cg.AssemblyTask) -> int:
    """Table I's transfer count: 3N for Stairs-N, 5 N^2 for Grid-NxN."""
    kind, _, size = task.name.partition("-")
    n = int(size.split("x")[0])
    return 3 * n if kind == "stairs" else 5 * n * n


def scaling_problem(name: str, params: SamplingParams | None = None, *,
                    use_cache: bool = True, progress: bool = False) -> GraspProblem:
    """The grasp-planning CSP of ``stairs-N`` or ``grid-N`` (cached precompute)."""
    task = cg.task_by_name(name)
    if not task.name.startswith(("stairs-", "grid-")):
        raise ValueError(f"{name!r} is not a scaling problem: use stairs-N or grid-N")
    return build_problem(task, params or scaling_params(name), use_cache=use_cache,
                         progress=progress)
