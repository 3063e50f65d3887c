"""Tool-typed leftover cases of seed B Ch. 5 and their two schedulers.

A case is the leftover stage of one two-stage execution (seed B §5.5.1): the nominal stage of
Ch. 3 runs with failures drawn from Table 5.1 (``ch5-1``, ``ch5-2``) and the holes skipped in
each failure become tasks — groups of holes on one rib or spar bay, hence of one tool. Each
robot ends the nominal stage with the tool of the last hole it drilled (``current_tool``, what
d1 = 1 starts from). DECISION (docs/wing-cell.md#tools; seed B §5.3.1 "the tool the robot starts
with, determined by either its current tool or the first tool it selects"): the first leftover tool
is a free choice, for SPIA and the baseline alike — no tool change is charged before a robot's first
leftover task. Efficiency is eq. 5.3 with n*_ts = max(0, n_l - m) (``ideal_tool_changes``, the
same rule), over the leftover stage, each robot's t_tasks,j + t_ts n_ts,j being its leftover
makespan (tasks, waits and tool changes).

The baseline of Table 5.4 is the Ch. 3 leftover scheduler (initial schedule on extended
partitions, market optimiser) on the same tasks, with a tool change inserted wherever a robot's
next task needs another tool than its previous one, and execution-time wait gaps keeping
separation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT, wing_cell
from assemblyzoo.envs.wing.two_stage import (
    NominalExecution,
    NominalPlan,
    execute_nominal,
    leftover_cities,
    nominal_plan,
)
from assemblyzoo.envs.wing.types import TOOL_CHANGE_TIME, FailureInstance
from assemblyzoo.frozen import read_only
from assemblyzoo.planners.scheduling.deconflict import deconflict_sequences
from assemblyzoo.planners.scheduling.leftover import initial_leftover_schedule
from assemblyzoo.planners.scheduling.market import Market, market_optimise
from assemblyzoo.planners.scheduling.metrics import ideal_tool_changes, tool_switch_efficiency
from assemblyzoo.planners.scheduling.spia import SpiaProblem
from assemblyzoo.planners.scheduling.timeline import REPAIR, TASK, TOOL_CHANGE, WAIT, Timeline


@dataclass(frozen=True, slots=True)
class LeftoverCase:
    """One frozen, seeded tool-typed leftover case."""

    problem: SpiaProblem
    cities: Cities  # the tasks, with their holes (indices into the cell's holes)
    failure_durations: NDArray[np.float64]  # (n_f,) s, every repair of the nominal stage
    failure_x: NDArray[np.float64]  # (n_f,) ft, centroid x of the holes each failure skipped
    nominal_end: float  # s
    profile: str
    seed: int
    coa: int
    tool_layout: str = DEFAULT_TOOL_LAYOUT


@functools.cache
def plan_for(coa: int, tool_layout: str = DEFAULT_TOOL_LAYOUT) -> NominalPlan:
    """The Ch. 3 nominal plan of the mock wing in condition ``coa`` with its tools laid out per
    ``tool_layout`` (``geometry.TOOL_LAYOUTS``): computed once per process and shared, so its
    arrays are read-only. The one cache of the nominal plan (the envs use it too)."""
    return read_only(nominal_plan(wing_cell(coa, tool_layout)))


def generate_case(profile: str, seed: int, coa: int = 1,
                  tool_layout: str = DEFAULT_TOOL_LAYOUT) -> LeftoverCase:
    """The leftover case of failure instance ``seed`` (np.random.default_rng(seed))."""
    plan = plan_for(coa, tool_layout)
    failures = sample_failures(profile, plan.cell.n_robots, np.random.default_rng(seed))
    return case_from_failures(plan, failures, profile, seed)[0]


def case_from_failures(plan: NominalPlan, failures: FailureInstance, profile: str = "",
                       seed: int = -1) -> tuple[LeftoverCase, NominalExecution]:
    """The leftover case of ``failures`` on ``plan``, with the nominal stage it comes from."""
    cell = plan.cell
    nominal = execute_nominal(plan, failures)
    cities = leftover_cities(plan, nominal.skipped_runs)
    last_tool = []
    for t in nominal.timelines:
        tasks = t.task[t.kind == TASK]
        last_tool.append(int(cell.tool[np.searchsorted(cell.hole_id, tasks[-1])]))
    durations = np.concatenate([(t.end - t.start)[t.kind == REPAIR] for t in nominal.timelines])
    fx = np.array([cell.x[run].mean() for _, run in nominal.skipped_runs if len(run)])
    problem = SpiaProblem(
        service_time=cities.service_time, x=cities.x, y=cities.y, radius=cities.radius,
        tool=cities.tool, ability=cities.ability(cell), current_tool=np.array(last_tool),
        t0=nominal.end, threshold=cell.rho * cell.d_ee, tool_change_time=TOOL_CHANGE_TIME)
    coa = int(cell.name[8:]) if cell.name.startswith("wing-coa") else 0
    return (LeftoverCase(problem, cities, durations, fx, nominal.end, profile, int(seed), coa,
                         cell.tool_layout), nominal)


def efficiency_eq_5_3(case: LeftoverCase, makespan: NDArray[np.float64],
                      tool_changes: NDArray[np.int64]) -> float:
    """Seed B eq. 5.3 with each robot's leftover makespan (s) and tool-change count."""
    p = case.problem
    n_ideal = ideal_tool_changes(p.tool, int(p.ability.any(axis=1).sum()))
    busy = np.asarray(makespan, float) - p.tool_change_time * np.asarray(tool_changes)
    return tool_switch_efficiency(p.service_time, p.tool_change_time, n_ideal, busy,
                                  tool_changes)


