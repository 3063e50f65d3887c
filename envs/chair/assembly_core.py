"""Pure core of ``chair_assembly_v0`` and the helpers ``ChairAnytime-v0`` shares (seed A §III-IV);
no gymnasium.

:class:`AssemblyCore` walks the potential transfers of a task in execution order; at each one
the robot holding the assembly regrasps, or transfers it through one alternative (seed A §III:
"solving for any one of these transfer constraints is sufficient"), and the core runs
:func:`~assemblyzoo.planners.csp.anytime.impose_transfers` to honour it.
``ChairAnytime-v0``'s core, seed A Alg. 1 with its choice of combination handed to a caller,
is :class:`assemblyzoo.envs.chair.anytime_core.AnytimeCore`.

Costs (both cores): ``regrasps`` and ``work`` (assignments + min-conflicts steps,
docs/chair-cell.md#work-counts) only; the adapters turn them into rewards with :func:`cost_terms`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair.problem import (
    GraspProblem,
    assign_robots,
    build_problem,
    execution_order,
)
from assemblyzoo.frozen import read_only
from assemblyzoo.planners.csp.anytime import (
    LOCAL_METHODS,
    UnsatisfiableError,
    impose_transfers,
)
from assemblyzoo.planners.csp.backtracking import solve_groups
from assemblyzoo.planners.csp.model import (
    BitIndex,
    SearchStats,
    TransferChoice,
    satisfied_transfers,
)

STOP = 0  # ChairAnytime-v0: action 0 stops; action 1 + i imposes choice slot i
REGRASP = 0  # chair_assembly_v0: action 0 regrasps; action 1 + k transfers via alternative k


@functools.cache
def load_problem(name: str) -> GraspProblem:
    """The grasp-planning problem ``chair``, ``stairs-N`` or ``grid-N``: cached per process and
    shared by every env, so its arrays (the CSP's values, tables, labels) are read-only."""
    if name == "chair":
        return read_only(build_problem("chair"))
    if name.startswith(("stairs-", "grid-")):
        from assemblyzoo.envs.chair.stairs_grid import scaling_problem

        return read_only(scaling_problem(name))
    raise ValueError(f"problem must be 'chair', 'stairs-N' or 'grid-N', got {name!r}")


def check_options(method: str, masked_action: str, render_mode: str | None,
                  regrasp_weight: float, planning_weight: float, invalid_weight: float) -> None:
    """The constructor checks both chair environments share (a ValueError naming the option)."""
    if method not in LOCAL_METHODS:
        raise ValueError(f"method must be one of {LOCAL_METHODS}, got {method!r}")
    if masked_action not in ("raise", "penalty"):
        raise ValueError(f"masked_action must be 'raise' or 'penalty', got {masked_action!r}")
    if render_mode not in (None, "ansi", "rgb_array"):
        raise ValueError(f"render_mode must be None, 'ansi' or 'rgb_array', "
                         f"got {render_mode!r}")
    if not (regrasp_weight >= 0 and planning_weight >= 0 and invalid_weight >= 0):
        raise ValueError("regrasp_weight, planning_weight and invalid_weight must be >= 0")


def cost_terms(regrasps: int, work: int, invalid: int, regrasp_weight: float,
               planning_weight: float, invalid_weight: float) -> dict[str, float]:
    """Reward terms of a step from its increments of regrasps, work units and masked actions."""
    return {"reward_regrasp": -regrasp_weight * regrasps,
            "reward_planning": -planning_weight * work,
            "reward_invalid": -invalid_weight * invalid}


def _bits(x: int, d: int) -> NDArray[np.bool_]:
    raw = np.frombuffer(x.to_bytes((d + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, bitorder="little", count=d).astype(bool)


def choice_conflicts(index: BitIndex, plan: NDArray[np.int64], x: int, y: int) -> int:
    """Fewest constraint violations of a one-variable repair of ``plan`` that makes t(x, y) hold.

    0 when the plan satisfies it; the repair changes x or y to a value carrying the other's
    grasp label; ``n_vars`` when no such value exists.
    """
    csp = index.csp
    if csp.labels[x][plan[x]] == csp.labels[y][plan[y]]:
        return 0
    best = csp.n_vars
    for v, other in ((y, x), (x, y)):
        d = csp.domain_sizes[v]
        cand = (csp.labels[v] == csp.labels[other][plan[other]]) & _bits(index.unary[v], d)
        if not cand.any():
            continue
        count = np.zeros(d, dtype=np.int64)
        for u in index.neighbours[v]:
            count += ~_bits(index.rows[(u, v)][int(plan[u])], d)
        best = min(best, int(count[cand].min()))
    return best


def _initial_plan(problem: GraspProblem, rng: np.random.Generator, budget: int | None,
                  index: BitIndex) -> tuple[NDArray[np.int64], SearchStats]:
    """Seed A Alg. 1 lines 1-3: the all-regrasps plan."""
    first = solve_groups(problem.csp, rng=rng, budget=budget, index=index)
    if not first.solved:
        if first.status == "unsat":
            raise UnsatisfiableError(f"{problem.task.name}: an operation has no collision-free "
                                     "assignment at this sampling resolution")
        raise ValueError(f"budget {budget} is too small for the all-regrasps plan of "
                         f"{problem.task.name}; raise it")
    assert first.assignment is not None
    return first.assignment, first.stats


def holder_robots(problem: GraspProblem, plan: NDArray[np.int64], n_robots: int
                  ) -> NDArray[np.int64]:
    """(n_vars,) robot of each variable (problem.assign_robots); when more tracks overlap than
    there are robots, variable v's position within its operation modulo ``n_robots``."""
    try:
        return assign_robots(problem, plan, n_robots)
    except ValueError:
        groups = problem.csp.groups
        return np.array([sum(1 for u in range(v) if groups[u] == groups[v]) % n_robots
                         for v in range(len(groups))], dtype=np.int64)


@dataclass(slots=True)
class AssemblyCore:
    """One episode of chair_assembly_v0: one decision per potential transfer, in order."""

    problem: GraspProblem
    rng: np.random.Generator
    index: BitIndex
    plan: NDArray[np.int64]  # (n_vars,) current complete plan
    order: tuple[int, ...]  # transfer indices in execution order of their receiving operation
    step_budget: int
    method: str
    steps_per_variable: int
    n_robots: int
    total: SearchStats
    initial_work: int
    position: int = 0  # index into ``order`` of the current opportunity
    imposed: list[TransferChoice] = field(default_factory=list)
    decided: list[int] = field(default_factory=list)  # transfer indices decided so far
    _cache: dict[str, Any] = field(default_factory=dict)  # per-position holder / observation

    @staticmethod
    def new(problem: GraspProblem, plan_seed: int, *, step_budget: int, method: str,
            steps_per_variable: int, n_robots: int) -> AssemblyCore:
        rng = np.random.default_rng(plan_seed)
        index = BitIndex(problem.csp)
        plan, stats = _initial_plan(problem, rng, None, index)
        pos = {o: t for t, o in enumerate(execution_order(problem.task))}
        csp = problem.csp
        order = tuple(sorted(range(len(csp.transfers)), key=lambda e: (
            pos[csp.groups[csp.transfers[e].alternatives[0][1]]], e)))
        return AssemblyCore(problem, rng, index, plan, order, step_budget, method,
                            steps_per_variable, n_robots, stats, stats.work)

    @property
    def done(self) -> bool:
        return self.position >= len(self.order)

    @property
    def transfer(self) -> int:
        """Index of the current potential transfer (valid while not done)."""
        return self.order[self.position]

    def holder(self) -> int:
        """Robot holding the assembly at the current opportunity (its first alternative)."""
        if "holder" not in self._cache:
            x = self.problem.csp.transfers[self.transfer].alternatives[0][0]
            self._cache["holder"] = int(holder_robots(self.problem, self.plan,
                                                      self.n_robots)[x])
        return self._cache["holder"]

    def regrasps(self) -> int:
        """Decided transfers the current plan does not satisfy."""
        kept = {e for e, _ in satisfied_transfers(self.problem.csp, self.plan)}
        return sum(1 for e in self.decided if e not in kept)

    def action_mask(self, n_actions: int) -> NDArray[np.int8]:
        mask = np.zeros(n_actions, dtype=np.int8)
        mask[REGRASP] = 1
        if not self.done:
            mask[1:1 + len(self.problem.csp.transfers[self.transfer].alternatives)] = 1
        return mask

    def step(self, action: int) -> dict[str, Any]:
        """Decide the current opportunity (``action`` already checked against the mask)."""
        csp, e = self.problem.csp, self.transfer
        result = {"transfer": csp.transfers[e].name, "choice": "regrasp", "status": "none",
                  "honoured": True, "work": 0}
        if action != REGRASP:
            k = action - 1
            res = impose_transfers(csp, self.plan, [*self.imposed, (e, k)], rng=self.rng,
                                   budget=self.step_budget, method=self.method,
                                   steps_per_variable=self.steps_per_variable,
                                   index=self.index)
            self.total.add(res.stats)
            result |= {"choice": f"transfer via {csp.names[csp.transfers[e].alternatives[k][0]]}",
                       "status": res.status, "honoured": res.solved, "work": res.stats.work}
            if res.solved:
                assert res.assignment is not None
                self.plan = res.assignment
                self.imposed.append((e, k))
        self.decided.append(e)
        self.position += 1
        self._cache.clear()
        return result

    def observation(self, agent: int) -> NDArray[np.float32]:
        """[is holder, opportunity one-hot (T), decided (T), satisfied (T), imposed (C),
        conflicts / n_vars (C), regrasps / T, work / (step_budget T), progress] in [0, 1]."""
        holder = float(not self.done and self.holder() == agent)
        if "shared" not in self._cache:
            self._cache["shared"] = self._shared_observation()
        obs = np.concatenate([[holder], self._cache["shared"]])
        return np.clip(obs, 0.0, 1.0).astype(np.float32)

    def _shared_observation(self) -> NDArray[np.float64]:
        csp = self.problem.csp
        n_t, choices = len(csp.transfers), csp.choices()
        current = np.zeros(n_t)
        if not self.done:
            current[self.transfer] = 1.0
        decided = np.zeros(n_t)
        decided[self.decided] = 1.0
        satisfied = np.zeros(n_t)
        satisfied[[e for e, _ in satisfied_transfers(csp, self.plan)]] = 1.0
        imposed = np.array([float(c in self.imposed) for c in choices])
        conflicts = np.array([choice_conflicts(self.index, self.plan,
                                               *csp.transfers[e].alternatives[k])
                              for e, k in choices]) / csp.n_vars
        spent = (self.total.work - self.initial_work) / max(1, self.step_budget * n_t)
        return np.concatenate([current, decided, satisfied, imposed, conflicts,
                               [self.regrasps() / n_t, spent, self.position / n_t]])

    def ansi(self) -> str:
        csp = self.problem.csp
        kept = dict(satisfied_transfers(csp, self.plan))
        lines = [f"{self.problem.task.name} assembly: opportunity {self.position}/"
                 f"{len(self.order)}, regrasps {self.regrasps()}, work {self.total.work}"]
        for e in self.order:
            mark = "kept" if e in kept else ("regrasp" if e in self.decided else "open")
            cur = " <" if not self.done and e == self.transfer else ""
            lines.append(f"  {csp.transfers[e].name:32s} {mark}{cur}")
        return "\n".join(lines)
