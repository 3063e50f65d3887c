"""Tool-typed leftover cases of seed B Ch. 5 and their two schedulers.

A case is the leftover stage of one two-stage execution (seed B §5.5.1): the nominal stage of
Ch. 3 runs with failures drawn from Table 5.1 (``ch5-1``, ``ch5-2``) and the holes skipped in
each failure become tasks — groups of holes on one rib or spar bay, hence of one tool.

DECISIONS where seed B is silent (docs/wing-cell.md#start-tools, docs/decisions.md#spia-and-tools;
measured with ``bench spia --start-tool R --relegation on|off``, the table in the README):

- Each robot's current tool (``current_tool``, what d1 = 1 starts from; seed B §5.3.1 "the tool
  the robot starts with, determined by either its current tool or the first tool it selects")
  follows a start-tool rule (``START_TOOL_RULES``): ``last-hole``, the tool of the last hole the
  robot drilled in the nominal stage (the rule before issue 25: with spanwise tool bands the four
  robots end in four different bands of their own reach, so d1 = 1 starts them apart for free);
  ``first-tool``, the first tool (7/16 in) for every robot, as installed at the start of the
  day (on the default ``work`` layout only the root pair reaches it, so it still tells the root
  pair where it is); ``shared-draw``, one tool drawn uniformly for all robots; ``draw``, each
  robot's own uniform draw over the four tools. Draws come from the case's own Generator, after
  its failures, so every rule sees the same failures and tasks. Default ``draw``: of the rules
  that carry no spatial information it is the closest to Table 5.4 (sum of the six averages'
  distances, the top heuristic's d1 = 2 as the thesis's M28) on both profiles.
- Relegation of Ch. 3's spanwise overlap band (``two_stage.PlanParams``) is the Ch. 5 case
  model's own setting (``RELEGATION``, ``ch5_plan_params``: every field Ch. 5 depends on is
  given there, so a change of the Ch. 3 defaults does not move Ch. 5). Default ``on`` (0.25, the
  cases before issue 25): without it (1000 cases per profile, ``draw``) the baseline is 1.0
  point closer to Table 5.4 summed over both profiles, but SPIA avg and top are 2.0 to 3.2
  points further each (10.7 summed). The baseline market's margin test is pinned too
  (``CH5_MARGIN_TEST`` = ``buyer``, Ch. 3's reading of Alg. 1 line 14, for one reading in both
  chapters; 40 cases per profile with relegation: its baseline is within 0.3 points of
  ``schedule``'s, 0.1 and 0.3 points further from the thesis's).
- The first leftover tool is a free choice, for SPIA and the baseline alike — no tool change is
  charged before a robot's first leftover task. Efficiency is eq. 5.3 with
  n*_ts = max(0, n_l - m) (``ideal_tool_changes``, the same rule), over the leftover stage, each
  robot's t_tasks,j + t_ts n_ts,j being its leftover makespan (tasks, waits and tool changes).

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
    PlanParams,
    execute_nominal,
    leftover_cities,
    nominal_plan,
)
from assemblyzoo.envs.wing.types import TOOL_CHANGE_TIME, TOOLS, FailureInstance, WingCell
from assemblyzoo.frozen import read_only
from assemblyzoo.planners.scheduling.deconflict import deconflict_sequences
from assemblyzoo.planners.scheduling.leftover import initial_leftover_schedule
from assemblyzoo.planners.scheduling.market import Market, market_optimise
from assemblyzoo.planners.scheduling.metrics import ideal_tool_changes, tool_switch_efficiency
from assemblyzoo.planners.scheduling.spia import SpiaProblem
from assemblyzoo.planners.scheduling.timeline import REPAIR, TASK, TOOL_CHANGE, WAIT, Timeline

#: the rules for each robot's current tool at the start of the leftover stage (module docstring)
START_TOOL_RULES: tuple[str, ...] = ("last-hole", "first-tool", "shared-draw", "draw")
#: DECISION: of the rules without spatial information, the closest to seed B Table 5.4
#: (module docstring, README)
DEFAULT_START_TOOL = "draw"
#: Ch. 5's relegation settings: the share of Ch. 3's spanwise overlap band relegated (0.25 on)
RELEGATION: dict[str, float] = {"off": 0.0, "on": 0.25}
#: DECISION: Ch. 5's cases relegate a quarter of the overlap band (module docstring, README)
DEFAULT_RELEGATION = "on"
#: DECISION: the Ch. 5 baseline's reading of Alg. 1's margin test (``market.MARGIN_TESTS``)
CH5_MARGIN_TEST = "buyer"


def ch5_plan_params(relegation: str = DEFAULT_RELEGATION,
                    margin_test: str = CH5_MARGIN_TEST) -> PlanParams:
    """The two-stage parameters of the Ch. 5 cases and their baseline (seed B §5.5.1), every
    field Ch. 5 depends on given here, so that a change of the Ch. 3 defaults of
    ``two_stage.PlanParams`` leaves Ch. 5 where it is: the spanwise overlap band of the cases
    before issue 25 (the middle spar's band fields do not apply to it), of which
    ``RELEGATION[relegation]`` is relegated, and the baseline market's ``margin_test``."""
    if relegation not in RELEGATION:
        raise ValueError(f"relegation must be one of {tuple(RELEGATION)}, got {relegation!r}")
    return PlanParams(overlap_width=8.0, overlap_fraction=RELEGATION[relegation], side_gap=2.5,
                      max_city_holes=16, bin_width=0.5, axial_bin=2.0,
                      relegation="spanwise-band", margin_test=margin_test,
                      clearance="alpha-d-ee")


@dataclass(frozen=True, slots=True)
class LeftoverCase:
    """One frozen, seeded tool-typed leftover case."""

    problem: SpiaProblem
    cities: Cities  # the tasks with their holes; ``problem.cities`` is ``cities.sites``
    failure_durations: NDArray[np.float64]  # (n_f,) s, every repair of the nominal stage
    failure_x: NDArray[np.float64]  # (n_f,) ft, centroid x of the holes each failure skipped
    nominal_end: float  # s
    profile: str
    seed: int
    coa: int
    tool_layout: str = DEFAULT_TOOL_LAYOUT
    start_tool: str = DEFAULT_START_TOOL  # the rule of ``problem.current_tool``
    plan_params: PlanParams | None = None  # of the nominal plan (None: two_stage's defaults)
    cell_name: str = ""  # the cell's name: wing-coaN (the mock wing), wing-pP-dD (generated)


def plan_for(coa: int, tool_layout: str = DEFAULT_TOOL_LAYOUT,
             params: PlanParams | None = None) -> NominalPlan:
    """The Ch. 3 nominal plan of the mock wing in condition ``coa`` with its tools laid out per
    ``tool_layout`` (``geometry.TOOL_LAYOUTS``) and ``params`` (default ``PlanParams()``, Ch. 3's;
    the Ch. 5 cases pass ``ch5_plan_params``): computed once per process and shared, so its
    arrays are read-only. The one cache of the nominal plan (the envs use it too)."""
    return _cached_plan(int(coa), tool_layout, params if params is not None else PlanParams())


@functools.cache
def _cached_plan(coa: int, tool_layout: str, params: PlanParams) -> NominalPlan:
    return read_only(nominal_plan(wing_cell(coa, tool_layout), params))


def generate_case(profile: str, seed: int, coa: int = 1,
                  tool_layout: str = DEFAULT_TOOL_LAYOUT, start_tool: str = DEFAULT_START_TOOL,
                  relegation: str = DEFAULT_RELEGATION) -> LeftoverCase:
    """The leftover case of failure instance ``seed``: one Generator,
    np.random.default_rng(seed), draws the failures and then any drawn start tools, so the same
    seed gives the same case in any process and every rule sees the same failures."""
    plan = plan_for(coa, tool_layout, ch5_plan_params(relegation))
    rng = np.random.default_rng(seed)
    failures = sample_failures(profile, plan.cell.n_robots, rng)
    return case_from_failures(plan, failures, profile, seed, start_tool, rng)[0]


def last_hole_tools(cell: WingCell, nominal: NominalExecution) -> NDArray[np.int64]:
    """(R,) the tool of the last hole each robot drilled in the nominal stage (``last-hole``)."""
    out = []
    for t in nominal.timelines:
        tasks = t.task[t.kind == TASK]
        out.append(int(cell.tool[np.searchsorted(cell.hole_id, tasks[-1])]))
    return np.array(out)


def start_tools(rule: str, cell: WingCell, nominal: NominalExecution,
                rng: np.random.Generator | None = None) -> NDArray[np.int64]:
    """(R,) each robot's current tool at the start of the leftover stage per ``rule``
    (``START_TOOL_RULES``; seed B §5.3.1). The drawn rules take ``rng`` (the case's Generator)
    and draw uniformly over the cell's ``len(TOOLS)`` tools."""
    if rule not in START_TOOL_RULES:
        raise ValueError(f"start tool rule must be one of {START_TOOL_RULES}, got {rule!r}")
    n = cell.n_robots
    if rule == "last-hole":
        return last_hole_tools(cell, nominal)
    if rule == "first-tool":
        return np.zeros(n, dtype=np.int64)
    if rng is None:
        raise ValueError(f"start tool rule {rule!r} draws: pass the case's Generator")
    if rule == "shared-draw":
        return np.full(n, int(rng.integers(len(TOOLS))), dtype=np.int64)
    return rng.integers(len(TOOLS), size=n).astype(np.int64)


def case_from_failures(plan: NominalPlan, failures: FailureInstance, profile: str = "",
                       seed: int = -1, start_tool: str = "last-hole",
                       rng: np.random.Generator | None = None
                       ) -> tuple[LeftoverCase, NominalExecution]:
    """The leftover case of ``failures`` on ``plan``, with the nominal stage it comes from; the
    robots' current tools per ``start_tool`` (``start_tools``; a drawn rule needs ``rng``, the
    Generator the failures came from). The default stays ``last-hole`` here, for callers that
    hold no Generator (schedule files, large cells); ``generate_case`` uses
    ``DEFAULT_START_TOOL``."""
    cell = plan.cell
    nominal = execute_nominal(plan, failures)
    cities = leftover_cities(plan, nominal.skipped_runs)
    current = start_tools(start_tool, cell, nominal, rng)
    durations = np.concatenate([(t.end - t.start)[t.kind == REPAIR] for t in nominal.timelines])
    fx = np.array([cell.x[run].mean() for _, run in nominal.skipped_runs if len(run)])
    problem = SpiaProblem(
        cities=cities.sites, ability=cities.ability(cell), current_tool=current,
        t0=nominal.end, threshold=cell.rho * cell.d_ee, tool_change_time=TOOL_CHANGE_TIME)
    coa = int(cell.name[8:]) if cell.name.startswith("wing-coa") else 0
    return (LeftoverCase(problem, cities, durations, fx, nominal.end, profile, int(seed), coa,
                         cell.tool_layout, start_tool, plan.params, cell.name), nominal)


def efficiency_eq_5_3(case: LeftoverCase, makespan: NDArray[np.float64],
                      tool_changes: NDArray[np.int64]) -> float:
    """Seed B eq. 5.3 with each robot's leftover makespan (s) and tool-change count."""
    p = case.problem
    n_ideal = ideal_tool_changes(p.cities.tool, int(p.ability.any(axis=1).sum()))
    busy = np.asarray(makespan, float) - p.tool_change_time * np.asarray(tool_changes)
    return tool_switch_efficiency(p.cities.service_time, p.tool_change_time, n_ideal, busy,
                                  tool_changes)


@dataclass(frozen=True, slots=True)
class BaselineResult:
    timelines: tuple[Timeline, ...]
    tool_changes: NDArray[np.int64]  # (R,)
    makespan: NDArray[np.float64]  # (R,) s from t0
    efficiency: float


def timed_with_tool_changes(cities: Cities, seqs: list[list[int]], t0: float,
                            tool_change_time: float, threshold: float) -> tuple[Timeline, ...]:
    """Each robot's city sequence ``seqs[k]`` timed from ``t0`` under the tool model of seed B
    Ch. 5 (module docstring): a tool change of ``tool_change_time`` s wherever a robot's next
    city needs another tool than its previous one (the first tool is free), and the
    execution-time wait gaps that keep ``threshold`` ft of separation
    (``planners/scheduling/deconflict.py``). Table 5.4's baseline is timed so, and the
    schedule file re-times a leftover stage without tools so (``schedule.leftover_figures``)."""
    c = cities.sites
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
    dur = np.where(is_task, c.service_time[idx], tool_change_time)
    x = np.where(is_task, c.x[idx], np.nan)
    y = np.where(is_task, c.y[idx], np.nan)
    rad = np.where(is_task, c.radius[idx], 0.0)
    start = deconflict_sequences(np.full(len(seqs), t0), ptr, dur, x, y, rad, threshold) \
        if len(flat) else np.empty(0)
    timelines = []
    for k in range(len(seqs)):
        a, b = ptr[k], ptr[k + 1]
        s, d = start[a:b], dur[a:b]
        prev = np.r_[t0, (s + d)[:-1]]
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
    return tuple(timelines)


def baseline_schedule(case: LeftoverCase, plan: NominalPlan | None = None) -> BaselineResult:
    """Table 5.4's baseline: the Ch. 3 leftover scheduler with its tool changes counted.

    ``plan`` is the nominal plan the case comes from (default: the mock wing's, by COA).
    """
    if plan is None:
        plan = plan_for(case.coa, case.tool_layout, case.plan_params)
    cell, p, c = plan.cell, case.problem, case.cities
    t0 = np.full(cell.n_robots, p.t0)
    market = Market(c.sites, p.ability, t0, cell.beta, cell.separation_threshold,
                    plan.params.margin_test, plan.params.clearance, cell.d_ee)
    seqs, _ = initial_leftover_schedule(market, p.ability, c.owner, plan.leftover_start_x,
                                        cell.separation_threshold, c.extended)
    seqs, _ = market_optimise(market, seqs)
    timelines = timed_with_tool_changes(c, seqs, p.t0, p.tool_change_time,
                                        cell.separation_threshold)
    tc = np.array([int(np.sum(t.kind == TOOL_CHANGE)) for t in timelines], dtype=np.int64)
    ms = np.array([t.finish - p.t0 if len(t) else 0.0 for t in timelines])
    return BaselineResult(tuple(timelines), tc, ms, efficiency_eq_5_3(case, ms, tc))
