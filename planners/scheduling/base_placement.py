"""Robot base placement: ability from base positions and the stationary placement search
(seed B §4.4, §4.4.1, §4.5.1).

Seed B §4.4 modifies Alg. 1 "to accept robot base locations as an input from which the ability
matrix A is constructed": ``hole_ability`` builds the per-hole reach mask from base positions
(planar reach disc, docs/wing-cell.md#robots, or any reach map given as a callable, e.g. the MuJoCo
/ IK reach map of envs/wing/kinematics.py), ``city_ability`` lifts it to cities (a robot can take a
city when it reaches every hole of it) and ``market_from_bases`` builds the market.

§4.4.1 searches every combination of candidate placements along x (11 per robot, 11^4
combinations) and keeps the one of highest efficiency. ``exhaustive_placement_search`` is the
plain search; ``placement_search`` returns the same optimum (value and combination, ties
included) with two devices that do not change it:

* reuse: the evaluated schedule depends on the bases only through the city ability matrix, and
  a robot's ability row only through its own base, so candidates with the same row are merged
  and each distinct ability matrix is evaluated once (its representative is the combination
  that the tie rule prefers);
* read-traced memo (``AbilityMemo``): a deterministic evaluation that reads the matrix only
  entry by entry (Alg. 1 and the initial leftover schedule read a_kj one buyer at a time)
  depends only on the entries it read, so each run's reads and result are stored as a path of
  a decision tree; a later matrix that agrees on every entry along a stored path gets that
  result without running the market again;
* pruning: distinct matrices are visited best bound first, and the search stops when the
  upper bound of the next one is below the best value found (a combination that could still
  tie or beat it is never skipped).

Tie rule (DECISION, the thesis is silent): among equal values, the combination of least total
displacement from nominal, then the lexicographically smallest candidate indices.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.market import Market

#: seed B §4.5.1: 1.5 in increments at 15 % scale = 10 in = 10/12 ft full scale.
PLACEMENT_STEP = 10.0 / 12.0  # ft
PLACEMENT_INCREMENTS = 5  # each way: 11 candidates per robot

#: reach(robot index, base (x, y) ft, hole x, hole y) -> (n,) bool; the disc is the default.
ReachFn = Callable[[int, tuple[float, float], NDArray[np.float64], NDArray[np.float64]],
                   NDArray[np.bool_]]

PRUNE_TOL = 1e-9  # bound slack for float rounding: prune only when bound < best - tol


def candidate_offsets(increments: int = PLACEMENT_INCREMENTS, step: float = PLACEMENT_STEP
                      ) -> NDArray[np.float64]:
    """(2 increments + 1,) x offsets (ft) from the nominal base, ascending; 0 in the middle."""
    return step * np.arange(-increments, increments + 1, dtype=np.float64)


def hole_ability(bases: NDArray[np.float64], reach: NDArray[np.float64],
                 hole_x: NDArray[np.float64], hole_y: NDArray[np.float64],
                 reach_fn: ReachFn | None = None) -> NDArray[np.bool_]:
    """(R, n): robot k reaches hole j from base ``bases[k]`` (ft); disc of radius reach[k]."""
    bases = np.asarray(bases, dtype=np.float64).reshape(-1, 2)
    if reach_fn is not None:
        return np.stack([np.asarray(reach_fn(k, (float(b[0]), float(b[1])), hole_x, hole_y),
                                    dtype=bool) for k, b in enumerate(bases)])
    d = np.hypot(hole_x[None, :] - bases[:, :1], hole_y[None, :] - bases[:, 1:])
    return d <= np.asarray(reach, dtype=np.float64)[:, None]


def city_ability(holes_ability: NDArray[np.bool_], city_holes: tuple[NDArray[np.int64], ...]
                 ) -> NDArray[np.bool_]:
    """(R, n_c): a_kj = 1 where robot k reaches every hole of city j (seed B §3.3.2)."""
    out = np.ones((holes_ability.shape[0], len(city_holes)), dtype=bool)
    for j, h in enumerate(city_holes):
        out[:, j] = holes_ability[:, h].all(axis=1)
    return out


def market_from_bases(cities: CitySet, city_holes: tuple[NDArray[np.int64], ...],
                      hole_x: NDArray[np.float64], hole_y: NDArray[np.float64],
                      bases: NDArray[np.float64], reach: NDArray[np.float64],
                      t0: NDArray[np.float64], beta: float, threshold: float,
                      reach_fn: ReachFn | None = None) -> Market:
    """Seed B §4.4: the Alg. 1 market of ``cities`` with A built from the robot bases;
    ``city_holes[j]`` indexes city j's holes in ``hole_x`` / ``hole_y`` (ft)."""
    ability = city_ability(hole_ability(bases, reach, hole_x, hole_y, reach_fn), city_holes)
    return Market(cities, ability, np.asarray(t0, dtype=np.float64), beta, threshold)


