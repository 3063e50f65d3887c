"""Soft-precedence iterated auctions, seed B Algorithm 2 (§5.4.1, Remarks 1-2).

Tasks are grouped into global layers by tool, and into local layers T_{i,j} by what robot j
reaches. Before the first bidding round every buyer's current layer T_{c,j} is initialised per
d1 (lines 6-7) — the layer of its installed tool, or the one d4 selects — with no tool change:
Alg. 2 appends t_tc only at jumps (lines 29, 31), so the first layer is a free choice (§5.3.1:
"the tool the robot starts with, determined by either its current tool or the first tool it
selects"). Buyers then take turns; the bidder (fewest tasks in its current layer during the
first m* rounds, then shortest makespan) bids on every task of its current layer at the pruned
placements — next to tasks of the same tool, and the end of its schedule — with
b = beta_k * w_{k,l} when w_{k,l} > rho * d_ee, else 0. The highest bid buys. With no acceptable
bid the bidder appends a wait gap just long enough for another robot to become the bidder;
once its wait gaps since the last purchase exceed gamma * t_tc (d3) it removes them and jumps to
another layer (d4), appending a tool change. A bidder with no other layer to jump to keeps the
wait (mandatory wait gap, Remark 2); one whose current layer is empty jumps; one with no task
left in reach leaves the buyer set.

``SpiaAuction`` is the steppable state, one decision per ``step(heuristic)`` with the
heuristic chosen per step: first one initialisation step per buyer (lines 6-7, buyers in index
order, that robot's d1/d4 choose its T_c), then one bidding round per step (lines 9-33).
``spia(problem, heuristic_id)`` is the loop over it with one heuristic throughout.

DECISIONS where seed B is silent: waits and tool changes take the robot out of the cell (no
position); a bid's w is capped at ``W_CAP`` ft so that bids of placements that coincide with
no other robot still rank by beta_k; the wait gap is 1 s longer than the gap to the next
longer schedule (Remark 1). No wasted jumps: a jump first removes the wait gaps that led to it
(whatever the reason for the jump — d3's limit or an emptied layer), a tool change that no task
followed is replaced by the next one instead of executing both, and a jump back to the tool of
the robot's last task (or a jump before its first task: the first tool is free) installs
nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.heuristics import PRIORITY_BETA, Heuristic
from assemblyzoo.planners.scheduling.spia_kernels import item_rows, layer_bid, pruned_placements
from assemblyzoo.planners.scheduling.spia_types import SpiaProblem, SpiaResult, SpiaStats
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT, Timeline

__all__ = ["SpiaAuction", "SpiaProblem", "SpiaResult", "SpiaStats", "W_CAP", "pruned_placements",
           "result_of", "spia"]
W_CAP = 100.0  # ft
WAIT_MARGIN = 1.0  # s


@dataclass(slots=True)
class _Robot:
    kind: list[int] = field(default_factory=list)
    task: list[int] = field(default_factory=list)
    dur: list[float] = field(default_factory=list)
    layer: int = -1  # tool of the current layer, -1 until initialised (lines 6-7)
    tool: int = -1  # installed tool
    waits_since_purchase: int = 0
    tried: set[int] = field(default_factory=set)  # layers left unbought at ``tried_at``
    tried_at: float = -1.0  # s, the schedule end those layers were left at
    wait_time: float = 0.0
    jumps: int = 0  # layer jumps (a jump back to the installed tool changes nothing)
    bid: bool = False
    cache: tuple | None = None  # (kind, task, rows, version) of the items, see ``_cached``
    version: int = 0  # bumped on every change of the items
    ms: float = 0.0  # s, ``makespan`` at ``ms_version``
    ms_version: int = 0

    def clone(self) -> _Robot:
        """A copy with lists and set of its own; the cached arrays are shared (never
        written)."""
        return _Robot(kind=list(self.kind), task=list(self.task), dur=list(self.dur),
                      layer=self.layer, tool=self.tool,
                      waits_since_purchase=self.waits_since_purchase, tried=set(self.tried),
                      tried_at=self.tried_at, wait_time=self.wait_time, jumps=self.jumps,
                      bid=self.bid, cache=self.cache, version=self.version, ms=self.ms,
                      ms_version=self.ms_version)

    @property
    def makespan(self) -> float:
        """s, the items' durations summed in order (cached per ``version``)."""
        if self.ms_version != self.version:
            self.ms, self.ms_version = float(sum(self.dur)), self.version
        return self.ms


