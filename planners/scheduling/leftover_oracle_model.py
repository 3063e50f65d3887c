"""The CP-SAT model of ``leftover_oracle.leftover_optimum`` (seed B §5.3, eqs. 5.1-5.3).

Integer time in ticks (``TICKS_PER_S`` per second, service times rounded down), measured from
t0. Variables and constraints:

- every task k has one mandatory interval [s_k, s_k + d_k) and, for every robot j that reaches
  it (``ability``), a presence literal p_kj and an optional interval on the same start; exactly
  one p_kj is true;
- robot j's tasks form a path through ``add_circuit`` over a depot node and the tasks it
  reaches (a task's self-loop is ``not p_kj``, the depot's self-loop an idle robot); an arc
  k -> l forces s_l >= s_k + d_k + t_tc [tool_k != tool_l]: the sequence-dependent tool
  change, and the depot -> k arc charges nothing (the first leftover tool is free,
  docs/wing-cell.md#tools, whatever the installed tool);
- separation: two tasks whose worst-case distance (centroid distance minus both radii) is
  below the threshold never run at the same time — ``add_no_overlap`` on their mandatory
  intervals, over the cliques of a greedy edge-clique cover of the conflict graph (each
  conflicting pair is in some clique; on one robot the path already orders them);
- the makespan M >= every task end, and, redundantly for a stronger relaxation, M >= robot j's
  load (its service time plus t_tc per change arc) and its change arcs >= its tools used minus
  one (the model of ``relaxed_bound``); each robot's optional intervals are also in one
  ``add_no_overlap``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ortools.sat.python import cp_model

from assemblyzoo.planners.scheduling.deconflict import deconflict_sequences
from assemblyzoo.planners.scheduling.spia import SpiaProblem

TICKS_PER_S = 2
DEPOT = -1  # the path's start and end node in the arc keys


def to_ticks(seconds: float) -> int:
    """Seconds -> ticks, rounded down (exact for multiples of 1/TICKS_PER_S)."""
    return math.floor(TICKS_PER_S * float(seconds) + 1e-9)


def conflicts(problem: SpiaProblem) -> NDArray[np.bool_]:
    """(n, n) symmetric: tasks k, l are closer than the threshold (worst case), so two robots
    may never drill them at the same time (the test of ``separation.pair_violations``)."""
    p = problem
    cs = p.cities
    d = (np.hypot(cs.x[:, None] - cs.x[None, :], cs.y[:, None] - cs.y[None, :])
         - cs.radius[:, None] - cs.radius[None, :])
    c = d < p.threshold - 1e-9
    np.fill_diagonal(c, False)
    return c


def clique_cover(conflict: NDArray[np.bool_]) -> list[list[int]]:
    """Cliques covering every edge of ``conflict``, grown greedily from the first uncovered
    edge in index order by the lowest-index vertices adjacent to the whole clique."""
    n = conflict.shape[0]
    covered = np.zeros_like(conflict)
    cliques = []
    for a in range(n):
        for b in range(a + 1, n):
            if not conflict[a, b] or covered[a, b]:
                continue
            clique = [a, b]
            for v in range(n):
                if v not in clique and all(conflict[v, u] for u in clique):
                    clique.append(v)
            clique.sort()
            for u in clique:
                for v in clique:
                    covered[u, v] = True
            cliques.append(clique)
    return cliques


@dataclass(frozen=True, slots=True)
class OracleModel:
    """The model and the variables a solution is read from."""

    model: cp_model.CpModel
    start: list[cp_model.IntVar]  # (n,) ticks from t0
    presence: dict[tuple[int, int], cp_model.IntVar]  # (task, robot) -> literal
    arcs: dict[tuple[int, int, int], cp_model.IntVar]  # (robot, from, to) -> literal
    makespan: cp_model.IntVar  # ticks
    idle: dict[int, cp_model.IntVar]  # robot -> it drills nothing
    tool_used: dict[tuple[int, int], cp_model.IntVar]  # (robot, tool) -> it drills that tool
    dur: list[int]  # (n,) ticks
    tool_change: int  # ticks
    conflict: NDArray[np.bool_]  # (n, n)
    cliques: list[list[int]]


def build_model(problem: SpiaProblem, lower_bound: int = 0, upper_bound: int | None = None
                ) -> OracleModel:
    """The oracle's model; ``lower_bound`` / ``upper_bound`` (ticks) bound the makespan."""
    p = problem
    cs = p.cities
    n, n_rob = len(cs.service_time), p.n_robots
    dur = [to_ticks(v) for v in cs.service_time]
    tc = to_ticks(p.tool_change_time)
    tools = sorted({int(t) for t in cs.tool})
    horizon = sum(dur) + tc * n  # one task at a time, a change before each: always feasible
    if upper_bound is not None:
        horizon = min(horizon, int(upper_bound))
    m = cp_model.CpModel()
    makespan = m.new_int_var(min(int(lower_bound), horizon), horizon, "makespan")
    start = [m.new_int_var(0, horizon - dur[k], f"s_{k}") for k in range(n)]
    task_iv = [m.new_fixed_size_interval_var(start[k], dur[k], f"iv_{k}") for k in range(n)]
    for k in range(n):
        m.add(makespan >= start[k] + dur[k])
    presence: dict[tuple[int, int], cp_model.IntVar] = {}
    arcs: dict[tuple[int, int, int], cp_model.IntVar] = {}
    idle: dict[int, cp_model.IntVar] = {}
    tool_used: dict[tuple[int, int], cp_model.IntVar] = {}
    for k in range(n):
        robots = np.flatnonzero(p.ability[:, k]).tolist()
        for j in robots:
            presence[k, j] = m.new_bool_var(f"p_{k}_{j}")
        m.add_exactly_one(presence[k, j] for j in robots)
    for j in range(n_rob):
        mine = [k for k in range(n) if (k, j) in presence]
        if not mine:
            continue
        node = {k: i + 1 for i, k in enumerate(mine)}  # circuit nodes, 0 is the depot
        idle[j] = m.new_bool_var(f"idle_{j}")
        circuit: list[tuple[int, int, cp_model.LiteralT]] = [(0, 0, idle[j])]
        changes = []
        for k in mine:
            circuit.append((node[k], node[k], ~presence[k, j]))
            for a, b in ((DEPOT, k), (k, DEPOT)):
                arcs[j, a, b] = m.new_bool_var(f"a_{j}_{a}_{b}")
                circuit.append((node.get(a, 0), node.get(b, 0), arcs[j, a, b]))
            for q in mine:
                if q == k:
                    continue
                lit = m.new_bool_var(f"a_{j}_{k}_{q}")
                arcs[j, k, q] = lit
                circuit.append((node[k], node[q], lit))
                change = int(cs.tool[k]) != int(cs.tool[q])
                m.add(start[q] >= start[k] + dur[k] + tc * change).only_enforce_if(lit)
                if change:
                    changes.append(lit)
        m.add_circuit(circuit)
        m.add_no_overlap([m.new_optional_fixed_size_interval_var(
            start[k], dur[k], presence[k, j], f"iv_{k}_{j}") for k in mine])
        load = sum(dur[k] * presence[k, j] for k in mine)
        m.add(makespan >= load + tc * sum(changes))
        used = []
        for t in tools:
            lits = [presence[k, j] for k in mine if int(cs.tool[k]) == t]
            if lits:
                u = m.new_bool_var(f"u_{j}_{t}")
                m.add_max_equality(u, lits)
                tool_used[j, t] = u
                used.append(u)
        m.add(sum(changes) >= sum(used) - 1)
    conflict = conflicts(p)
    cliques = clique_cover(conflict)
    for clique in cliques:
        m.add_no_overlap([task_iv[k] for k in clique])
    return OracleModel(m, start, presence, arcs, makespan, idle, tool_used, dur, tc, conflict,
                       cliques)


