"""Execution-time re-optimisation: CitySplit and rail mobility (seed B §4.4.2-4.4.3, §4.5).

The leftover stage at given bases and the stationary placement search (§4.4, §4.4.1) are in
envs/wing/leftover_bases.py (re-exported here); this module re-plans that stage while it runs.

* ``next_event`` / ``apply_event``: §4.4.2-4.4.3. When the first-to-finish robot r_i'
  (earliest planned finish, ties to the lower index) completes its schedule at t_c, the cities
  in service are cut (planners/scheduling/citysplit.py), a new market is opened on the
  remainders with S_i' = {} (``event_market``), and r_i' may first move its base along its
  rail.
* ``run_citysplit``: events iterated up to ``max_events``; a mobile r_i' takes the candidate
  base of highest efficiency, each candidate judged by finishing the remaining events without
  further moves (staying put is a candidate and wins ties), so mobility never ends below
  CitySplit alone from the same start.
* Two readings of where mobile robots start. §4.4.2: "base mobility can produce the same base
  placement effect as stationary base placement (changing the base location before schedule
  generation and execution)", so the mobility strategy itself only moves during execution.
  Nominal reading (§4.5.1 (iv)-(v) as written): mobile robots start at x_b,nom
  (``run_citysplit`` on ``leftover_state``). Pre-placed reading (``run_mobile_preplaced``):
  mobile robots first take the bases of §4.4.1's placement search, which a rail can reach
  before the leftover stage, then CitySplit and mobility run from there.

DECISIONS where seed B is silent: moving the base takes |dx| / ``rail_speed`` s during which
the robot is out of the cell; the done part of a cut city keeps the disc it was scheduled with,
its remainder gets its own centroid and extent; a hole in progress at t_c is finished first;
the rail's stops are the §4.5.1 candidates around x_b,nom in both readings (a pre-placed robot
starts at one of them and may move to any other), so both readings search the same positions;
the pre-placed start is the §4.4.1 optimum as that search defines it (the leftover stage
without CitySplit), not a joint search over start bases and later moves.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.leftover_bases import (
    Event,
    LeftoverState,
    Piece,
    ability_from_bases,
    cities_of_holes,
    efficiency_upper_bound,
    leftover_state,
    nominal_bases,
    placement_case,
    schedule_of,
    timed_sequences,
)
from assemblyzoo.envs.wing.two_stage import NominalPlan
from assemblyzoo.envs.wing.types import FailureInstance
from assemblyzoo.planners.scheduling.base_placement import ReachFn, candidate_offsets
from assemblyzoo.planners.scheduling.citysplit import cut_sequence
from assemblyzoo.planners.scheduling.market import Market, market_optimise

__all__ = [
    "ONE_RAIL", "RAIL_SPEED", "Event", "EventMarket", "LeftoverState", "Piece",
    "ability_from_bases", "apply_event", "candidate_offsets", "efficiency_upper_bound",
    "event_market", "finish_events", "leftover_state", "next_event", "nominal_bases",
    "placement_case", "rail_candidates", "run_citysplit", "run_mobile_preplaced", "schedule_of",
]

RAIL_SPEED = 1.0  # ft/s (0.3 m/s full scale), DECISION
ONE_RAIL = (1, 3)  # robots 2 and 4 of seed B §4.5.1 (the top side, r_t1 and r_t2)


@dataclass(frozen=True, slots=True)
class EventMarket:
    """The market opened at an event (seed B §4.4.3), before Alg. 1 runs on it."""

    market: Market  # cities = the remainders; t0 = when each robot is free (travel included)
    cities: Cities
    seqs: tuple[tuple[int, ...], ...]  # per robot, its remainders in order; S_i' = ()
    committed: tuple[Piece, ...]  # every interval done or in service by the cut
    bases: NDArray[np.float64]  # (R, 2) ft, r_i' moved
    base_x_before: float  # ft, r_i' before the move


def next_event(state: LeftoverState) -> tuple[int, float] | None:
    """(r_i', t_c): the next robot to finish after the last event, if others still work."""
    finish = state.finish_times()
    last = state.events[-1].time if state.events else -np.inf
    live = np.flatnonzero(finish > last + 1e-9)
    if len(live) == 0:
        return None
    k = int(live[np.argmin(finish[live])])
    if not np.any(finish > finish[k] + 1e-9):
        return None
    return k, float(finish[k])


def event_market(state: LeftoverState, robot: int, t_c: float, base_x: float | None = None,
                 rail_speed: float = RAIL_SPEED, reach_fn: ReachFn | None = None
                 ) -> EventMarket:
    """Seed B §4.4.3: CitySplit at ``t_c`` and the new market, ``robot`` at ``base_x``."""
    reach_fn = state.reach_fn if reach_fn is None else reach_fn
    cell = state.plan.cell
    cities = state.cities
    sites = cities.sites
    committed = list(state.committed)
    holes: list[NDArray[np.int64]] = []
    owner: list[int] = []
    geometry: list[int | None] = []  # the old city whose disc a whole pending city keeps
    t0 = np.empty(cell.n_robots)
    for k, (seq, st) in enumerate(zip(state.seqs, state.starts, strict=True)):
        times = [cell.service_time[cities.holes[c]] for c in seq]
        cut = cut_sequence(st, times, t_c)
        for p in cut.done:
            c = seq[p]
            committed.append(Piece(k, cities.holes[c], float(st[p]),
                                   float(st[p] + sites.service_time[c]), float(sites.x[c]),
                                   float(sites.y[c]), float(sites.radius[c])))
        if cut.cut_position >= 0:
            c = seq[cut.cut_position]
            h = cities.holes[c]
            committed.append(Piece(k, h[:cut.holes_done], float(st[cut.cut_position]),
                                   cut.cut_end, float(sites.x[c]), float(sites.y[c]),
                                   float(sites.radius[c])))
            holes.append(h[cut.holes_done:])
            owner.append(k)
            geometry.append(None)
        for p in cut.pending:
            holes.append(cities.holes[seq[p]])
            owner.append(k)
            geometry.append(seq[p])
        # never before the end of work committed at an earlier event (a hole in progress)
        busy = max([p.end for p in state.committed if p.robot == k], default=t_c)
        t0[k] = max(cut.t_free, t_c, busy)
    bases = state.bases.copy()
    before = float(bases[robot, 0])
    if base_x is not None and base_x != before:
        bases[robot, 0] = base_x
        t0[robot] += abs(base_x - before) / rail_speed
    new = cities_of_holes(cell.x, cell.y, cell.service_time, cell.tool, holes, owner)
    fresh = new.sites  # arrays just built here, not shared with any caller
    for i, g in enumerate(geometry):  # pending cities keep their arrays exactly
        if g is not None:
            fresh.x[i], fresh.y[i], fresh.radius[i] = sites.x[g], sites.y[g], sites.radius[g]
    ability = ability_from_bases(state.plan, new, bases, reach_fn)
    market = Market(new.sites, ability, t0, cell.beta, cell.separation_threshold)
    seqs = tuple(tuple(i for i in range(len(new)) if owner[i] == k)
                 for k in range(cell.n_robots))
    return EventMarket(market, new, seqs, tuple(committed), bases, before)


def apply_event(state: LeftoverState, robot: int, t_c: float, base_x: float | None = None,
                rail_speed: float = RAIL_SPEED, reach_fn: ReachFn | None = None
                ) -> LeftoverState:
    """Seed B §4.4.3: CitySplit at ``t_c``, ``robot`` (r_i') moved to ``base_x``, new market
    optimised by Alg. 1 and timed against the committed pieces."""
    em = event_market(state, robot, t_c, base_x, rail_speed, reach_fn)
    seqs, mstats = market_optimise(em.market, [list(s) for s in em.seqs])
    fixed = [p for p in em.committed if p.end > t_c]
    starts = timed_sequences(em.cities, seqs, em.market.t0, fixed,
                             state.plan.cell.separation_threshold)
    stats = dict(state.stats)
    stats["market_runs"] = stats.get("market_runs", 0) + 1
    stats["sales"] = stats.get("sales", 0) + mstats.sales
    event = Event(t_c, robot, em.base_x_before, float(em.bases[robot, 0]))
    return replace(state, bases=em.bases, committed=em.committed, cities=em.cities,
                   seqs=tuple(tuple(s) for s in seqs), starts=starts,
                   events=(*state.events, event), stats=stats)


def rail_candidates(state: LeftoverState, robot: int, offsets: NDArray[np.float64],
                    rail_limits: tuple[float, float] | None = None) -> NDArray[np.float64]:
    """Candidate base x (ft) of ``robot``: nominal + offsets, inside ``rail_limits``."""
    xs = nominal_bases(state.plan)[robot, 0] + np.asarray(offsets, np.float64)
    if rail_limits is not None:
        xs = xs[(xs >= rail_limits[0] - 1e-9) & (xs <= rail_limits[1] + 1e-9)]
    return xs


def finish_events(state: LeftoverState, max_events: int, rail_speed: float = RAIL_SPEED
                  ) -> LeftoverState:
    """Run the remaining events (up to ``max_events`` in all) with every robot staying put."""
    while len(state.events) < max_events:
        ev = next_event(state)
        if ev is None:
            break
        state = apply_event(state, ev[0], ev[1], None, rail_speed)
    return state


def run_citysplit(state: LeftoverState, movable: tuple[int, ...] = (), max_events: int = 1,
                  offsets: NDArray[np.float64] | None = None, rail_speed: float = RAIL_SPEED,
                  rail_limits: tuple[float, float] | None = None) -> LeftoverState:
    """Seed B §4.4.2-4.4.3: CitySplit events, r_i' moving when it is in ``movable``."""
    offsets = candidate_offsets() if offsets is None else offsets
    evaluated = 0
    while len(state.events) < max_events:
        ev = next_event(state)
        if ev is None:
            break
        k, t_c = ev
        here = float(state.bases[k, 0])
        best = apply_event(state, k, t_c, None, rail_speed)
        if k in movable:
            best_eff = schedule_of(finish_events(best, max_events, rail_speed)).efficiency
            xs = rail_candidates(state, k, offsets, rail_limits)
            for x in sorted(xs.tolist(), key=lambda x: (abs(x - here), x)):
                if abs(x - here) < 1e-12:
                    continue
                trial = apply_event(state, k, t_c, x, rail_speed)
                eff = schedule_of(finish_events(trial, max_events, rail_speed)).efficiency
                evaluated += 1
                if eff > best_eff:
                    best, best_eff = trial, eff
        state = best
    stats = dict(state.stats)
    stats["candidates_evaluated"] = stats.get("candidates_evaluated", 0) + evaluated
    return replace(state, stats=stats)


def run_mobile_preplaced(plan: NominalPlan, failures: FailureInstance,
                         movable: tuple[int, ...] | None = None, max_events: int = 1,
                         offsets: NDArray[np.float64] | None = None,
                         rail_speed: float = RAIL_SPEED,
                         rail_limits: tuple[float, float] | None = None,
                         reach_fn: ReachFn | None = None) -> LeftoverState:
    """Pre-placed reading of seed B §4.4.2: the leftover stage planned at the bases of the
    §4.4.1 placement search, then CitySplit with mobility of r_i' (default: every robot
    mobile). ``rail_limits`` bounds the moves during execution only."""
    offsets = candidate_offsets() if offsets is None else np.asarray(offsets, np.float64)
    movable = tuple(range(plan.cell.n_robots)) if movable is None else movable
    placed, _ = placement_case(plan, failures, offsets, reach_fn)
    return run_citysplit(placed, movable, max_events, offsets, rail_speed, rail_limits)
