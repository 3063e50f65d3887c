"""Exact bounds and optima of a tool-typed leftover case (seed B §5.3, eqs. 5.1-5.3), with CP-SAT.

``relaxed_bound`` is the optimal assignment of a ``SpiaProblem``'s tasks to the robots that
reach them (ability), with tool changes counted and the separation rule ignored: robot j's
load is its service time plus t_ts for every tool it uses beyond its first (the first
leftover tool is free, docs/wing-cell.md#tools), and the makespan of eq. 5.1 is the largest load.
Every schedule of the case that keeps separation is also an assignment with at least these loads
(waits only add time), so the proven optimum of this model bounds the makespan of any method
from below and eq. 5.3's efficiency from above.

``leftover_optimum`` solves the case itself (the model is in ``leftover_oracle_model``): task
orders per robot with 420 s sequence-dependent tool changes, reach, and the separation rule,
minimising eq. 5.1's makespan (the last end minus t0 over all robots, waits and tool changes
included). DECISION (docs/decisions.md#spia-and-tools, as SPIA's waits and tool changes): a robot
that is not drilling — waiting, changing its tool, idle before its first or after its last task — is
pulled out of the cell and occupies nothing, so only task intervals carry positions and separation
is the rule "two tasks closer than the threshold (centroid distance minus both radii) never run at
the same time on two robots". A robot's tool change is drawn right before the task that needs the
new tool, its waits fill the other gaps. The robots' installed tools do not enter: the first
leftover tool is free. DECISION: the makespan is the only objective; tool changes are those of
the schedule found, not minimised further (eq. 5.3 depends on the makespan alone).

CP-SAT works in integers: times are counted in half seconds (``TICKS_PER_S``), rounded down,
which is exact on the mock wing (its service times are multiples of 0.5 s) and otherwise keeps
the model's optimum a valid lower bound; the reported makespans are recomputed in exact seconds
(for the optimum: its orders, and the order of every two conflicting tasks, left-shifted), and
a result is ``proven`` only when that exact makespan meets the lower bound.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ortools.sat.python import cp_model

from assemblyzoo.planners.scheduling.leftover_oracle_model import (
    DEPOT,
    TICKS_PER_S,
    OracleModel,
    add_hint,
    build_model,
    conflicts,
    feasible_ticks,
    timed_orders,
    to_ticks,
)
from assemblyzoo.planners.scheduling.spia import SpiaProblem
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT, Timeline


@dataclass(frozen=True, slots=True)
class RelaxedBound:
    """The best assignment found and the proven bound on the relaxed makespan (s)."""

    makespan: float  # s, of ``assignment`` (exact seconds)
    lower_bound: float  # s, no schedule of the case finishes earlier
    proven: bool  # the solver proved ``assignment`` optimal for the integer model
    assignment: NDArray[np.int64]  # (n,) robot of every task
    tool_changes: NDArray[np.int64]  # (R,) tools used beyond the first, per robot


def relaxed_bound(problem: SpiaProblem, time_limit: float = 10.0, workers: int = 1
                  ) -> RelaxedBound:
    """Optimal reach-feasible assignment with tool changes counted, separation ignored."""
    p = problem
    cs = p.cities
    n, n_robots = len(cs.service_time), p.n_robots
    if n == 0:
        return RelaxedBound(0.0, 0.0, True, np.empty(0, np.int64), np.zeros(n_robots, np.int64))
    if not p.ability.any(axis=0).all():
        raise ValueError("some task is reached by no robot: the case has no schedule")
    dur = [to_ticks(v) for v in cs.service_time]
    tools = sorted({int(t) for t in cs.tool})
    tc = to_ticks(p.tool_change_time)
    model = cp_model.CpModel()
    x = {(k, j): model.new_bool_var(f"x_{k}_{j}") for k in range(n) for j in range(n_robots)
         if p.ability[j, k]}
    for k in range(n):
        model.add_exactly_one(x[k, j] for j in range(n_robots) if (k, j) in x)
    horizon = sum(dur) + tc * len(tools)
    makespan = model.new_int_var(0, horizon, "makespan")
    uses = {}
    for j in range(n_robots):
        used_any = model.new_bool_var(f"any_{j}")
        for t in tools:
            mine = [x[k, j] for k in range(n) if (k, j) in x and int(cs.tool[k]) == t]
            if not mine:
                continue
            u = model.new_bool_var(f"u_{j}_{t}")
            for v in mine:
                model.add_implication(v, u)
            model.add_bool_or(mine).only_enforce_if(u)
            model.add_implication(u, used_any)
            uses[j, t] = u
        robot_uses = [uses[j, t] for t in tools if (j, t) in uses]
        if robot_uses:
            model.add_bool_or(robot_uses).only_enforce_if(used_any)
        else:
            model.add(used_any == 0)
        load = sum(dur[k] * x[k, j] for k in range(n) if (k, j) in x)
        model.add(makespan >= load + tc * (sum(robot_uses) - used_any))
    model.minimize(makespan)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = float(time_limit)
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = 0
    status = solver.solve(model)
    if status == cp_model.INFEASIBLE or status == cp_model.MODEL_INVALID:
        raise RuntimeError(f"CP-SAT: the assignment model is {solver.status_name(status)}")
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        assignment = np.array([next(j for j in range(n_robots) if (k, j) in x
                                    and solver.boolean_value(x[k, j])) for k in range(n)],
                              dtype=np.int64)
        bound = float(solver.best_objective_bound) / TICKS_PER_S
    else:  # none in time (a short limit, a large case): LPT's, and at least the longest task
        assignment = _lpt_assignment(p)
        bound = max(float(solver.best_objective_bound) / TICKS_PER_S,
                    float(cs.service_time.max()))
    loads, changes = _loads(p, assignment)
    return RelaxedBound(float(loads.max()), min(bound, float(loads.max())),
                        status == cp_model.OPTIMAL, assignment, changes)


def _lpt_assignment(p: SpiaProblem) -> NDArray[np.int64]:
    """Longest task first, each to the able robot of least load so far (ties: lowest index):
    the assignment ``relaxed_bound`` falls back on when CP-SAT finds none in its time."""
    load = np.zeros(p.n_robots)
    out = np.zeros(len(p.cities), dtype=np.int64)
    for k in np.argsort(-p.cities.service_time, kind="stable"):
        able = np.flatnonzero(p.ability[:, k])
        j = int(able[np.argmin(load[able])])
        out[k], load[j] = j, load[j] + p.cities.service_time[k]
    return out


def _loads(p: SpiaProblem, assignment: NDArray[np.int64]
           ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Each robot's exact load (s) and tool changes under ``assignment``."""
    cs = p.cities
    loads = np.zeros(p.n_robots)
    changes = np.zeros(p.n_robots, dtype=np.int64)
    for j in range(p.n_robots):
        mine = assignment == j
        n_tools = len(np.unique(cs.tool[mine]))
        changes[j] = max(0, n_tools - 1)
        loads[j] = float(cs.service_time[mine].sum()) + p.tool_change_time * changes[j]
    return loads, changes


