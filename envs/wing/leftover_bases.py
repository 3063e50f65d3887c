"""The Ch. 3 leftover stage at given robot bases, and the stationary placement search
(seed B §4.4, §4.4.1).

The nominal stage and its failures are those of Ch. 3 (two_stage.py, at the nominal bases);
Ch. 4's methods act on the leftover stage only (§4.5.1: "the methods were used for the leftover
scheduling, although the nominal schedule was still required for the generation of failures
and for calculating efficiency").

* ``leftover_state``: the Ch. 3 leftover stage (initial schedule + Alg. 1 market) with the
  ability matrix built from given bases (§4.4); at the nominal bases it is ``run_two_stage``.
* ``placement_case``: §4.4.1's stationary placement search over 11^R candidate combinations.
* ``LeftoverState`` / ``schedule_of``: the plan in hand (committed pieces plus the current
  market's plan) that the execution-time events of envs/wing/mobility.py re-plan, and the
  whole two-stage schedule it stands for.

DECISION where seed B is silent: a city whose owner cannot reach it from the given bases goes
to the able robot preferred by ``_reassign_owners`` (a function of the ability matrix only).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.schedule import CITY_ID_BASE, WingSchedule
from assemblyzoo.envs.wing.two_stage import (
    NominalExecution,
    NominalPlan,
    execute_nominal,
    leftover_cities,
)
from assemblyzoo.envs.wing.types import FailureInstance
from assemblyzoo.planners.scheduling.base_placement import (
    AbilityMemo,
    PlacementResult,
    ReachFn,
    candidate_offsets,
    city_ability,
    hole_ability,
    makespan_lower_bound,
    placement_search,
)
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.deconflict import deconflict_with_fixed
from assemblyzoo.planners.scheduling.leftover import initial_leftover_schedule
from assemblyzoo.planners.scheduling.market import Market, market_optimise
from assemblyzoo.planners.scheduling.metrics import two_stage_efficiency
from assemblyzoo.planners.scheduling.timeline import TASK, WAIT, Timeline


@dataclass(frozen=True, slots=True)
class Piece:
    """A task interval committed before a re-optimisation event (never re-planned)."""

    robot: int
    holes: NDArray[np.int64]
    start: float
    end: float
    x: float
    y: float
    radius: float


@dataclass(frozen=True, slots=True)
class Event:
    """One re-optimisation: robot ``robot`` finished at ``time`` s; base x before / after."""

    time: float
    robot: int
    base_x_before: float
    base_x_after: float


@dataclass(frozen=True, slots=True)
class LeftoverState:
    """The leftover stage as planned now: committed pieces plus the current market's plan."""

    plan: NominalPlan
    nominal: NominalExecution
    bases: NDArray[np.float64]  # (R, 2) ft
    committed: tuple[Piece, ...]
    cities: Cities  # the current market's cities
    seqs: tuple[tuple[int, ...], ...]  # per robot, indices into ``cities``
    starts: tuple[NDArray[np.float64], ...]  # per robot, start (s) of each city of seqs
    events: tuple[Event, ...] = ()
    stats: dict[str, float] = field(default_factory=dict)
    reach_fn: ReachFn | None = None  # ability source (None: the reach disc); kept by events

    def finish_times(self) -> NDArray[np.float64]:
        """(R,) s: when each robot's current plan ends (its re-entry time when empty)."""
        out = np.empty(len(self.seqs))
        for k, (seq, st) in enumerate(zip(self.seqs, self.starts, strict=True)):
            mine = [p.end for p in self.committed if p.robot == k]
            base = max([self.nominal.end, *mine])
            out[k] = st[-1] + self.cities.sites.service_time[seq[-1]] if seq else base
        return out


def cities_of_holes(cell_x: NDArray[np.float64], cell_y: NDArray[np.float64],
                    cell_t: NDArray[np.float64], cell_tool: NDArray[np.int64],
                    holes: list[NDArray[np.int64]], owner: list[int]) -> Cities:
    """Cities of the given hole groups (centroid, extent, service time, tool, owner)."""
    x = np.array([cell_x[h].mean() for h in holes], dtype=np.float64).reshape(-1)
    y = np.array([cell_y[h].mean() for h in holes], dtype=np.float64).reshape(-1)
    r = np.array([np.hypot(cell_x[h] - cx, cell_y[h] - cy).max()
                  for h, cx, cy in zip(holes, x, y, strict=True)]).reshape(-1)
    sites = CitySet(np.array([cell_t[h].sum() for h in holes], dtype=np.float64).reshape(-1),
                    x, y, r, np.array([cell_tool[h[0]] for h in holes], dtype=np.int64).reshape(-1))
    return Cities(tuple(holes), sites, np.array(owner, dtype=np.int64).reshape(-1))