def timed_orders(problem: SpiaProblem, orders: Sequence[Sequence[int]]
                 ) -> tuple[NDArray[np.int64], int]:
    """Start ticks of every task when robots run ``orders`` (task indices per robot) as early
    as separation allows (``deconflict_sequences`` on tick durations, a tool change before
    every task of another tool than the robot's previous one), and the makespan (ticks).

    Raises ``ValueError`` unless ``orders`` drills every task once on a robot that reaches it.
    """
    p = problem
    cs = p.cities
    n = len(cs.service_time)
    seen = [k for o in orders for k in o]
    if len(orders) != p.n_robots or sorted(seen) != list(range(n)):
        raise ValueError(f"a hint needs one order per robot ({p.n_robots}) drilling every task "
                         f"0..{n - 1} exactly once")
    tc = to_ticks(p.tool_change_time)
    dur, x, y, r, task, ptr = [], [], [], [], [], [0]
    for j, order in enumerate(orders):
        prev = -1
        for k in order:
            if not p.ability[j, k]:
                raise ValueError(f"the hint gives task {k} to robot {j}, which does not reach it")
            if prev >= 0 and int(cs.tool[k]) != prev:
                dur.append(tc)
                x.append(math.nan)
                y.append(math.nan)
                r.append(0.0)
                task.append(-1)
            dur.append(to_ticks(cs.service_time[k]))
            x.append(float(cs.x[k]))
            y.append(float(cs.y[k]))
            r.append(float(cs.radius[k]))
            task.append(int(k))
            prev = int(cs.tool[k])
        ptr.append(len(dur))
    st = deconflict_sequences(np.zeros(p.n_robots), np.array(ptr, np.int64),
                              np.array(dur, float), np.array(x), np.array(y), np.array(r),
                              p.threshold) if dur else np.empty(0)
    starts = np.zeros(n, np.int64)
    ends = [0]
    for i, k in enumerate(task):
        if k >= 0:
            starts[k] = round(st[i])
            ends.append(starts[k] + dur[i])
    return starts, int(max(ends))