#: The feasibility probes at the lower bound, tried in turn: (interleave_search, hint the
#: relaxed bound's assignment, deterministic time as a share of time_limit). No one setting
#: finds the optimum of every case quickly; with 4 s of deterministic time each, on 20 ch5-1
#: and 10 ch5-2 cases, the first found 20 and 8 optima, the four together 20 and 9. The first
#: gets the largest share: the two ch5-2 cases (of 20) it missed at 30 s x 0.3 it solved in
#: 13-15 s.
PROBES: tuple[tuple[bool, bool, float], ...] = ((False, True, 0.45), (True, True, 0.1),
                                                (False, False, 0.1), (True, False, 0.1))
SEARCH_RESERVE = 0.25  # of time_limit kept for the optimising search after the probes


@dataclass(frozen=True, slots=True)
class OptimumResult:
    """The oracle's best schedule, the best lower bound on the makespan and whether they meet.

    ``makespan`` and ``tool_changes`` are shaped like ``SpiaResult``'s, so eq. 5.3
    (``efficiency_eq_5_3``) takes them as they are.
    """

    timelines: tuple[Timeline, ...]  # per robot, absolute s (from t0), task ids index the tasks
    makespan: NDArray[np.float64]  # (R,) s from t0: each robot's last end (eq. 5.1 is the max)
    tool_changes: NDArray[np.int64]  # (R,)
    lower_bound: float  # s: no schedule of the case has a makespan below it
    proven: bool  # makespan.max() meets lower_bound: the schedule is optimal
    relaxed_bound: float  # s, ``relaxed_bound``'s share of ``lower_bound``
    hint_makespan: float  # s, of the hint as the oracle timed it (NaN without a hint)
    #: which stage's schedule this is: "relaxed" (the relaxed bound's assignment, timed),
    #: "hint", "probe" (at the lower bound) or "search" (optimising)
    found_by: str
    probes: int  # feasibility probes run
    wall_time: float  # s, everything included

    @property
    def gap(self) -> float:
        """(makespan - lower_bound) / makespan: 0 when proven."""
        ms = float(self.makespan.max()) if len(self.makespan) else 0.0
        return (ms - self.lower_bound) / ms if ms > 0 else 0.0


