"""Cluttered grasp-planning instances with proven optima: the difficulty knob of the block
problems and the chair (issue 17; seed A §V-B's Stairs-N / Grid-NxN and §V-A's chair).

On every Stairs-N and Grid-NxN of seed A Table I the minimum is 0 regrasps (CP-SAT proves it
in seconds), so a planner that keeps every transfer and Alg. 1 look alike there. Clutter makes
transfers infeasible: at difficulty ``level`` the clutter around each part in each operation
blocks that share of the part's grasps (seed A Fig. 3's edge grasps), so a grasp that carried
the part into an operation may be unusable in the next one and the robot must regrasp.

DECISIONS where seed A is silent (it has no clutter):

- Clutter is modelled by the grasps it blocks, not by obstacle geometry: per CSP variable (a
  part in an operation) ``round(level x labels)`` of its grasp labels are blocked (their
  values leave the unary domain), drawn with ``keyed_sequence(seed, variable)``, so an
  instance is the same in any process and one variable's draw does not depend on another's.
- Every operation stays feasible: the grasps of one collision-free all-regrasps plan
  (``solve_groups``, seeded) are never blocked, so the clutter never makes an operation
  impossible (Prop. 4.1 keeps holding) — it only removes ways to hand the part over.
- The instance's minimum regrasps are CP-SAT's proven optimum (``planners/csp/cpsat.py``),
  stored in :data:`FAMILY` with the instance and re-proved by the tests and by
  ``python -m assemblyzoo.envs.chair.difficulty`` (which prints the table again).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from assemblyzoo.envs.chair.problem import GraspProblem
from assemblyzoo.frozen import read_only
from assemblyzoo.planners.csp.backtracking import solve_groups
from assemblyzoo.planners.csp.model import CSP
from assemblyzoo.seeding import keyed_sequence

__all__ = ["FAMILY", "ClutterInstance", "clutter_csp", "clutter_problem", "family_instance"]


@dataclass(frozen=True, slots=True)
class ClutterInstance:
    """One instance of the family: base problem, clutter level and seed, and what CP-SAT
    proved on it (``transfers`` potential transfers, ``optimum`` minimum regrasps)."""

    base: str  # "chair", "stairs-N" or "grid-N"
    level: float  # share of each part's grasp labels the clutter blocks, in [0, 1)
    seed: int
    transfers: int
    optimum: int

    @property
    def name(self) -> str:
        return f"{self.base}@{self.level:.2f}"


def clutter_csp(csp: CSP, level: float, seed: int) -> CSP:
    """``csp`` with the clutter of ``level`` (module DECISIONS): a copy with smaller unary
    domains; collision tables, labels and transfers unchanged."""
    if not 0.0 <= level < 1.0:
        raise ValueError(f"clutter level must be in [0, 1), got {level}")
    if level == 0.0:
        return csp
    free_plan = solve_groups(csp, rng=np.random.default_rng(keyed_sequence(seed, 2**31 - 1)))
    if free_plan.assignment is None:
        raise ValueError("the problem without clutter has no all-regrasps plan")
    unary = []
    for v in range(csp.n_vars):
        labels = csp.labels[v]
        allowed = np.asarray(csp.unary[v], dtype=bool)
        keep_label = int(labels[int(free_plan.assignment[v])])
        others = sorted(set(labels[allowed].tolist()) - {keep_label})
        n_block = min(len(others), int(round(level * (len(others) + 1))))
        rng = np.random.default_rng(keyed_sequence(seed, v))
        blocked = rng.choice(np.array(others, dtype=np.int64), size=n_block, replace=False) \
            if n_block else np.zeros(0, dtype=np.int64)
        unary.append(allowed & ~np.isin(labels, blocked))
    return dataclasses.replace(csp, unary=tuple(unary))


@functools.cache
def clutter_problem(base: str, level: float, seed: int = 0) -> GraspProblem:
    """The grasp problem ``base`` (``assembly_core.load_problem``) under clutter ``level``;
    cached per process and read-only like the problems it derives from."""
    from assemblyzoo.envs.chair.assembly_core import load_problem

    problem = load_problem(base)
    if level == 0.0:
        return problem
    csp = clutter_csp(problem.csp, level, seed)
    return read_only(dataclasses.replace(problem, csp=csp,
                                         key=f"{problem.key}-clutter{level:.2f}-s{seed}"))


def family_instance(name: str) -> ClutterInstance:
    """The instance of :data:`FAMILY` called ``name`` (``base@level``)."""
    for inst in FAMILY:
        if inst.name == name:
            return inst
    raise ValueError(f"no clutter instance {name!r}; known: "
                     f"{', '.join(i.name for i in FAMILY)}")


#: the difficulty family: 15 instances, 0 to 17 required regrasps, each optimum proved by
#: CP-SAT (``python -m assemblyzoo.envs.chair.difficulty`` proves them again and prints this)
FAMILY: tuple[ClutterInstance, ...] = (
    ClutterInstance(base='chair', level=0.0, seed=0, transfers=10, optimum=1),
    ClutterInstance(base='chair', level=0.2, seed=0, transfers=10, optimum=1),
    ClutterInstance(base='chair', level=0.4, seed=0, transfers=10, optimum=2),
    ClutterInstance(base='chair', level=0.6, seed=0, transfers=10, optimum=6),
    ClutterInstance(base='chair', level=0.8, seed=0, transfers=10, optimum=8),
    ClutterInstance(base='stairs-4', level=0.0, seed=0, transfers=12, optimum=0),
    ClutterInstance(base='stairs-4', level=0.2, seed=0, transfers=12, optimum=2),
    ClutterInstance(base='stairs-4', level=0.4, seed=0, transfers=12, optimum=3),
    ClutterInstance(base='stairs-4', level=0.6, seed=0, transfers=12, optimum=7),
    ClutterInstance(base='stairs-4', level=0.8, seed=0, transfers=12, optimum=8),
    ClutterInstance(base='grid-2', level=0.0, seed=0, transfers=20, optimum=0),
    ClutterInstance(base='grid-2', level=0.2, seed=0, transfers=20, optimum=2),
    ClutterInstance(base='grid-2', level=0.4, seed=0, transfers=20, optimum=5),
    ClutterInstance(base='grid-2', level=0.6, seed=0, transfers=20, optimum=11),
    ClutterInstance(base='grid-2', level=0.8, seed=0, transfers=20, optimum=17),
)


def _prove(base: str, level: float, seed: int, time_limit: float = 120.0) -> ClutterInstance:
    from assemblyzoo.planners.csp.cpsat import cpsat_min_regrasps

    csp = clutter_problem(base, level, seed).csp
    cp = cpsat_min_regrasps(csp, time_limit=time_limit, workers=1)
    if cp.status != "optimal" or cp.regrasps is None:
        raise RuntimeError(f"{base}@{level}: CP-SAT did not prove the optimum ({cp.status})")
    return ClutterInstance(base, level, seed, len(csp.transfers), cp.regrasps)


if __name__ == "__main__":  # prints FAMILY, each optimum proved again
    import sys

    levels = (0.0, 0.2, 0.4, 0.6, 0.8)
    bases = sys.argv[1:] or ["chair", "stairs-4", "grid-2"]
    for b in bases:
        for lv in levels:
            print(f"    {_prove(b, lv, 0)!r},", flush=True)
