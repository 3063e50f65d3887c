"""Min-conflicts local search and local neighbourhoods (seed A §III-A, §IV-B; Minton et al.).

Seed A seeds the local search with the current best plan and restricts it to a neighbourhood
of the constraint graph around the newly imposed transfer constraints, enlarged when it fails
(Alg. 1 line 7, Figs. 4d-e). Here the neighbourhood of size ``h`` is every variable within
``h`` edges of the constraint endpoints; variables outside it keep their seed values.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.model import BitIndex, SearchResult, SearchStats


def neighbourhood(index: BitIndex, sources: Sequence[int], h: int) -> tuple[int, ...]:
    """Sorted variables within ``h`` constraint-graph edges of ``sources`` (h = 0: sources)."""
    seen = set(int(s) for s in sources)
    frontier = sorted(seen)
    for _ in range(h):
        nxt = []
        for v in frontier:
            for u in index.neighbours[v]:
                if u not in seen:
                    seen.add(u)
                    nxt.append(u)
        if not nxt:
            break
        frontier = sorted(nxt)
    return tuple(sorted(seen))


def _bool_bits(x: int, d: int) -> NDArray[np.bool_]:
    raw = np.frombuffer(x.to_bytes((d + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, bitorder="little", count=d).astype(bool)


def _conflicted(index: BitIndex, assign: NDArray[np.int64], v: int) -> bool:
    a = int(assign[v])
    if not (index.unary[v] >> a) & 1:
        return True
    return any(not (index.rows[(u, v)][int(assign[u])] >> a) & 1 for u in index.neighbours[v])


def _chains(index: BitIndex, free: set[int]) -> dict[int, tuple[int, ...]]:
    """Free variables joined by imposed transfer constraints, as sorted chains (size >= 2)."""
    parent = {v: v for v in free}

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for x, y in index.links:
        if x in free and y in free:
            parent[root(x)] = root(y)
    groups: dict[int, list[int]] = {}
    for v in sorted(free):
        groups.setdefault(root(v), []).append(v)
    return {v: tuple(g) for g in groups.values() if len(g) > 1 for v in g}


_FORBIDDEN = np.iinfo(np.int64).max // 4


def _value_conflicts(index: BitIndex, assign: NDArray[np.int64], v: int, skip: set[int] | tuple,
                     stats: SearchStats) -> NDArray[np.int64]:
    """Per value of ``v``: constraints violated with its neighbours outside ``skip``."""
    d = index.csp.domain_sizes[v]
    count = np.zeros(d, dtype=np.int64)
    for u in index.neighbours[v]:
        if u in skip:
            continue
        stats.checks += 1
        count += ~_bool_bits(index.rows[(u, v)][int(assign[u])], d)
    count[~_bool_bits(index.unary[v], d)] = _FORBIDDEN
    return count


def _pick(rng: np.random.Generator, count: NDArray[np.int64]) -> int:
    best = np.flatnonzero(count == count.min())
    return int(best[int(rng.integers(len(best)))])


def _chain_move(index: BitIndex, assign: NDArray[np.int64], chain: tuple[int, ...],
                rng: np.random.Generator, stats: SearchStats) -> bool:
    """Give a whole chain one grasp label at once (the compound move of the module DECISION).

    The label minimises the summed conflicts with the variables outside the chain, each member
    taking its best value with that label; members are then assigned in order, counting the
    members already placed. False when no label is allowed for every member.
    """
    members = set(chain)
    base = {u: _value_conflicts(index, assign, u, members, stats) for u in chain}
    cost: dict[int, int] = {}
    for u in chain:
        lab = index.csp.labels[u]
        ok = base[u] < _FORBIDDEN
        per_label: dict[int, int] = {}
        for g, c in zip(lab[ok].tolist(), base[u][ok].tolist(), strict=True):
            if c < per_label.get(g, _FORBIDDEN):
                per_label[g] = c
        cost = per_label if u == chain[0] else {g: cost[g] + c for g, c in per_label.items()
                                                 if g in cost}
    if not cost:
        return False
    low = min(cost.values())
    ties = sorted(g for g, c in cost.items() if c == low)
    g = ties[int(rng.integers(len(ties)))]
    placed: list[int] = []
    for u in chain:
        d = index.csp.domain_sizes[u]
        count = base[u].copy()
        for w in placed:
            if (w, u) in index.rows:
                stats.checks += 1
                count += ~_bool_bits(index.rows[(w, u)][int(assign[w])], d)
        count[index.csp.labels[u] != g] = _FORBIDDEN
        assign[u] = _pick(rng, count)
        placed.append(u)
    return True


def min_conflicts(index: BitIndex, initial: NDArray[np.int64], *, rng: np.random.Generator,
                  max_steps: int, variables: Sequence[int] | None = None) -> SearchResult:
    """Repair ``initial`` by min-conflicts within ``variables`` (others are frozen).

    Each step picks a conflicted free variable uniformly and gives it a value with the fewest
    conflicting constraints (ties broken uniformly; the unary mask is hard); a variable on a
    chain of imposed transfer constraints moves with its chain (:func:`_chain_move`, one step
    per member). Status "solved" when no constraint is violated, "unsat" when a violation
    lies between frozen variables only (no repair inside the neighbourhood can fix it),
    "budget" after ``max_steps`` steps.
    """
    csp = index.csp
    assign = np.asarray(initial, dtype=np.int64).copy()
    if assign.shape != (csp.n_vars,) or np.any(assign < 0):
        raise ValueError("min_conflicts needs a complete initial assignment (a seed plan)")
    stats = SearchStats(calls=1)
    free = sorted(set(range(csp.n_vars) if variables is None else (int(v) for v in variables)))
    free_set = set(free)
    for v in range(csp.n_vars):
        if v in free_set:
            continue
        stats.checks += 1 + len(index.neighbours[v])
        a = int(assign[v])
        if not (index.unary[v] >> a) & 1 or any(
                u not in free_set and not (index.rows[(u, v)][int(assign[u])] >> a) & 1
                for u in index.neighbours[v]):
            return SearchResult("unsat", None, stats)
    chains = _chains(index, free_set)
    # Only free variables and their neighbours can change conflict state.
    watch = sorted(free_set.union(*(index.neighbours[v] for v in free)))
    while True:
        stats.checks += len(watch)
        conflicted = [v for v in watch if _conflicted(index, assign, v)]
        if not conflicted:
            return SearchResult("solved", assign, stats)
        movable = [v for v in conflicted if v in free_set]
        if not movable:  # a frozen variable conflicts only with frozen ones: cannot repair
            movable = sorted({u for v in conflicted for u in index.neighbours[v]
                              if u in free_set})
            if not movable:
                return SearchResult("unsat", None, stats)
        if stats.steps >= max_steps:
            return SearchResult("budget", None, stats)
        v = movable[int(rng.integers(len(movable)))]
        if v in chains and stats.steps + len(chains[v]) > max_steps:
            return SearchResult("budget", None, stats)
        if v in chains and _chain_move(index, assign, chains[v], rng, stats):
            stats.steps += len(chains[v])
            continue
        stats.steps += 1
        assign[v] = _pick(rng, _value_conflicts(index, assign, v, (), stats))
