"""One wing case end to end: the two-stage method, the same without the market optimiser,
the greedy baseline of seed B §3.4, SPIA (Ch. 5) and the exact leftover oracle, each as a
``WingSchedule`` of robot timelines.

A ``WingSchedule``'s timelines hold what each scheduler planned and may leave gaps (before the
leftover stage, after a robot's last task); ``explicit_timelines`` fills every gap with an
``IDLE`` interval that says where the robot is, so that each robot's intervals cover
[0, makespan] — what the exported file holds (``export.py``) and what separation is checked
on.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.schedule_timelines import CITY_ID_BASE, WingSchedule
from assemblyzoo.envs.wing.schedule_timelines import IDLE as IDLE
from assemblyzoo.envs.wing.schedule_timelines import KIND_NAMES_EXPLICIT as KIND_NAMES_EXPLICIT
from assemblyzoo.envs.wing.schedule_timelines import explicit_timelines as explicit_timelines
from assemblyzoo.envs.wing.two_stage import (
    NominalExecution,
    NominalPlan,
    execute_nominal,
    leftover_cities,
)
from assemblyzoo.envs.wing.types import FailureInstance
from assemblyzoo.planners.scheduling.deconflict import deconflict_sequences
from assemblyzoo.planners.scheduling.greedy import greedy_simulate, nearest_neighbour_order
from assemblyzoo.planners.scheduling.leftover import initial_leftover_schedule
from assemblyzoo.planners.scheduling.market import Market, market_optimise
from assemblyzoo.planners.scheduling.metrics import two_stage_efficiency
from assemblyzoo.planners.scheduling.timeline import (
    OVERLAP_EPS,
    REPAIR,
    TASK,
    TOOL_CHANGE,
    WAIT,
    Timeline,
)

if TYPE_CHECKING:
    from assemblyzoo.envs.wing.spia_case import LeftoverCase

METHODS: tuple[str, ...] = ("two-stage", "no-optimisation", "greedy")
#: The methods whose leftover stage models tools (seed B Ch. 5: SPIA, and the rollout and the
#: oracle on its tool-typed cases): tool_change intervals where a robot's next task needs
#: another tool. The nominal stage of every method, and the leftover stage of the Ch. 3
#: methods (two-stage, no-optimisation, greedy), have no tools (seed B Ch. 3).
TOOL_MODEL_METHODS: frozenset[str] = frozenset({"spia", "rollout", "optimum"})




def _city_timeline(cities: Cities, seq: list[int], start: NDArray[np.float64], t0: float
                   ) -> Timeline:
    """Task intervals of ``seq`` at ``start`` with pulled-out waits filling the gaps."""
    c, s = cities.sites, np.asarray(seq, dtype=np.int64)
    end = start + c.service_time[s]
    prev = np.concatenate(([t0], end[:-1]))
    gap = start > prev + 1e-9
    k = int(gap.sum())
    nan = np.full(k, np.nan)
    st = np.concatenate((start, prev[gap]))
    o = np.argsort(st, kind="stable")

    def cat(tasks: NDArray, waits: NDArray) -> NDArray:  # the tasks' then the waits' rows
        return np.concatenate((tasks, waits))[o]

    return Timeline(st[o], cat(end, start[gap]), cat(c.x[s], nan), cat(c.y[s], nan),
                    cat(c.radius[s], np.zeros(k)),
                    cat(np.full(len(s), TASK, np.int8), np.full(k, WAIT, np.int8)),
                    cat(CITY_ID_BASE + s, np.full(k, -1, np.int64)))


def _finish(plan: NominalPlan, method: str, nominal: tuple[Timeline, ...],
            leftover: list[Timeline], cities: Cities, repair: NDArray[np.float64],
            t_l: float, stats: dict[str, float]) -> WingSchedule:
    timelines = tuple(Timeline.concat([a, b]) for a, b in zip(nominal, leftover, strict=True))
    finish = np.array([t.finish for t in timelines])
    eff = two_stage_efficiency(plan.cell.total_service_time, repair, finish)
    return WingSchedule(method, timelines, cities, repair, t_l, eff, float(finish.max()), stats)


def run_two_stage(plan: NominalPlan, failures: FailureInstance, optimise: bool = True
                  ) -> WingSchedule:
    """Seed B §3.2-3.3: nominal stage, initial leftover schedule, market optimiser (Alg. 1)."""
    cell = plan.cell
    nominal = execute_nominal(plan, failures)
    cities = leftover_cities(plan, nominal.skipped_runs)
    ability = cities.ability(cell)
    t0 = np.full(cell.n_robots, nominal.end)
    market = Market(cities.sites, ability, t0, cell.beta, cell.separation_threshold,
                    plan.params.margin_test, plan.params.clearance, cell.d_ee)
    seqs, init = initial_leftover_schedule(market, ability, cities.owner, plan.leftover_start_x,
                                           cell.separation_threshold, cities.extended)
    stats: dict[str, float] = {"cities": len(cities), "initial_unsafe": init.unsafe,
                               "initial_reassigned": init.reassigned,
                               "initial_fallback": init.fallback}
    if optimise:
        seqs, mstats = market_optimise(market, seqs)
        stats.update(sales=mstats.sales, placements_checked=mstats.placements_checked,
                     market_capped=int(mstats.capped))
    leftover = _deconflicted(cities, seqs, nominal.end, cell.separation_threshold)
    stats["leftover_wait"] = sum(float((t.end - t.start)[t.kind == WAIT].sum()) for t in leftover)
    method = "two-stage" if optimise else "no-optimisation"
    return _finish(plan, method, nominal.timelines, leftover, cities, nominal.repair_time,
                   nominal.end, stats)


def _deconflicted(cities: Cities, seqs: list[list[int]], t_l: float, threshold: float
                  ) -> list[Timeline]:
    """Execution-time wait gaps (planners/scheduling/deconflict.py) on the city sequences."""
    sites = cities.sites
    flat = np.array([c for s in seqs for c in s], dtype=np.int64)
    ptr = np.cumsum([0] + [len(s) for s in seqs]).astype(np.int64)
    start = deconflict_sequences(np.full(len(seqs), t_l), ptr, sites.service_time[flat],
                                 sites.x[flat], sites.y[flat], sites.radius[flat], threshold)
    return [_city_timeline(cities, s, start[ptr[k]:ptr[k + 1]], t_l) for k, s in enumerate(seqs)]


def _simulate(t0: NDArray[np.float64], orders: list[NDArray[np.int64]],
              dur: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64],
              r: NDArray[np.float64], failures: FailureInstance | None, threshold: float
              ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
    n_rob = len(orders)
    flat = np.concatenate(orders) if orders else np.empty(0, np.int64)
    ptr = np.cumsum([0] + [len(o) for o in orders]).astype(np.int64)
    if failures is None:
        first = np.full(n_rob, np.inf)
        recur = np.full(n_rob, np.inf)
        repairs = np.zeros((n_rob, 0))
    else:
        first = np.array(failures.first)
        recur = np.array(failures.recurrence)
        repairs = np.vstack(failures.repairs)
    start, events = greedy_simulate(t0, ptr, dur[flat], x[flat], y[flat], r[flat], first, recur,
                                    repairs, threshold)
    return [start[ptr[k]:ptr[k + 1]] for k in range(n_rob)], events


def _events_timeline(events: NDArray[np.float64], k: int) -> Timeline:
    e = events[events[:, 0] == k]
    return Timeline(e[:, 2], e[:, 3], e[:, 4], e[:, 5], np.zeros(len(e)),
                    e[:, 1].astype(np.int8), np.full(len(e), -1, np.int64))


def _parked_radius(t: Timeline) -> Timeline:
    """A wait the greedy spends parked at a city occupies that city's disc, as the simulation
    counted it (``greedy_simulate`` commits the parked radius), not the radius 0 of its event
    rows."""
    radius = t.radius.copy()
    for k in np.flatnonzero((t.kind == WAIT) & ~np.isnan(t.x)):
        if k > 0 and t.x[k] == t.x[k - 1] and t.y[k] == t.y[k - 1]:
            radius[k] = radius[k - 1]
    return Timeline(t.start, t.end, t.x, t.y, radius, t.kind, t.task)


def run_greedy(plan: NominalPlan, failures: FailureInstance) -> WingSchedule:
    """Seed B §3.4's greedy baseline: same partitions, starts and leftover partitioning,
    nearest-neighbour sequencing, wait gaps instead of collisions."""
    cell = plan.cell
    thr = cell.separation_threshold
    orders = []
    for seq in plan.offset.sequences:
        nn = nearest_neighbour_order(cell.x[seq], cell.y[seq], 0)  # from the same start hole
        orders.append(seq[nn])
    zeros = np.zeros(cell.n_holes)
    starts, events = _simulate(np.zeros(cell.n_robots), orders, cell.service_time, cell.x,
                               cell.y, zeros, failures, thr)
    nominal, runs, repair = [], [], np.zeros(cell.n_robots)
    for k, (order, st) in enumerate(zip(orders, starts, strict=True)):
        done = ~np.isnan(st)
        skipped = np.flatnonzero(~done)
        for run in np.split(skipped, np.flatnonzero(np.diff(skipped) > 1) + 1):
            if len(run):
                runs.append((k, order[run]))
        h = order[done]
        task = Timeline(st[done], st[done] + cell.service_time[h], cell.x[h], cell.y[h],
                        np.zeros(len(h)), np.zeros(len(h), np.int8), cell.hole_id[h])
        ev = _events_timeline(events, k)
        repair[k] = float((ev.end - ev.start)[ev.kind == REPAIR].sum())
        merged = Timeline.concat([task, ev])
        o = np.argsort(merged.start, kind="stable")
        nominal.append(Timeline(*(getattr(merged, f)[o] for f in Timeline.__slots__)))
    t_l = max(t.finish for t in nominal)
    cities = leftover_cities(plan, tuple(runs))
    sites, left_orders = cities.sites, []
    for k in range(cell.n_robots):
        mine = np.flatnonzero(cities.owner == k)
        if len(mine) == 0:
            left_orders.append(mine)
            continue
        last = nominal[k].task[nominal[k].kind == TASK]
        lx, ly = (cell.x[np.searchsorted(cell.hole_id, last[-1])],
                  cell.y[np.searchsorted(cell.hole_id, last[-1])]) if len(last) else (0.0, 0.0)
        first = int(np.argmin(np.hypot(sites.x[mine] - lx, sites.y[mine] - ly)))
        left_orders.append(mine[nearest_neighbour_order(sites.x[mine], sites.y[mine], first)])
    l_starts, l_events = _simulate(np.full(cell.n_robots, t_l), left_orders,
                                   sites.service_time, sites.x, sites.y, sites.radius, None,
                                   thr)
    leftover = []
    for k, (order, st) in enumerate(zip(left_orders, l_starts, strict=True)):
        task = Timeline(st, st + sites.service_time[order], sites.x[order], sites.y[order],
                        sites.radius[order], np.zeros(len(order), np.int8),
                        CITY_ID_BASE + order)
        merged = Timeline.concat([task, _events_timeline(l_events, k)])
        o = np.argsort(merged.start, kind="stable")
        leftover.append(_parked_radius(Timeline(*(getattr(merged, f)[o]
                                                  for f in Timeline.__slots__))))
    waits = sum(float((t.end - t.start)[t.kind == WAIT].sum()) for t in nominal + leftover)
    return _finish(plan, "greedy", tuple(nominal), leftover, cities, repair, t_l,
                   {"cities": len(cities), "wait_time": waits})


def run_spia(plan: NominalPlan, failures: FailureInstance, heuristic_id: int,
             start_tool: str = "last-hole", rng: np.random.Generator | None = None
             ) -> WingSchedule:
    """Seed B Ch. 5: the nominal stage of Ch. 3, then SPIA (Alg. 2) on the tool-typed leftovers.

    The robots' current tools follow ``start_tool`` (``spia_case.start_tools``; a drawn rule
    takes ``rng``, the Generator the failures were drawn from, as ``generate_case`` does, so
    that ``schedule wing`` schedules the very case of ``generate_case``); the same for
    ``run_rollout`` and ``run_optimum``.

    ``efficiency`` is eq. 3.4 over the whole schedule; ``stats`` holds eq. 5.3 of the leftover
    stage (``efficiency_eq_5_3``) and the tool changes.
    """
    from assemblyzoo.envs.wing.spia_case import case_from_failures, efficiency_eq_5_3
    from assemblyzoo.planners.scheduling.spia import spia

    case, nominal = case_from_failures(plan, failures, start_tool=start_tool, rng=rng)
    result = spia(case.problem, heuristic_id)
    stats = {"cities": len(case.cities), "heuristic_id": heuristic_id,
             "efficiency_eq_5_3": efficiency_eq_5_3(case, result.makespan, result.tool_changes),
             "tool_changes": int(result.tool_changes.sum())}
    return _with_leftover(plan, "spia", nominal, case, result.timelines, stats)


def _with_leftover(plan: NominalPlan, method: str, nominal: NominalExecution,
                   case: LeftoverCase, timelines: Sequence[Timeline],
                   stats: dict[str, float]) -> WingSchedule:
    """The nominal stage followed by a leftover schedule whose task ids index the case's
    cities (SPIA, rollout, the oracle)."""
    leftover = []
    for tl in timelines:
        task = np.where(tl.kind == TASK, CITY_ID_BASE + tl.task, -1)
        leftover.append(Timeline(tl.start, tl.end, tl.x, tl.y, tl.radius, tl.kind, task))
    return _finish(plan, method, nominal.timelines, leftover, case.cities, nominal.repair_time,
                   nominal.end, stats)


def run_rollout(plan: NominalPlan, failures: FailureInstance, base: int = 5,
                start_tool: str = "last-hole", rng: np.random.Generator | None = None
                ) -> WingSchedule:
    """The nominal stage of Ch. 3, then the fortified one-step rollout over SPIA's
    per-decision heuristic choices with ``base`` as base heuristic (``planners/scheduling/
    rollout.py``); ``stats`` holds eq. 5.3 of the leftover stage and the tool changes."""
    from assemblyzoo.envs.wing.spia_case import case_from_failures, efficiency_eq_5_3
    from assemblyzoo.planners.scheduling.rollout import RolloutParams, rollout

    case, nominal = case_from_failures(plan, failures, start_tool=start_tool, rng=rng)
    ro = rollout(case.problem, RolloutParams(base=base))
    r = ro.result
    stats = {"cities": len(case.cities), "base_heuristic": base,
             "efficiency_eq_5_3": efficiency_eq_5_3(case, r.makespan, r.tool_changes),
             "tool_changes": int(r.tool_changes.sum()), "decisions": len(ro.choices),
             "completions": ro.stats.completions}
    return _with_leftover(plan, "rollout", nominal, case, r.timelines, stats)


def run_optimum(plan: NominalPlan, failures: FailureInstance, time_limit: float = 30.0,
                workers: int = 1, start_tool: str = "last-hole",
                rng: np.random.Generator | None = None) -> WingSchedule:
    """The nominal stage of Ch. 3, then the exact leftover oracle (``leftover_optimum``) on the
    tool-typed leftovers of seed B Ch. 5, hinted with the schedule of SPIA's best heuristic on
    the case (VBS), so its leftover stage is never longer than any SPIA heuristic's.

    ``time_limit`` is wall-clock seconds for the oracle
    (docs/architecture.md#work-counts-and-budgets allows wall-clock budgets in CLI experiments; the
    schedule can depend on it). ``stats`` holds eq. 5.3 of the leftover stage, the tool changes, the
    oracle's lower bound on the leftover makespan (s), its gap and whether it proved the schedule
    optimal (1) or not (0).
    """
    from assemblyzoo.envs.wing.spia_case import case_from_failures, efficiency_eq_5_3
    from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
    from assemblyzoo.planners.scheduling.leftover_oracle import leftover_optimum
    from assemblyzoo.planners.scheduling.spia import spia

    case, nominal = case_from_failures(plan, failures, start_tool=start_tool, rng=rng)
    runs = [spia(case.problem, k) for k in range(N_HEURISTICS)]
    vbs = min((r for r in runs if r.complete), key=lambda r: r.makespan.max(), default=None)
    result = leftover_optimum(case.problem, time_limit=time_limit, workers=workers,
                              hint=None if vbs is None else vbs.timelines)
    stats = {"cities": len(case.cities),
             "efficiency_eq_5_3": efficiency_eq_5_3(case, result.makespan, result.tool_changes),
             "tool_changes": int(result.tool_changes.sum()),
             "leftover_makespan": float(result.makespan.max()),
             "leftover_lower_bound": result.lower_bound, "optimum_gap": result.gap,
             "proven_optimal": int(result.proven), "time_limit": float(time_limit)}
    return _with_leftover(plan, "optimum", nominal, case, result.timelines, stats)


def stage_models(sched: WingSchedule) -> dict[str, bool]:
    """Which stages of ``sched`` model tool changes (``TOOL_MODEL_METHODS``; a method of
    another name models them where its leftover stage holds a tool change)."""
    leftover = sched.method in TOOL_MODEL_METHODS or any(
        bool(np.any((t.kind == TOOL_CHANGE) & (t.start >= sched.leftover_start - OVERLAP_EPS)))
        for t in sched.timelines)
    return {"nominal": False, "leftover": leftover}


def _stage_tasks(sched: WingSchedule, leftover: bool) -> list[NDArray[np.int64]]:
    """Per robot the task ids of one stage's task intervals, in time order (a leftover
    interval starts at or after ``leftover_start``)."""
    out = []
    for t in sched.timelines:
        late = t.start >= sched.leftover_start - OVERLAP_EPS
        out.append(t.task[(t.kind == TASK) & (late if leftover else ~late)])
    return out


def tool_switches(tools: Sequence[NDArray[np.int64]]) -> int:
    """Tool changes that per-robot tool sequences need: one wherever a robot's next task
    needs another tool than its previous one; the first tool is free (``spia_case``)."""
    return int(sum(int(np.sum(t[1:] != t[:-1])) for t in tools))


def nominal_figures(plan: NominalPlan, sched: WingSchedule) -> dict[str, float | int]:
    """``metrics.nominal`` of the schedule file (docs/formats.md#schedule-file): the stage's
    end (s) and the tool changes its sequences need (the stage models none, seed B Ch. 3)."""
    cell = plan.cell
    tools = [cell.tool[np.searchsorted(cell.hole_id, ids)] for ids in _stage_tasks(sched, False)]
    return {"end": float(sched.leftover_start), "tool_changes": tool_switches(tools)}


def leftover_figures(plan: NominalPlan, sched: WingSchedule, tool_change_time: float
                     ) -> dict[str, float | int]:
    """``metrics.leftover`` of the schedule file (docs/formats.md#schedule-file): figures of
    the leftover stage that every method shares, so that methods compare on one model.

    ``start`` (s), ``tasks`` and ``holes`` (counts), ``makespan`` (s from ``start`` to the
    stage's last interval, under the method's own model), ``tool_changes`` (what the robots'
    task sequences need, first tool free: the stage's tool_change intervals where it models
    tools) and ``makespan_tool_model``: the leftover makespan under the tool model of seed B
    Ch. 5 — the stage's own where it models tools, else its sequences re-timed with a tool
    change of ``tool_change_time`` s at each change and execution-time waits for separation,
    as Table 5.4's baseline is timed (``spia_case.timed_with_tool_changes``)."""
    from assemblyzoo.envs.wing.spia_case import timed_with_tool_changes

    c, t_l = sched.cities, sched.leftover_start
    seqs = [(ids - CITY_ID_BASE).tolist() for ids in _stage_tasks(sched, True)]
    makespan = max(0.0, sched.makespan - t_l)
    if stage_models(sched)["leftover"]:
        changes = sum(int(np.sum((t.kind == TOOL_CHANGE) & (t.start >= t_l - OVERLAP_EPS)))
                      for t in sched.timelines)
        tool_model = makespan
    else:
        changes = tool_switches([c.sites.tool[np.asarray(s, np.int64)] for s in seqs])
        timed = timed_with_tool_changes(c, seqs, t_l, tool_change_time,
                                        plan.cell.separation_threshold)
        tool_model = max([0.0] + [t.finish - t_l for t in timed if len(t)])
    return {"start": float(t_l), "tasks": len(c), "holes": int(sum(len(h) for h in c.holes)),
            "makespan": float(makespan), "tool_changes": int(changes),
            "makespan_tool_model": float(tool_model)}


def run_case(plan: NominalPlan, failures: FailureInstance, method: str) -> WingSchedule:
    """Dispatch on ``method`` (one of ``METHODS``)."""
    if method == "two-stage":
        return run_two_stage(plan, failures, optimise=True)
    if method == "no-optimisation":
        return run_two_stage(plan, failures, optimise=False)
    if method == "greedy":
        return run_greedy(plan, failures)
    raise ValueError(f"unknown method {method!r}; choose one of {METHODS}")