class SpiaAuction:
    """The state of one SPIA run: ``step`` runs one bidding round of Algorithm 2."""

    def __init__(self, problem: SpiaProblem) -> None:
        self.problem = problem
        self.remaining = np.ones(len(problem.cities), dtype=bool)
        self.robots = [_Robot(tool=int(t)) for t in problem.current_tool]
        self.buyers = [j for j in range(problem.n_robots) if problem.ability[j].any()]
        self.first_rounds = len(self.buyers)  # m*
        #: buyers whose T_c is not initialised yet (lines 6-7), in index order
        self.uninitialised = list(self.buyers)
        self.stats = SpiaStats()
        self._concat: tuple | None = None
        self._conflicting: list[int] = []
        self._owned = set(range(problem.n_robots))  # robots no other auction shares
        c = problem.cities
        #: plain-Python copies of the case's per-task values (read per round, never written)
        self._task_tool: list[int] = c.tool.tolist()
        self._service: list[float] = c.service_time.tolist()
        self._tools = sorted(set(self._task_tool))
        self._overlap = problem.overlap
        overlap = self._overlap.tolist()
        #: (4, n) service time, x, y, radius of every task, the rows ``layer_bid`` reads
        self._rows = np.array([c.service_time, c.x, c.y, c.radius], dtype=np.float64)
        able = problem.ability.tolist()
        layers: dict[tuple[int, int], list[int]] = {(j, t): [] for j in range(problem.n_robots)
                                                    for t in self._tools}
        for j, row in enumerate(able):
            for task, reached in enumerate(row):
                if reached:
                    layers[(j, self._task_tool[task])].append(task)
        #: static local layers before any purchase: (robot, tool) -> task indices, ascending
        self._static = {key: np.array(idx, dtype=np.int64) for key, idx in layers.items()}
        #: remaining tasks per local layer and their reach overlaps summed (d4's mean), kept
        #: up to date on every purchase
        self._count = {key: len(idx) for key, idx in layers.items()}
        self._overlap_sum = {key: sum(overlap[t] for t in idx) for key, idx in layers.items()}
        self._reachers = [[j for j, reached in enumerate(col) if reached]
                          for col in problem.ability.T.tolist()]
        self._left = len(c)  # remaining tasks: ``remaining.sum()``

    def copy(self) -> SpiaAuction:
        """An independent auction in the same state: stepping it never changes this one.

        The problem, the static layers and every cached array are shared (none is ever
        written); only what a round changes is copied — the remaining mask, the layer counts and
        overlap sums, the buyer lists and the stats (seed B Alg. 2's state). Robots are
        copied on write: both auctions share every robot until one of them steps it
        (``_own``)."""
        new = object.__new__(SpiaAuction)
        new.__dict__.update(self.__dict__)
        new.remaining = self.remaining.copy()
        new.robots = list(self.robots)
        self._owned, new._owned = set(), set()
        new.buyers = list(self.buyers)
        new.uninitialised = list(self.uninitialised)
        new.stats = replace(self.stats)
        new._count = dict(self._count)
        new._overlap_sum = dict(self._overlap_sum)
        new._conflicting = list(self._conflicting)
        return new

    def _own(self, j: int) -> _Robot:
        """Robot j, copied first if another auction may share it (copy-on-write)."""
        if j not in self._owned:
            self.robots[j] = self.robots[j].clone()
            self._owned.add(j)
        return self.robots[j]

    # -- queries ----------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return not self._left or not self.buyers

    def local_layer(self, j: int, tool: int) -> NDArray[np.int64]:
        """T_{i,j}: the remaining tasks of ``tool`` that robot j reaches."""
        idx = self._static.get((j, tool))
        if idx is None:
            return np.empty(0, dtype=np.int64)
        return idx[self.remaining[idx]]

    def local_tools(self, j: int) -> list[int]:
        """Tools of robot j's non-empty local layers, ascending."""
        return [t for t in self._tools if self._count[(j, t)] > 0]

    def next_bidder(self) -> int:
        """Line 9 and the first-round rule of §5.4.1 (ties: lowest robot index)."""
        if self.done:
            raise RuntimeError("the auction is over: no bidder")
        if self.uninitialised:
            return self.uninitialised[0]
        if self.stats.rounds < self.first_rounds:
            fresh = [j for j in self.buyers if not self.robots[j].bid] or self.buyers

            def layer_size(j: int) -> int:  # |T_{c,j}|, else the tasks j reaches
                n = self._count.get((j, self.robots[j].layer), 0)
                return n if n else sum(self._count[(j, t)] for t in self._tools)

            return min(fresh, key=lambda j: (layer_size(j), j))
        return min(self.buyers, key=lambda j: (self.robots[j].makespan, j))

    @property
    def blocking_robots(self) -> list[int]:
        """Robots that blocked the end of the last bidder's schedule in its failed bid."""
        return list(self._conflicting)

    def timelines(self) -> list[Timeline]:
        return [self._timeline(j) for j in range(self.problem.n_robots)]

    # -- one round ----------------------------------------------------------------------------
    def step(self, heuristic: Heuristic) -> int:
        """One decision with ``heuristic`` for the acting robot (``next_bidder``): while some
        buyer's T_c is not initialised, that buyer's initial layer (lines 6-7), else one
        bidding round (lines 9-33). Returns the robot's index."""
        j = self.next_bidder()
        r = self._own(j)
        if self.uninitialised:
            self.uninitialised.pop(0)
            self._initialise(j, heuristic)
            return j
        self.stats.rounds += 1
        r.bid = True
        tools = self.local_tools(j)
        if not tools:
            self.buyers.remove(j)  # line 33
            return j
        start = r.makespan
        if not self._count.get((j, r.layer), 0):  # T_{c,j} is empty
            self._jump(j, [t for t in tools if t != r.layer], heuristic, start, start)
            return j
        if self._buy(j, heuristic):
            return j
        others = [t for t in tools if t != r.layer]
        self._wait(j)
        if others and r.wait_time > heuristic.gamma * self.problem.tool_change_time:
            self._jump(j, others, heuristic, start, r.makespan)  # lines 27-29
        return j

    # -- internals ----------------------------------------------------------------------------
    def _choose_layer(self, j: int, tools: list[int], heuristic: Heuristic) -> int:
        """d4: the layer of maximum (b4 = 1) or minimum (b4 = 2) mean reach overlap (``tools``
        name non-empty layers; the mean is the kept sum over the kept count, an exact integer
        ratio as numpy's mean of the layer's overlaps)."""
        score = {t: self._overlap_sum[(j, t)] / self._count[(j, t)] for t in tools}
        sign = -1.0 if heuristic.b4 == 1 else 1.0
        return min(tools, key=lambda t: (sign * score[t], t))

    def _initialise(self, j: int, heuristic: Heuristic) -> None:
        """Lines 6-7: T_{c,j} per d1 (the installed tool's layer when b1 = 1 and it is
        non-empty, else d4's choice); the robot starts on it with no tool change."""
        r = self.robots[j]
        tools = self.local_tools(j)
        if heuristic.b1 == 1 and r.tool in tools:
            r.layer = r.tool
        else:
            r.layer = self._choose_layer(j, tools, heuristic)
        r.tool = r.layer
        self.stats.initialised += 1

    def _jump(self, j: int, tools: list[int], heuristic: Heuristic, start: float,
              waited: float) -> None:
        """Lines 27-31 without wasted work: the waits and any tool change after the robot's
        last task are dropped (they end in this jump), then the tool of the new layer is
        installed unless the last task already used it (or there is no task yet).

        ``start`` is the robot's schedule end when this round began, ``waited`` after the
        round's wait gap. The schedule never ends before ``start`` (a wait fills the
        difference): time is not refunded below the instant the robot decided at. A robot
        may try each layer once at that instant; a jump to a layer it already left unbought
        there keeps the round's wait (ends no earlier than ``waited``), so every round
        without a purchase moves time on within n_l jumps and the auction cannot cycle."""
        r = self.robots[j]
        if not tools:
            return
        if r.tried_at != start:
            r.tried, r.tried_at = set(), start
        r.tried.add(r.layer)
        r.version += 1
        while r.kind and r.kind[-1] != TASK:
            r.kind.pop()
            r.task.pop()
            r.dur.pop()
        r.layer = self._choose_layer(j, tools, heuristic)
        task_tool = self._task_tool
        last = next((task_tool[t] for k, t in zip(reversed(r.kind), reversed(r.task),
                                                  strict=True)
                     if k == TASK), -1)
        if last >= 0 and last != r.layer:
            self._append(r, TOOL_CHANGE, -1, self.problem.tool_change_time)
        short = (waited if r.layer in r.tried else start) - r.makespan
        if short > 1e-9:
            self._append(r, WAIT, -1, short)
        r.tool = r.layer
        r.waits_since_purchase, r.wait_time = 0, 0.0  # d3 counts waits in the current layer
        r.jumps += 1
        self.stats.jumps += 1

    def _append(self, r: _Robot, kind: int, task: int, dur: float) -> None:
        r.version += 1
        r.kind.append(kind)
        r.task.append(task)
        r.dur.append(dur)

    def _wait(self, j: int) -> None:
        """Remark 1: a wait just longer than the gap to the shortest schedule among the
        robots that block the bidder (those too close to every candidate at the end of its
        schedule), so that the conflict can clear before the bidder bids again."""
        r = self.robots[j]
        own = r.makespan
        blockers = self._conflicting or [k for k in range(self.problem.n_robots) if k != j]
        longer = [self.robots[k].makespan for k in blockers if self.robots[k].makespan > own]
        gap = (min(longer) - own if longer else 0.0) + WAIT_MARGIN
        self._append(r, WAIT, -1, gap)
        r.waits_since_purchase += 1
        r.wait_time += gap
        self.stats.waits += 1

    def _buy(self, j: int, heuristic: Heuristic) -> bool:
        """Lines 12-26: bid on every task of T_{c,j} (non-empty) at the pruned placements
        (``layer_bid``); buy the best if its bid is positive, else note the blocking robots."""
        p = self.problem
        r = self.robots[j]
        kind, task_ids, rows, _ = self._cached(j)
        cat, ptr = self._all_timelines()
        task, pos, bid, blocking, n_bids = layer_bid(
            p.t0, kind, task_ids, rows, self._static[(j, r.layer)], self.remaining, self._rows,
            p.cities.tool, self._overlap, r.layer, heuristic.b2 == 1, PRIORITY_BETA, cat, ptr,
            j, p.threshold, W_CAP)
        self.stats.bids_evaluated += n_bids
        if bid <= 0:
            self._conflicting = blocking.tolist()
            return False
        r.version += 1
        r.kind.insert(pos, TASK)
        r.task.insert(pos, task)
        r.dur.insert(pos, self._service[task])
        r.waits_since_purchase, r.wait_time = 0, 0.0
        self.remaining[task] = False
        self._left -= 1
        key_tool, ov = self._task_tool[task], int(self._overlap[task])
        for k in self._reachers[task]:
            self._count[(k, key_tool)] -= 1
            self._overlap_sum[(k, key_tool)] -= ov
        self.stats.purchases += 1
        return True

    def _all_timelines(self) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Every robot's item rows (``item_rows``: start, end, x, y, radius, duration) side by
        side (6, N), and each robot's offsets into them (R + 1,)."""
        key = tuple(r.version for r in self.robots)
        if self._concat is None or self._concat[0] != key:
            rows = [self._cached(k)[2] for k in range(self.problem.n_robots)]
            ptr = [0]
            for q in rows:
                ptr.append(ptr[-1] + q.shape[1])
            self._concat = (key, np.concatenate(rows, axis=1), np.array(ptr, dtype=np.int64))
        return self._concat[1], self._concat[2]

    def _timeline(self, j: int) -> Timeline:
        kind, task, rows, _ = self._cached(j)
        return Timeline(rows[0].copy(), rows[1].copy(), rows[2].copy(), rows[3].copy(),
                        rows[4].copy(), kind.copy(), task.copy())

    def _cached(self, j: int) -> tuple:
        """(kind, task, rows, version) of robot j's items as arrays, rows ``item_rows``;
        rebuilt when the items changed since."""
        r = self.robots[j]
        if r.cache is None or r.cache[3] != r.version:
            p, c = self.problem, self.problem.cities
            kind = np.array(r.kind, dtype=np.int8)
            task = np.array(r.task, dtype=np.int64)
            rows = item_rows(kind, task, np.array(r.dur, dtype=np.float64), c.x, c.y, c.radius,
                             p.t0)
            r.cache = (kind, task, rows, r.version)
        return r.cache