def feasible_ticks(problem: SpiaProblem, orders: Sequence[Sequence[int]],
                   starts: NDArray[np.int64]) -> bool:
    """Whether start ticks ``starts`` run ``orders`` within the model's rules: each robot's
    next task after the previous one's end (and a tool change if the tool differs), no two
    conflicting tasks of different robots at the same time."""
    p = problem
    cs = p.cities
    dur = np.array([to_ticks(v) for v in cs.service_time], dtype=np.int64)
    tc = to_ticks(p.tool_change_time)
    robot = np.full(len(dur), -1)
    for j, o in enumerate(orders):
        robot[list(o)] = j
        for k, q in zip(o[:-1], o[1:], strict=True):
            if starts[q] < starts[k] + dur[k] + tc * (cs.tool[k] != cs.tool[q]):
                return False
    if np.any(starts < 0):
        return False
    u, v = np.nonzero(np.triu(conflicts(p)) & (robot[:, None] != robot[None, :]))
    apart = (starts[v] >= starts[u] + dur[u]) | (starts[u] >= starts[v] + dur[v])
    return bool(apart.all())


def add_hint(om: OracleModel, problem: SpiaProblem, orders: Sequence[Sequence[int]],
             starts: NDArray[np.int64], makespan: int) -> None:
    """Hint every variable of ``om`` with the timed ``orders``."""
    m = om.model
    for k, s in enumerate(starts):
        m.add_hint(om.start[k], int(s))
    m.add_hint(om.makespan, int(makespan))
    robot_of = {int(k): j for j, o in enumerate(orders) for k in o}
    for (k, j), lit in om.presence.items():
        m.add_hint(lit, robot_of[k] == j)
    taken: set[tuple[int, int, int]] = set()
    for j, order in enumerate(orders):
        path = [DEPOT, *(int(k) for k in order), DEPOT] if len(order) else []
        taken.update((j, a, b) for a, b in zip(path[:-1], path[1:], strict=False))
    for key, lit in om.arcs.items():
        m.add_hint(lit, key in taken)
    for j, lit in om.idle.items():
        m.add_hint(lit, len(orders[j]) == 0)
    for (j, t), lit in om.tool_used.items():
        m.add_hint(lit, any(int(problem.cities.tool[k]) == t for k in orders[j]))