def makespan_lower_bound(ability: NDArray[np.bool_], service_time: NDArray[np.float64]
                         ) -> float:
    """Lower bound (s) on the longest robot schedule for cities that stay whole.

    max(max_j t_j, max over robot subsets S of W_S / |S|), W_S the work of the cities that only
    robots of S can take; ``inf`` when some city no robot can take.
    """
    n_rob, n_c = ability.shape
    if n_c == 0:
        return 0.0
    if not ability.any(axis=0).all():
        return float("inf")
    weights = 1 << np.arange(n_rob)
    able_set = (ability.astype(np.int64) * weights[:, None]).sum(axis=0)  # (n_c,) bitmask
    best = float(service_time.max())
    for s in range(1, 1 << n_rob):
        inside = (able_set & ~s) == 0
        if inside.any():
            best = max(best, float(service_time[inside].sum()) / bin(s).count("1"))
    return best


class UntracedAccess(Exception):
    """The evaluation read the ability matrix other than entry by entry."""


class AbilityReader:
    """Read-only (R, n_c) ability that records every scalar ``[k, c]`` read in order."""

    __slots__ = ("_a", "reads", "shape")

    def __init__(self, ability: NDArray[np.bool_]) -> None:
        self._a = ability
        self.shape = ability.shape
        self.reads: list[tuple[int, int, bool]] = []

    def __getitem__(self, key: tuple[int, int]) -> bool:
        if not (isinstance(key, tuple) and len(key) == 2
                and all(isinstance(i, int | np.integer) for i in key)):
            raise UntracedAccess(f"ability read with {key!r}; only [k, c] reads are traced")
        k, c = int(key[0]), int(key[1])
        v = bool(self._a[k, c])
        self.reads.append((k, c, v))
        return v


class AbilityMemo:
    """Decision tree of (entry read -> value) paths of a deterministic function of A.

    ``fn(reader)`` must depend on the ability only through the entries it reads via
    ``reader``; then ``__call__`` returns exactly what a fresh run would (module docstring).
    A function that reads A otherwise (slices, fancy indexing) is detected and simply re-run.
    """

    def __init__(self, fn: Callable[[AbilityReader], Any]) -> None:
        self._fn = fn
        self._root: dict | None = None  # node: {"read": (k, c), True: node, False: node}
        self.runs = 0
        self.hits = 0
        self.traced = True

    def __call__(self, ability: NDArray[np.bool_]) -> Any:
        if not self.traced:
            self.runs += 1
            return self._fn(ability)  # type: ignore[arg-type]
        node = self._root
        while node is not None:
            if "value" in node:
                self.hits += 1
                return node["value"]
            k, c = node["read"]
            node = node.get(bool(ability[k, c]))
        reader = AbilityReader(ability)
        self.runs += 1
        try:
            value = self._fn(reader)
        except UntracedAccess:
            self.traced = False
            return self._fn(ability)  # type: ignore[arg-type]
        if self._root is None:
            self._root = {}
        node = self._root
        for k, c, v in reader.reads:
            node.setdefault("read", (k, c))
            node = node.setdefault(v, {})
        node["value"] = value
        return value


@dataclass(slots=True)
class PlacementStats:
    """Work of one placement search (docs/architecture.md#work-counts-and-budgets)."""

    combinations: int = 0  # combinations of candidates in the search space
    distinct: int = 0  # distinct ability matrices among them
    infeasible: int = 0  # distinct matrices with a city no robot reaches
    evaluations: int = 0  # distinct matrices evaluated (memo walk or market run)
    market_runs: int = 0  # evaluations that ran the market (memo misses)
    pruned: int = 0  # distinct feasible matrices skipped by the bound
    initial_runs: int = 0  # initial leftover schedules built (the rest came from a memo)