def orders_of(timelines: Sequence[Timeline]) -> list[list[int]]:
    """Each robot's task indices in start order (a ``hint`` from SPIA's or any schedule)."""
    orders = []
    for t in timelines:
        o = np.argsort(t.start, kind="stable")
        orders.append([int(k) for k in t.task[o][t.kind[o] == TASK]])
    return orders


def assignment_orders(problem: SpiaProblem, assignment: NDArray[np.int64]) -> list[list[int]]:
    """Orders that drill each robot's assigned tasks tool by tool (its installed tool first,
    then ascending), by (x, y) within a tool: one tool change per further tool."""
    p = problem
    cs = p.cities
    orders = []
    for j in range(p.n_robots):
        mine = np.flatnonzero(assignment == j)
        first = cs.tool[mine] != p.current_tool[j]
        o = np.lexsort((cs.y[mine], cs.x[mine], cs.tool[mine], first))
        orders.append([int(k) for k in mine[o]])
    return orders


def _solver(workers: int, interleave: bool, dtime: float, wall: float) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = 0
    solver.parameters.interleave_search = interleave
    solver.parameters.max_deterministic_time = max(0.01, dtime)
    solver.parameters.max_time_in_seconds = max(0.01, wall)
    return solver


def leftover_optimum(problem: SpiaProblem, time_limit: float = 30.0, workers: int = 1,
                     hint: Sequence[Timeline] | Sequence[Sequence[int]] | None = None
                     ) -> OptimumResult:
    """The separation-feasible schedule of least makespan (eq. 5.1), or the best one found and
    a lower bound within about ``time_limit`` s of wall clock (everything included).

    Stages: (1) ``relaxed_bound`` L and its assignment, timed (``assignment_orders``) as a
    first schedule; (2) feasibility probes of the model with the makespan fixed at L
    (``PROBES``, each a share of the time): a tight horizon makes CP-SAT's
    propagation strong, and L is the optimum of most cases, so a probe that finds a schedule
    proves it optimal, and one that proves none exists raises L by a tick; (3) with what is
    left, CP-SAT minimises the makespan between L and the best schedule so far, hinted with it.

    ``hint``: a schedule's per-robot ``Timeline``s (SPIA's, say), kept with its own times
    when they keep the rules in half seconds, or one task order per robot (``orders_of``),
    run as early as separation allows; the result is never worse than it. Each CP-SAT stage
    runs under a deterministic-time limit with ``random_seed`` 0 and ``workers`` workers, so
    results repeat unless the wall clock binds first (a loaded machine).
    """
    clock = time.perf_counter()
    deadline = clock + float(time_limit)
    p = problem
    cs = p.cities
    n, n_rob = len(cs.service_time), p.n_robots
    if n == 0:
        return OptimumResult(tuple(Timeline.empty() for _ in range(n_rob)), np.zeros(n_rob),
                             np.zeros(n_rob, np.int64), 0.0, True, 0.0, math.nan, "relaxed", 0,
                             0.0)
    relaxed = relaxed_bound(p, time_limit=min(10.0, time_limit / 3), workers=workers)
    lb = max(math.ceil(relaxed.lower_bound * TICKS_PER_S - 1e-6),
             max(to_ticks(v) for v in cs.service_time))
    orders = assignment_orders(p, relaxed.assignment)
    starts, best = timed_orders(p, orders)
    found_by, probes, hint_ms = "relaxed", 0, math.nan
    if hint is not None:
        h_orders, h_starts, h_ms = _timed_hint(p, hint)
        hint_ms = h_ms / TICKS_PER_S
        if h_ms <= best:
            orders, starts, best, found_by = h_orders, h_starts, h_ms, "hint"
    for interleave, use_relaxed, share in PROBES:
        wall = deadline - time.perf_counter() - SEARCH_RESERVE * time_limit
        if best <= lb or wall <= 0:
            break
        om = build_model(p, lb, lb)
        if use_relaxed:
            for (k, j), lit in om.presence.items():
                om.model.add_hint(lit, int(relaxed.assignment[k]) == j)
        solver = _solver(workers, interleave, share * time_limit, wall)
        status = solver.solve(om.model)
        probes += 1
        if status == cp_model.OPTIMAL:  # a feasibility model: a schedule at the bound
            (orders, starts), best, found_by = _solution(om, solver, n_rob), lb, "probe"
        elif status == cp_model.INFEASIBLE:
            lb += 1
            break
    if best > lb and deadline - time.perf_counter() > 0:
        om = build_model(p, lb, best)
        add_hint(om, p, orders, starts, best)
        om.model.minimize(om.makespan)
        wall = deadline - time.perf_counter()
        solver = _solver(workers, True, wall, wall)
        status = solver.solve(om.model)
        if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            value = round(solver.objective_value)
            if value < best:
                (orders, starts), best, found_by = _solution(om, solver, n_rob), value, "search"
            lb = max(lb, math.ceil(solver.best_objective_bound - 1e-6))
    exact = _left_shift(p, orders, starts)
    timelines = tuple(_timeline(p, o, exact) for o in orders)
    ms = np.array([t.finish - p.t0 if len(t) else 0.0 for t in timelines])
    lower = max(lb / TICKS_PER_S, relaxed.lower_bound)
    proven = bool(ms.max() <= lower + 1e-6)
    lower = float(ms.max()) if proven else lower  # not above the makespan by rounding noise
    return OptimumResult(
        timelines, ms, np.array([int(np.sum(t.kind == TOOL_CHANGE)) for t in timelines],
                                dtype=np.int64),
        lower, proven, relaxed.lower_bound, hint_ms, found_by, probes,
        time.perf_counter() - clock)