def nominal_bases(plan: NominalPlan) -> NDArray[np.float64]:
    """(R, 2) ft, the Ch. 3 bases x_b,nom."""
    return np.array([r.base for r in plan.cell.robots], dtype=np.float64)


def ability_from_bases(plan: NominalPlan, cities: Cities, bases: NDArray[np.float64],
                       reach_fn: ReachFn | None = None) -> NDArray[np.bool_]:
    """(R, n_c) city ability of the market from base positions (seed B §4.4)."""
    cell = plan.cell
    reach = np.array([r.reach for r in cell.robots])
    return city_ability(hole_ability(bases, reach, cell.x, cell.y, reach_fn), cities.holes)


def _reassign_owners(ability: NDArray[np.bool_], owner: NDArray[np.int64]) -> NDArray[np.int64]:
    """Owner kept when it reaches its city; else the able robot on the owner's side nearest in
    pair order, then the other side's (index order r_b1, r_t1, r_b2, r_t2: side = k % 2).
    Reads the ability entry by entry (base_placement.AbilityMemo traces it)."""
    out = owner.copy()
    for c in range(len(owner)):
        o = int(owner[c])
        if ability[o, c]:
            continue
        able = [k for k in range(ability.shape[0]) if ability[k, c]]
        if able:
            out[c] = min(able, key=lambda k: (k % 2 != o % 2, abs(k // 2 - o // 2), k))
    return out


def timed_sequences(cities: Cities, seqs: list[list[int]], t0: NDArray[np.float64],
                    fixed: list[Piece], threshold: float) -> tuple[NDArray[np.float64], ...]:
    """Per robot, start (s) of each city of ``seqs`` with the execution-time wait gaps that
    keep separation against each other and against the ``fixed`` committed pieces."""
    sites = cities.sites
    flat = np.array([c for s in seqs for c in s], dtype=np.int64)
    ptr = np.cumsum([0] + [len(s) for s in seqs]).astype(np.int64)
    f = np.array([[p.start, p.end, p.x, p.y, p.radius] for p in fixed]).reshape(-1, 5)
    start = deconflict_with_fixed(
        np.asarray(t0, np.float64), ptr, sites.service_time[flat], sites.x[flat],
        sites.y[flat], sites.radius[flat], *(np.ascontiguousarray(f[:, i]) for i in range(5)),
        np.array([p.robot for p in fixed], dtype=np.int64), threshold)
    return tuple(start[ptr[k]:ptr[k + 1]] for k in range(len(seqs)))


def _initial(plan: NominalPlan, nominal: NominalExecution, cities: Cities,
             ability: NDArray[np.bool_]) -> tuple[list[list[int]], int]:
    """Owners from the ability, then the §3.3.1 initial leftover schedule (and its unsafe
    count); reads the ability entry by entry only."""
    cell = plan.cell
    thr = cell.separation_threshold
    market = Market(cities.sites, ability, np.full(cell.n_robots, nominal.end), cell.beta, thr)
    owner = _reassign_owners(ability, cities.owner)
    seqs, init = initial_leftover_schedule(market, ability, owner, plan.leftover_start_x, thr,
                                           cities.extended)
    return seqs, init.unsafe


def _leftover_from_ability(plan: NominalPlan, nominal: NominalExecution, cities: Cities,
                           ability: NDArray[np.bool_], initial: Any = None
                           ) -> tuple[tuple[tuple[int, ...], ...], tuple[NDArray, ...], dict]:
    cell = plan.cell
    thr = cell.separation_threshold
    t0 = np.full(cell.n_robots, nominal.end)
    market = Market(cities.sites, ability, t0, cell.beta, thr)
    seqs, unsafe = (initial or _initial)(plan, nominal, cities, ability)
    seqs, mstats = market_optimise(market, [list(s) for s in seqs])
    starts = timed_sequences(cities, seqs, t0, [], thr)
    stats = {"market_runs": 1, "sales": mstats.sales, "initial_unsafe": unsafe}
    return tuple(tuple(s) for s in seqs), starts, stats


def leftover_state(plan: NominalPlan, failures: FailureInstance,
                   bases: NDArray[np.float64] | None = None, reach_fn: ReachFn | None = None,
                   nominal: NominalExecution | None = None) -> LeftoverState:
    """The Ch. 3 leftover stage with the market's ability built from ``bases`` (default:
    nominal, which reproduces ``run_two_stage``)."""
    nominal = nominal or execute_nominal(plan, failures)
    bases = nominal_bases(plan) if bases is None else np.asarray(bases, dtype=np.float64)
    cities = leftover_cities(plan, nominal.skipped_runs)
    ability = ability_from_bases(plan, cities, bases, reach_fn)
    seqs, starts, stats = _leftover_from_ability(plan, nominal, cities, ability)
    return LeftoverState(plan, nominal, bases, (), cities, seqs, starts, (), stats, reach_fn)


def efficiency_upper_bound(plan: NominalPlan, nominal: NominalExecution, cities: Cities,
                           ability: NDArray[np.bool_]) -> float:
    """Eq. 3.4 with the longest leftover schedule at its lower bound (no schedule beats it)."""
    cell = plan.cell
    lb = makespan_lower_bound(ability, cities.sites.service_time)
    return two_stage_efficiency(cell.total_service_time, nominal.repair_time,
                                np.full(cell.n_robots, nominal.end + lb))


def placement_case(plan: NominalPlan, failures: FailureInstance,
                   offsets: NDArray[np.float64] | None = None, reach_fn: ReachFn | None = None,
                   search: Callable[..., PlacementResult] = placement_search
                   ) -> tuple[LeftoverState, PlacementResult]:
    """Seed B §4.4.1: best stationary bases (x offsets from nominal) for this case."""
    offsets = candidate_offsets() if offsets is None else np.asarray(offsets, np.float64)
    nominal = execute_nominal(plan, failures)
    cities = leftover_cities(plan, nominal.skipped_runs)
    nom = nominal_bases(plan)
    rows = np.empty((len(nom), len(offsets), len(cities)), dtype=bool)
    for c, dx in enumerate(offsets):
        rows[:, c] = ability_from_bases(plan, cities, nom + [dx, 0.0], reach_fn)

    nominal_finish = np.array([t.finish for t in nominal.timelines])
    # the initial schedule reads few ability entries: memoised by its reads (exact)
    # an AbilityReader reads like the ability array (entry by entry): hence the ignore
    init_memo = AbilityMemo(lambda a: _initial(plan, nominal, cities, a))  # type: ignore[arg-type]

    def evaluate(ability: NDArray[np.bool_]) -> float:
        seqs, starts, _ = _leftover_from_ability(plan, nominal, cities, ability,
                                                 lambda *_: init_memo(ability))
        finish = nominal_finish.copy()
        for k, (seq, st) in enumerate(zip(seqs, starts, strict=True)):
            if seq:
                finish[k] = max(finish[k], st[-1] + cities.sites.service_time[seq[-1]])
        return two_stage_efficiency(plan.cell.total_service_time, nominal.repair_time, finish)

    if search is placement_search:
        result = search(rows, evaluate, lambda a: efficiency_upper_bound(plan, nominal, cities, a),
                        traced=False)
    else:
        result = search(rows, evaluate)
    result.stats.initial_runs = init_memo.runs
    bases = nom + np.c_[offsets[list(result.combination)], np.zeros(len(nom))]
    return leftover_state(plan, failures, bases, reach_fn, nominal), result


def schedule_of(state: LeftoverState, method: str = "citysplit") -> WingSchedule:
    """The whole two-stage schedule of ``state`` (eq. 3.4), every leftover piece a task."""
    plan, cities = state.plan, state.cities
    cell, sites = plan.cell, cities.sites
    pieces = list(state.committed)
    for k, (seq, st) in enumerate(zip(state.seqs, state.starts, strict=True)):
        for c, s in zip(seq, st, strict=True):
            pieces.append(Piece(k, cities.holes[c], float(s), float(s + sites.service_time[c]),
                                float(sites.x[c]), float(sites.y[c]), float(sites.radius[c])))
    final = cities_of_holes(cell.x, cell.y, cell.service_time, cell.tool,
                            [p.holes for p in pieces], [p.robot for p in pieces])
    for i, p in enumerate(pieces):  # each interval keeps the disc it was scheduled with
        final.sites.x[i], final.sites.y[i], final.sites.radius[i] = p.x, p.y, p.radius
    timelines = []
    for k in range(cell.n_robots):
        mine = sorted((p.start, i) for i, p in enumerate(pieces) if p.robot == k)
        rows, t = [], state.nominal.end
        for s, i in mine:
            p = pieces[i]
            if s > t + 1e-9:
                rows.append((t, s, np.nan, np.nan, 0.0, WAIT, -1))
            rows.append((p.start, p.end, p.x, p.y, p.radius, TASK, CITY_ID_BASE + i))
            t = p.end
        a = np.array(rows, dtype=np.float64).reshape(-1, 7)
        left = Timeline(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5].astype(np.int8),
                        a[:, 6].astype(np.int64))
        timelines.append(Timeline.concat([state.nominal.timelines[k], left]))
    finish = np.array([t.finish for t in timelines])
    eff = two_stage_efficiency(cell.total_service_time, state.nominal.repair_time, finish)
    stats = {**state.stats, "events": len(state.events), "cities": len(final),
             "moves": sum(e.base_x_after != e.base_x_before for e in state.events)}
    return WingSchedule(method, tuple(timelines), final, state.nominal.repair_time,
                        state.nominal.end, eff, float(finish.max()), stats)