@dataclass(frozen=True, slots=True)
class PlacementResult:
    """Best combination: candidate index per robot, its value and the search's work."""

    combination: tuple[int, ...]
    value: float
    stats: PlacementStats


def _tie_key(combo: tuple[int, ...], centre: int) -> tuple[int, tuple[int, ...]]:
    return sum(abs(c - centre) for c in combo), combo


def _ability_of(rows: NDArray[np.bool_], combo: tuple[int, ...]) -> NDArray[np.bool_]:
    return np.stack([rows[k, c] for k, c in enumerate(combo)])


def exhaustive_placement_search(rows: NDArray[np.bool_],
                                evaluate: Callable[[NDArray[np.bool_]], float]
                                ) -> PlacementResult:
    """Seed B §4.4.1, plain: evaluate every combination of ``rows`` (R, n_cand, n_c) ability
    rows; infeasible combinations (a city nobody reaches) are skipped."""
    n_rob, n_cand, _ = rows.shape
    centre = n_cand // 2
    stats = PlacementStats()
    best: tuple[float, tuple[int, tuple[int, ...]], tuple[int, ...]] | None = None
    for combo in itertools.product(range(n_cand), repeat=n_rob):
        stats.combinations += 1
        ability = _ability_of(rows, combo)
        if not ability.any(axis=0).all():
            stats.infeasible += 1
            continue
        stats.evaluations += 1
        value = float(evaluate(ability))
        key = _tie_key(combo, centre)
        if best is None or value > best[0] or (value == best[0] and key < best[1]):
            best = (value, key, combo)
    if best is None:
        raise ValueError("no combination of candidate placements reaches every city")
    stats.distinct = stats.evaluations + stats.infeasible
    stats.market_runs = stats.evaluations
    return PlacementResult(best[2], best[0], stats)


def placement_search(rows: NDArray[np.bool_], evaluate: Callable[[NDArray[np.bool_]], float],
                     upper_bound: Callable[[NDArray[np.bool_]], float] | None = None,
                     traced: bool = True) -> PlacementResult:
    """Seed B §4.4.1 with reuse and pruning (module docstring): the same result as
    ``exhaustive_placement_search`` when ``upper_bound(A) >= evaluate(A)`` for every A and,
    with ``traced``, ``evaluate`` depends only on the entries it reads (``AbilityMemo``)."""
    memo = AbilityMemo(lambda a: float(evaluate(a))) if traced else None  # type: ignore[arg-type]
    n_rob, n_cand, _ = rows.shape
    centre = n_cand // 2
    stats = PlacementStats(combinations=n_cand ** n_rob)
    # per robot: distinct rows, each with its preferred candidate (least |c - centre|, lowest)
    groups: list[list[int]] = []
    for k in range(n_rob):
        reps: dict[bytes, int] = {}
        for c in sorted(range(n_cand), key=lambda c: (abs(c - centre), c)):
            reps.setdefault(rows[k, c].tobytes(), c)
        groups.append(sorted(reps.values()))
    entries = []
    for combo in itertools.product(*groups):
        stats.distinct += 1
        ability = _ability_of(rows, combo)
        if not ability.any(axis=0).all():
            stats.infeasible += 1
            continue
        bound = float("inf") if upper_bound is None else float(upper_bound(ability))
        entries.append((-bound, _tie_key(combo, centre), combo, ability))
    if not entries:
        raise ValueError("no combination of candidate placements reaches every city")
    entries.sort(key=lambda e: (e[0], e[1]))
    best: tuple[float, tuple[int, tuple[int, ...]], tuple[int, ...]] | None = None
    for rank, (neg_bound, key, combo, ability) in enumerate(entries):
        if best is not None and -neg_bound < best[0] - PRUNE_TOL:
            stats.pruned = len(entries) - rank
            break
        stats.evaluations += 1
        value = memo(ability) if memo is not None else float(evaluate(ability))
        if best is None or value > best[0] or (value == best[0] and key < best[1]):
            best = (value, key, combo)
    assert best is not None
    stats.market_runs = memo.runs if memo is not None else stats.evaluations
    return PlacementResult(best[2], best[0], stats)