def _timed_hint(p: SpiaProblem, hint: Sequence[Timeline] | Sequence[Sequence[int]]
                ) -> tuple[list[list[int]], NDArray[np.int64], int]:
    """The hint's orders and start ticks, and its makespan (ticks): its own times when it is a
    schedule (``Timeline``s) that keeps the model's rules in ticks, else (or if better) its
    orders run as early as separation allows (``timed_orders``)."""
    cs = p.cities
    timelines = [h for h in hint if isinstance(h, Timeline)]
    if timelines and len(timelines) != len(hint):
        raise ValueError("a hint is either one Timeline or one task order per robot, not both")
    orders = (orders_of(timelines) if timelines else
              [[int(k) for k in o] for o in hint if not isinstance(o, Timeline)])
    starts, ms = timed_orders(p, orders)
    if timelines:
        own = np.zeros(len(cs.service_time), dtype=np.int64)
        for t in timelines:
            m = t.kind == TASK
            own[t.task[m]] = np.round((t.start[m] - p.t0) * TICKS_PER_S).astype(np.int64)
        own_ms = int(max(own[k] + to_ticks(cs.service_time[k]) for o in orders for k in o))
        if own_ms < ms and feasible_ticks(p, orders, own):
            starts, ms = own, own_ms
    return orders, starts, ms