@dataclass(frozen=True, slots=True)
class BaselineResult:
    timelines: tuple[Timeline, ...]
    tool_changes: NDArray[np.int64]  # (R,)
    makespan: NDArray[np.float64]  # (R,) s from t0
    efficiency: float


def baseline_schedule(case: LeftoverCase, plan: NominalPlan | None = None) -> BaselineResult:
    """Table 5.4's baseline: the Ch. 3 leftover scheduler with its tool changes counted.

    ``plan`` is the nominal plan the case comes from (default: the mock wing's, by COA).
    """
    plan = plan_for(case.coa, case.tool_layout) if plan is None else plan
    cell, p, c = plan.cell, case.problem, case.cities
    t0 = np.full(cell.n_robots, p.t0)
    market = Market(c.service_time, c.x, c.y, c.radius, p.ability, t0, cell.beta,
                    cell.separation_threshold)
    seqs, _ = initial_leftover_schedule(market, p.ability, c.owner, plan.leftover_start_x,
                                        cell.separation_threshold)
    seqs, _ = market_optimise(market, seqs)
    items: list[list[tuple[int, int]]] = []  # (kind, task) per robot
    for seq in seqs:
        tool, row = (int(c.tool[seq[0]]) if seq else -1), []  # the first tool is free
        for city in seq:
            if int(c.tool[city]) != tool:
                row.append((TOOL_CHANGE, -1))
                tool = int(c.tool[city])
            row.append((TASK, city))
        items.append(row)
    flat = [it for row in items for it in row]
    ptr = np.cumsum([0] + [len(row) for row in items]).astype(np.int64)
    is_task = np.array([k == TASK for k, _ in flat], dtype=bool)
    idx = np.array([t if t >= 0 else 0 for _, t in flat], dtype=np.int64)
    dur = np.where(is_task, c.service_time[idx], p.tool_change_time)
    x = np.where(is_task, c.x[idx], np.nan)
    y = np.where(is_task, c.y[idx], np.nan)
    rad = np.where(is_task, c.radius[idx], 0.0)
    start = deconflict_sequences(t0, ptr, dur, x, y, rad, cell.separation_threshold) \
        if len(flat) else np.empty(0)
    timelines = []
    for k in range(cell.n_robots):
        a, b = ptr[k], ptr[k + 1]
        s, d = start[a:b], dur[a:b]
        prev = np.r_[p.t0, (s + d)[:-1]]
        gap = s > prev + 1e-9
        kinds = np.array([kd for kd, _ in flat[a:b]], np.int8)
        tasks = np.array([t for _, t in flat[a:b]], np.int64)
        st = np.r_[s, prev[gap]]
        o = np.argsort(st, kind="stable")
        n_gap = int(gap.sum())
        timelines.append(Timeline(
            st[o], np.r_[s + d, s[gap]][o], np.r_[x[a:b], np.full(n_gap, np.nan)][o],
            np.r_[y[a:b], np.full(n_gap, np.nan)][o], np.r_[rad[a:b], np.zeros(n_gap)][o],
            np.r_[kinds, np.full(n_gap, WAIT, np.int8)][o],
            np.r_[tasks, np.full(n_gap, -1, np.int64)][o]))
    tc = np.array([int(np.sum(t.kind == TOOL_CHANGE)) for t in timelines], dtype=np.int64)
    ms = np.array([t.finish - p.t0 if len(t) else 0.0 for t in timelines])
    return BaselineResult(tuple(timelines), tc, ms, efficiency_eq_5_3(case, ms, tc))