def _trim(tl: Timeline) -> Timeline:
    """Drop the waits and tool changes after a robot's last task: they are never executed."""
    tasks = np.flatnonzero(tl.kind == TASK)
    n = int(tasks[-1]) + 1 if len(tasks) else 0
    return Timeline(tl.start[:n], tl.end[:n], tl.x[:n], tl.y[:n], tl.radius[:n], tl.kind[:n],
                    tl.task[:n])


def result_of(auction: SpiaAuction) -> SpiaResult:
    """The auction's schedule. DECISION: a robot's trailing waits and tool changes (a jump to a
    layer whose tasks other robots bought meanwhile) are trimmed, so makespans and tool changes
    count only what the robot executes."""
    tls = tuple(_trim(t) for t in auction.timelines())
    return SpiaResult(
        tls,
        np.array([int(np.sum(t.kind == TOOL_CHANGE)) for t in tls], dtype=np.int64),
        np.array([r.jumps for r in auction.robots], dtype=np.int64),
        np.array([t.finish - auction.problem.t0 if len(t) else 0.0 for t in tls]),
        auction.stats,
        not auction.remaining.any(),
    )


def spia(problem: SpiaProblem, heuristic_id: int, max_rounds: int | None = None) -> SpiaResult:
    """Algorithm 2 with heuristic ``heuristic_id`` for every round (ids of
    docs/wing-cell.md#heuristic-ids)."""
    heuristic = Heuristic.from_id(heuristic_id)
    auction = SpiaAuction(problem)
    limit = max_rounds if max_rounds is not None else 200 * (len(problem.cities) + 1)
    while not auction.done and auction.stats.rounds < limit:
        auction.step(heuristic)
    return result_of(auction)
