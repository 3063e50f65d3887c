"""Seed A Algorithm 1 (§IV): the all-regrasps plan, then anytime regrasp minimisation.

:func:`impose_transfers` is the public step (seed plan, transfer constraints, budget in; plan
or failure and work out); :class:`AnytimeRegrasp` is Alg. 1's state, stepped one local search
at a time (by Alg. 1's own priority or by a caller: ChairAnytime-v0); :func:`anytime_regrasp`
is Alg. 1 as a generator over it that yields every improvement as it comes, so a caller stops
it whenever planning costs more than regrasping.

DECISIONS where seed A is silent:

- n starts one above the transfers the current plan already satisfies (a plan may satisfy a
  transfer by chance), so every reported plan has strictly fewer regrasps than the one before.
- Prioritised combinations (§IV-B) are the solved set S of the current plan plus one more
  transfer constraint, in an order drawn from ``rng``. Alg. 1's loops (line 7 over h, line 8
  over combinations) run first over the prioritised combinations (phase 0), then, only if
  none of them succeeds at any h, over the other n-combinations in phases j = 1, 2, ...:
  those that drop j of the current plan's kept constraints (the closest to the seed first);
  the last h of each phase is the one at which no neighbourhood grows any more (the whole
  connected component, Prop. 4.2), so every n-combination is tried at every h before Alg. 1
  gives up.
- The neighbourhood of size h is every variable within h constraint-graph edges of the
  endpoints of the imposed constraints that the seed violates (:func:`local_sources`: the
  newly imposed ones, Fig. 4d; the kept ones it already satisfies are not re-centred on),
  h = 0, 1, ...; min-conflicts gets ``steps_per_variable`` x (neighbourhood size) steps per
  try. Seed A §III-A: for min-conflicts "a local neighborhood is enforced usually by limiting
  the maximum number of steps", so once the graph neighbourhood is the whole component the
  next ``step_doublings`` levels of h double the step limit each (min-conflicts is
  incomplete: the same neighbourhood with more steps is a larger search).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.backtracking import backtracking_search, solve_groups
from assemblyzoo.planners.csp.fallback import fallback_combinations
from assemblyzoo.planners.csp.min_conflicts import min_conflicts, neighbourhood_levels
from assemblyzoo.planners.csp.model import (
    CSP,
    BitIndex,
    SearchStats,
    TransferChoice,
    regrasp_count,
    satisfied_transfers,
)

LOCAL_METHODS = ("min-conflicts", "backtracking")
STEPS_PER_VARIABLE = 25  # min-conflicts steps per neighbourhood variable (module DECISION)
STEP_DOUBLINGS = 4  # min-conflicts levels past the whole component (module DECISION)


class UnsatisfiableError(ValueError):
    """An operation has no collision-free assignment at this discretisation (Prop. 4.1)."""


@dataclass(frozen=True, slots=True)
class ImposeResult:
    """Outcome of :func:`impose_transfers`.

    ``status``: "solved"; "failed" (every neighbourhood tried, the largest being the whole
    component: with backtracking this proves the constraints unsatisfiable); "budget".
    ``h``: the last neighbourhood size tried; ``grew``: whether it was larger than h - 1's.
    """

    status: str
    assignment: NDArray[np.int64] | None
    stats: SearchStats
    h: int
    grew: bool

    @property
    def solved(self) -> bool:
        return self.status == "solved"


def local_sources(csp: CSP, seed: NDArray[np.int64], choices: Sequence[TransferChoice]
                  ) -> list[int]:
    """Sorted endpoints of the transfer constraints in ``choices`` that ``seed`` violates.

    The centre of the local neighbourhood (seed A Fig. 4d: the newly imposed constraints).
    """
    out: set[int] = set()
    for e, k in choices:
        x, y = csp.transfers[e].alternatives[k]
        if csp.labels[x][int(seed[x])] != csp.labels[y][int(seed[y])]:
            out.update((x, y))
    return sorted(out)


def impose_transfers(csp: CSP, seed: NDArray[np.int64], choices: Sequence[TransferChoice], *,
                     rng: np.random.Generator, budget: int, method: str = "min-conflicts",
                     h_levels: Sequence[int] | None = None,
                     steps_per_variable: int = STEPS_PER_VARIABLE,
                     step_doublings: int = STEP_DOUBLINGS,
                     index: BitIndex | None = None,
                     stop: Callable[[], bool] | None = None) -> ImposeResult:
    """Seed A Alg. 1 line 9, SOLVECSPLOCAL(T, h, seed), over enlarging h.

    Imposes the transfer constraints ``choices`` on the collision CSP and repairs ``seed``
    (a complete plan) locally: min-conflicts (seed A's choice) or backtracking (complete,
    Prop. 4.2) over the neighbourhood of size h, the rest frozen at ``seed``. ``h_levels``
    default 0, 1, ... until the neighbourhood stops growing (:func:`level_count`).
    ``budget`` caps work (assignments + min-conflicts steps) over all levels; ``stop()`` (a
    wall-clock cap) ends a backtracking search within ``STOP_EVERY`` assignments: "stopped".
    """
    if method not in LOCAL_METHODS:
        raise ValueError(f"method must be one of {LOCAL_METHODS}, got {method!r}")
    base = index if index is not None else BitIndex(csp)
    idx = base.with_transfers(choices)
    stats = SearchStats()
    seed = np.asarray(seed, dtype=np.int64)
    graph = neighbourhood_levels(idx, local_sources(csp, seed, choices))
    top = len(graph) - 1 + (step_doublings if method == "min-conflicts" else 0)
    levels = range(top + 1) if h_levels is None else h_levels
    h, grew = -1, False
    for h in levels:
        grew = h <= top
        if not grew:
            break
        nb = graph[min(h, len(graph) - 1)]
        left = budget - stats.work
        if left <= 0:
            return ImposeResult("budget", None, stats, h, grew)
        if method == "min-conflicts":
            steps = steps_per_variable * len(nb) << max(0, h - len(graph) + 1)
            res = min_conflicts(idx, seed, rng=rng, max_steps=min(left, steps), variables=nb)
        else:
            nb_set = set(nb)
            fixed = {v: int(seed[v]) for v in range(csp.n_vars) if v not in nb_set}
            res = backtracking_search(csp, variables=nb, fixed=fixed, rng=rng, budget=left,
                                      index=idx, stop=stop)
            if res.status == "stopped":
                return ImposeResult("stopped", None, stats, h, grew)
        stats.add(res.stats)
        if res.solved:
            assert res.assignment is not None
            plan = res.assignment.copy()
            free = plan < 0  # backtracking leaves unconnected variables unassigned
            plan[free] = seed[free]
            return ImposeResult("solved", plan, stats, h, grew)
        if res.status == "budget" and stats.work >= budget:
            return ImposeResult("budget", None, stats, h, grew)
    return ImposeResult("failed", None, stats, h, grew)


def level_count(csp: CSP, seed: NDArray[np.int64], choices: Sequence[TransferChoice], *,
                method: str = "min-conflicts", step_doublings: int = STEP_DOUBLINGS,
                index: BitIndex | None = None) -> int:
    """How many h = 0, 1, ... :func:`impose_transfers` tries for ``choices`` from ``seed``."""
    idx = (index if index is not None else BitIndex(csp)).with_transfers(choices)
    graph = neighbourhood_levels(idx, local_sources(csp, seed, choices))
    return len(graph) + (step_doublings if method == "min-conflicts" else 0)


@dataclass(frozen=True, slots=True)
class AnytimeReport:
    """One plan of Alg. 1: n = 0 is the all-regrasps plan; ``stats`` are cumulative."""

    assignment: NDArray[np.int64]
    regrasps: int
    kept: tuple[TransferChoice, ...]  # the satisfied transfers (first alternative each)
    imposed: tuple[TransferChoice, ...]  # the combination T that produced this plan
    n: int
    h: int
    stats: SearchStats


class AnytimeRegrasp:
    """The state of one run of seed A Alg. 1 (§IV); :func:`anytime_regrasp` steps it.

    The constructor runs lines 1-3 (the all-regrasps plan, :func:`solve_groups`; ``plan`` is
    None and ``end`` "no plan" when ``budget`` is too small for it) and opens the first epoch.
    An epoch is lines 4-6 for the current plan: ``kept`` (its satisfied transfers, S),
    ``prioritised`` (the transfer constraints t on the other transfers in the order drawn from
    ``rng``, §IV-B: the combinations S + t), ``order`` (the transfer order, drawn next, that
    :func:`fallback_combinations` ranks by), ``tries[t]`` (the next h of S + t) and
    ``levels[t]`` (:func:`level_count`: h grows while tries < levels). Lines 7-9:
    :meth:`impose` runs one local search of S + t at h = tries[t]; :meth:`next_choice` is
    Alg. 1's own t (lowest h, then prioritised order: line 7 over h outside line 8 over the
    combinations); :meth:`fallback` runs the phases j >= 1 (module DECISION) once no t is
    left. A success (lines 10-11) replaces ``plan`` and opens a new epoch.

    ``end``: "" (running), "no plan", "all kept" / "max transfers" (line 4: n past
    MaxTransferConstraints), "budget" (``total.work`` reached ``budget``), "exhausted" (no
    prioritised t left: only :meth:`fallback` can still improve), "failed" (the fallback found
    nothing either: Alg. 1 ends), "stop" (``fallback``'s ``stop()`` turned true).
    """

    def __init__(self, csp: CSP, rng: np.random.Generator, *, budget: int = 10**7,
                 method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                 step_doublings: int = STEP_DOUBLINGS, max_transfers: int | None = None,
                 stop: Callable[[], bool] | None = None) -> None:
        self.csp, self.rng, self.budget, self.method = csp, rng, budget, method
        self.stop = stop  # a wall-clock cap, asked inside backtracking searches too
        self.steps_per_variable, self.step_doublings = steps_per_variable, step_doublings
        self.limit = len(csp.transfers) if max_transfers is None else min(
            max_transfers, len(csp.transfers))
        self.index = BitIndex(csp)
        self.total = SearchStats()
        self.imposed: tuple[TransferChoice, ...] = ()  # the combination that gave ``plan``
        self.h = 0  # the h at which it did
        self.improvements = 0
        self.kept: tuple[TransferChoice, ...] = ()
        self.prioritised: tuple[TransferChoice, ...] = ()
        self.order: list[int] = []
        self.tries: dict[TransferChoice, int] = {}
        self.levels: dict[TransferChoice, int] = {}
        self.end = ""
        first = solve_groups(csp, rng=rng, budget=budget, index=self.index,  # lines 1-3
                             stop=stop)
        self.total.add(first.stats)
        self.plan: NDArray[np.int64] | None = first.assignment if first.solved else None
        if self.plan is None:
            if first.status == "unsat":
                raise UnsatisfiableError("an operation has no collision-free assignment: the "
                                         "problem is infeasible at this sampling resolution")
            self.end = "no plan"
            return
        self._new_epoch()

    def report(self) -> AnytimeReport:
        """The current plan as Alg. 1 reports it (``stats`` cumulative, copied)."""
        if self.plan is None:
            raise RuntimeError("no plan: the budget was too small for the all-regrasps plan")
        plan = self.plan
        return AnytimeReport(plan.copy(), regrasp_count(self.csp, plan),
                             satisfied_transfers(self.csp, plan), self.imposed,
                             len(self.imposed), self.h, self.total.copy())

    def combo(self, choice: TransferChoice) -> tuple[TransferChoice, ...]:
        """The prioritised combination S + t of ``choice`` (sorted)."""
        return tuple(sorted((*self.kept, choice)))

    def available(self) -> list[TransferChoice]:
        """Prioritised choices whose neighbourhood still grows at their next h, in order."""
        if self.end:
            return []
        return [c for c in self.prioritised if self.tries[c] < self._level(c)]

    def _level(self, choice: TransferChoice) -> int:
        """``levels[choice]``, computed when first needed (Alg. 1 itself needs few of them)."""
        if choice not in self.levels:
            assert self.plan is not None
            self.levels[choice] = level_count(self.csp, self.plan, self.combo(choice),
                                              method=self.method,
                                              step_doublings=self.step_doublings,
                                              index=self.index)
        return self.levels[choice]

    def next_choice(self) -> TransferChoice | None:
        """Alg. 1's own choice (lines 7-8): lowest tries, then prioritised order; None if none.

        Alg. 1's "for h: for combination" with the combinations that no longer grow at h
        skipped (:func:`impose_transfers` returns at once for them, no work, no draws).
        """
        if self.end:
            return None
        for h in sorted(set(self.tries.values())):
            for c in self.prioritised:
                if self.tries[c] == h and self._level(c) > h:
                    return c
        return None

    def impose(self, choice: TransferChoice) -> ImposeResult:
        """Line 9 for S + ``choice`` at h = tries[choice] (one local search, one h)."""
        if self.end or choice not in self.tries or self.tries[choice] >= self._level(choice):
            raise ValueError(f"{choice} is not available: kept already, not a transfer "
                             f"constraint, or no larger neighbourhood to try (end {self.end!r})")
        h = self.tries[choice]
        self.tries[choice] = h + 1  # before the search: a success opens a new epoch
        res = self._search(self.combo(choice), h)
        if not res.solved:
            self._check_end()
        return res

    def fallback(self, stop: Callable[[], bool] | None = None) -> ImposeResult | None:
        """Phases j = 1, ..., |S| of the current epoch (module DECISION), planner-only.

        Every (|S| + 1)-combination that drops j kept constraints
        (:func:`fallback_combinations`), level by level h until none grows. ``stop()`` is
        checked before every local search. Returns the success (a new epoch), or None with
        ``end`` "budget", "stop" or "failed".
        """
        if self.end != "exhausted":
            raise RuntimeError(f"fallback runs once the prioritised phase is exhausted "
                               f"(end {self.end!r})")
        for j in range(1, len(self.kept) + 1):
            h = 0
            while True:
                any_grew = False
                for combo in fallback_combinations(self.csp, self.kept, self.order, j):
                    if self.budget - self.total.work <= 0:
                        self.end = "budget"
                        return None
                    if stop is not None and stop():
                        self.end = "stop"
                        return None
                    res = self._search(combo, h)
                    any_grew = any_grew or res.grew
                    if res.solved:
                        return res
                if not any_grew:
                    break
                h += 1
        self.end = "failed"
        return None

    def _search(self, combo: tuple[TransferChoice, ...], h: int) -> ImposeResult:
        """Line 9 at one h; on success lines 10-11: the new plan and a new epoch."""
        assert self.plan is not None  # an epoch is open
        res = impose_transfers(self.csp, self.plan, combo, rng=self.rng,
                               budget=self.budget - self.total.work, method=self.method,
                               h_levels=(h,), steps_per_variable=self.steps_per_variable,
                               step_doublings=self.step_doublings, index=self.index,
                               stop=self.stop)
        self.total.add(res.stats)
        if res.status == "stopped":
            self.end = "stop"
        if res.solved:
            self.plan, self.imposed, self.h = res.assignment, combo, res.h
            self.improvements += 1
            self._new_epoch()
        return res

    def _new_epoch(self) -> None:
        """Lines 4-6 for the current plan: S, n = |S| + 1, the two orders drawn from rng."""
        csp, plan = self.csp, self.plan
        assert plan is not None
        self.kept = satisfied_transfers(csp, plan)
        if len(self.kept) + 1 > self.limit:
            self.end = "all kept" if self.limit == len(csp.transfers) else "max transfers"
            self.prioritised, self.tries, self.levels = (), {}, {}
            return
        kept_transfers = {e for e, _ in self.kept}
        extra = [c for c in csp.choices() if c[0] not in kept_transfers]
        self.prioritised = tuple(extra[i] for i in self.rng.permutation(len(extra)))
        self.order = [int(e) for e in self.rng.permutation(len(csp.transfers))]
        self.tries = dict.fromkeys(self.prioritised, 0)
        self.levels = {}  # filled by _level when needed
        self._check_end()

    def _check_end(self) -> None:
        self.end = ""
        if self.total.work >= self.budget:
            self.end = "budget"
        elif self.next_choice() is None:
            self.end = "exhausted"


def anytime_regrasp(csp: CSP, rng: np.random.Generator, *, budget: int = 10**7,
                    method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                    step_doublings: int = STEP_DOUBLINGS,
                    max_transfers: int | None = None,
                    stop: Callable[[], bool] | None = None) -> Iterator[AnytimeReport]:
    """Seed A Algorithm 1 as an anytime generator of ever better plans.

    Yields the all-regrasps plan (lines 1-3), then each plan with fewer regrasps as found
    (lines 4-11: :class:`AnytimeRegrasp` stepped at its own :meth:`~AnytimeRegrasp.next_choice`,
    then its :meth:`~AnytimeRegrasp.fallback`). Stops when no combination succeeds at any h,
    at ``max_transfers`` (MaxTransferConstraints), or when ``budget`` work units (cumulative
    ``stats.work``) are spent, or when ``stop()`` turns true (checked before every local
    search; a wall-clock cap for CLI experiments). Raises :class:`UnsatisfiableError` when an
    operation alone has no solution.
    """
    state = AnytimeRegrasp(csp, rng, budget=budget, method=method,
                           steps_per_variable=steps_per_variable,
                           step_doublings=step_doublings, max_transfers=max_transfers,
                           stop=stop)
    if state.plan is None:
        return
    yield state.report()
    while True:
        if state.end == "exhausted":
            if state.fallback(stop) is None:
                return
        elif state.end:
            return
        elif stop is not None and stop():
            return
        elif not state.impose(state.next_choice()).solved:  # type: ignore[arg-type]
            continue  # (``end`` is "" only while next_choice() has a choice)
        yield state.report()