def _solution(om: OracleModel, solver: cp_model.CpSolver, n_rob: int
              ) -> tuple[list[list[int]], NDArray[np.int64]]:
    """Each robot's path (following its arcs from the depot) and every task's start tick."""
    succ: dict[tuple[int, int], int] = {}
    for (j, a, b), lit in om.arcs.items():
        if solver.boolean_value(lit):
            succ[j, a] = b
    orders = []
    for j in range(n_rob):
        order, k = [], succ.get((j, DEPOT), DEPOT)
        while k != DEPOT:
            order.append(k)
            k = succ[j, k]
        orders.append(order)
    return orders, np.array([solver.value(s) for s in om.start], dtype=np.int64)


def _left_shift(p: SpiaProblem, orders: list[list[int]], ticks: NDArray[np.int64]
                ) -> NDArray[np.float64]:
    """Exact start times (s from t0) of a solution: its robot orders and the order in which it
    runs every two conflicting tasks of different robots, each task as early as they allow.

    Processing tasks by (start, end, place on the robot) follows every such edge forward, so
    one pass is the longest path."""
    cs = p.cities
    n = len(cs.service_time)
    robot, place = np.zeros(n, np.int64), np.zeros(n, np.int64)
    for j, o in enumerate(orders):
        robot[o], place[o] = j, np.arange(len(o))
    dur = np.array([to_ticks(v) for v in cs.service_time], dtype=np.int64)
    conflict = conflicts(p)
    key = sorted(range(n), key=lambda k: (ticks[k], ticks[k] + dur[k], place[k], robot[k], k))
    rank = np.empty(n, np.int64)
    rank[key] = np.arange(n)
    prev = {o[i + 1]: o[i] for o in orders for i in range(len(o) - 1)}
    start = np.zeros(n)
    for k in key:
        t = 0.0
        if k in prev:
            q = prev[k]
            t = start[q] + cs.service_time[q] + p.tool_change_time * (cs.tool[q] != cs.tool[k])
        for c in np.flatnonzero(conflict[k] & (rank < rank[k]) & (robot != robot[k])):
            t = max(t, start[c] + cs.service_time[c])
        start[k] = t
    return start


def _timeline(p: SpiaProblem, order: list[int], start: NDArray[np.float64]) -> Timeline:
    """Robot intervals of ``order`` at ``start`` (s from t0): a tool change right before every
    task of another tool than the previous task's, waits (pulled out) in the other gaps."""
    cs = p.cities
    rows: list[tuple[float, float, float, float, float, int, int]] = []
    free, tool = 0.0, -1
    nan = math.nan
    for k in order:
        s = float(start[k])
        change = tool >= 0 and int(cs.tool[k]) != tool
        ready = s - p.tool_change_time if change else s
        if ready > free + 1e-9:
            rows.append((free, ready, nan, nan, 0.0, WAIT, -1))
        if change:
            rows.append((ready, s, nan, nan, 0.0, TOOL_CHANGE, -1))
        rows.append((s, s + float(cs.service_time[k]), float(cs.x[k]), float(cs.y[k]),
                     float(cs.radius[k]), TASK, int(k)))
        free, tool = s + float(cs.service_time[k]), int(cs.tool[k])
    if not rows:
        return Timeline.empty()
    cols = list(zip(*rows, strict=True))
    return Timeline(p.t0 + np.array(cols[0]), p.t0 + np.array(cols[1]), np.array(cols[2]),
                    np.array(cols[3]), np.array(cols[4]), np.array(cols[5], np.int8),
                    np.array(cols[6], np.int64))
