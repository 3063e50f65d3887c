"""Seed A Algorithm 1 (§IV): the all-regrasps plan, then anytime regrasp minimisation.

:func:`impose_transfers` is the public step (seed plan, transfer constraints, budget in; plan
or failure and work out); :func:`anytime_regrasp` is Alg. 1 as a generator that yields every
improvement as it comes, so a caller stops it whenever planning costs more than regrasping.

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

import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.backtracking import backtracking_search, solve_groups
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
                     index: BitIndex | None = None) -> ImposeResult:
    """Seed A Alg. 1 line 9, SOLVECSPLOCAL(T, h, seed), over enlarging h.

    Imposes the transfer constraints ``choices`` on the collision CSP and repairs ``seed``
    (a complete plan) locally: min-conflicts (seed A's choice) or backtracking (complete,
    Prop. 4.2) over the neighbourhood of size h, the rest frozen at ``seed``. ``h_levels``
    default 0, 1, ... until the neighbourhood stops growing (:func:`level_count`).
    ``budget`` caps work (assignments + min-conflicts steps) over all levels.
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
                                      index=idx)
        stats.add(res.stats)
        if res.solved:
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


def fallback_combinations(csp: CSP, kept: Sequence[TransferChoice], order: Sequence[int],
                          j: int) -> Iterator[tuple[TransferChoice, ...]]:
    """The (|kept| + 1)-combinations on distinct transfers that drop exactly j kept ones, lazily.

    j = 0 are the prioritised combinations (kept + one); j = 1, ..., |kept| partition every
    other (|kept| + 1)-combination by how many constraints it shares with ``kept`` (module
    DECISION). A dropped transfer can come back only through another alternative, so at most
    (transfers not kept - 1) single-alternative constraints are dropped.
    """
    rank = {e: i for i, e in enumerate(order)}
    ranked = sorted(kept, key=lambda c: rank[c[0]])
    single = [c for c in ranked if len(csp.transfers[c[0]].alternatives) == 1]
    multi = [c for c in ranked if len(csp.transfers[c[0]].alternatives) > 1]
    spare = len(csp.transfers) - len(ranked) - 1
    for j_multi in range(min(j, len(multi)) + 1):
        if j - j_multi > spare:
            continue
        for drop_single in itertools.combinations(single, j - j_multi):
            for drop_multi in itertools.combinations(multi, j_multi):
                drop = set(drop_single) | set(drop_multi)
                stay = [c for c in ranked if c not in drop]
                used = {e for e, _ in stay} | {e for e, _ in drop_single}
                others = [e for e in order if e not in used]
                for subset in itertools.combinations(others, j + 1):
                    alts = [range(len(csp.transfers[e].alternatives)) for e in subset]
                    for ks in itertools.product(*alts):
                        add = list(zip(subset, ks, strict=True))
                        if not drop.intersection(add):
                            yield tuple(sorted((*stay, *add)))


def anytime_regrasp(csp: CSP, rng: np.random.Generator, *, budget: int = 10**7,
                    method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                    step_doublings: int = STEP_DOUBLINGS,
                    max_transfers: int | None = None,
                    stop: Callable[[], bool] | None = None) -> Iterator[AnytimeReport]:
    """Seed A Algorithm 1 as an anytime generator of ever better plans.

    Yields the all-regrasps plan (lines 1-3), then each plan with fewer regrasps as found
    (lines 4-11, :func:`impose_transfers` with one h per call). Stops when no combination
    succeeds at any h, at ``max_transfers`` (MaxTransferConstraints), or when ``budget`` work
    units (cumulative ``stats.work``) are spent, or when ``stop()`` turns true (checked
    before every local search; a wall-clock cap for CLI experiments). Raises
    :class:`UnsatisfiableError` when an operation alone has no solution.
    """
    index = BitIndex(csp)
    total = SearchStats()
    first = solve_groups(csp, rng=rng, budget=budget, index=index)
    total.add(first.stats)
    if not first.solved:
        if first.status == "unsat":
            raise UnsatisfiableError("an operation has no collision-free assignment: the "
                                     "problem is infeasible at this sampling resolution")
        return
    best = first.assignment
    yield AnytimeReport(best.copy(), regrasp_count(csp, best), satisfied_transfers(csp, best),
                        (), 0, 0, total.copy())
    limit = len(csp.transfers) if max_transfers is None else min(max_transfers,
                                                                  len(csp.transfers))
    while True:
        kept = satisfied_transfers(csp, best)
        n = len(kept) + 1
        if n > limit:
            return
        kept_transfers = {e for e, _ in kept}
        extra = [c for c in csp.choices() if c[0] not in kept_transfers]
        extra = [extra[i] for i in rng.permutation(len(extra))]
        prioritised = [tuple(sorted((*kept, c))) for c in extra]
        order = [int(e) for e in rng.permutation(len(csp.transfers))]
        found = None
        for j in range(len(kept) + 1):  # phase j: combinations that drop j kept constraints
            h = 0
            while found is None:
                any_grew = False
                combos = (iter(prioritised) if j == 0
                          else fallback_combinations(csp, kept, order, j))
                for combo in combos:
                    left = budget - total.work
                    if left <= 0 or (stop is not None and stop()):
                        return
                    res = impose_transfers(csp, best, combo, rng=rng, budget=left,
                                           method=method, h_levels=(h,),
                                           steps_per_variable=steps_per_variable,
                                           step_doublings=step_doublings, index=index)
                    total.add(res.stats)
                    any_grew = any_grew or res.grew
                    if res.solved:
                        found = (res, combo)
                        break
                if found is None and not any_grew:
                    break
                h += 1
            if found is not None:
                break
        if found is None:
            return
        res, combo = found
        best = res.assignment
        yield AnytimeReport(best.copy(), regrasp_count(csp, best),
                            satisfied_transfers(csp, best), combo, n, res.h, total.copy())
