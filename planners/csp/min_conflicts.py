"""Min-conflicts local search and local neighbourhoods (seed A §III-A, §IV-B; Minton et al.).

Seed A seeds the local search with the current best plan and restricts it to a neighbourhood
of the constraint graph around the newly imposed transfer constraints, enlarged when it fails
(Alg. 1 line 7, Figs. 4d-e). Here the neighbourhood of size ``h`` is every variable within
``h`` edges of the constraint endpoints; variables outside it keep their seed values.

DECISION (a compound move; seed A's min-conflicts is silent on it): free variables joined by
imposed transfer constraints form a chain (one part held with one grasp across operations,
seed A Fig. 6) and move together to one grasp label. One-variable moves along such a chain
would each break as many transfer constraints as they repair, a plateau that stalled the
search on Grid-2x2.

DECISION (pruning): before its first step, min-conflicts makes the free variables' domains arc
consistent (AC-3, Russell & Norvig ch. 6) with the frozen ones fixed at the seed. A wiped-out
domain proves the neighbourhood cannot be repaired (status "unsat", no steps spent); otherwise
values without support are never tried. The steps and AC-3 run compiled
(:mod:`.min_conflicts_kernel`, :mod:`.arc_consistency_kernel`; their pure-Python references,
tested equal, are in :mod:`.kernel_reference`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.arc_consistency_kernel import arc_consistency
from assemblyzoo.planners.csp.dense_csp import DenseCSP, dense_csp
from assemblyzoo.planners.csp.min_conflicts_kernel import (
    BUDGET,
    NEED_DRAWS,
    SOLVED,
    UNSAT,
    min_conflicts_steps,
)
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


def neighbourhood_levels(index: BitIndex, sources: Sequence[int]) -> list[tuple[int, ...]]:
    """The neighbourhoods h = 0, 1, ... of ``sources`` up to the first that stops growing."""
    levels = [neighbourhood(index, sources, 0)]
    while True:
        nb = neighbourhood(index, sources, len(levels))
        if nb == levels[-1]:
            return levels
        levels.append(nb)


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


def _link_lists(index: BitIndex, dense: DenseCSP) -> tuple[NDArray[np.int64], ...]:
    """The imposed transfer constraints as kernel lists: partners, packed-row offsets, reverse."""
    partners: list[list[int]] = [[] for _ in range(index.csp.n_vars)]
    seen: set[tuple[int, int]] = set()
    for x, y in index.links:  # a pair listed twice (either way round) is one constraint
        if (min(x, y), max(x, y)) in seen:
            continue
        seen.add((min(x, y), max(x, y)))
        partners[x].append(y)
        partners[y].append(x)
    lk_ptr = np.concatenate([[0], np.cumsum([len(p) for p in partners])]).astype(np.int64)
    lk = np.array([u for p in partners for u in p], dtype=np.int64)
    entry = {(v, u): k for v, p in enumerate(partners)
             for k, u in enumerate(p, start=int(lk_ptr[v]))}
    order = sorted(entry, key=entry.__getitem__)
    lk_off = np.array([dense.link_off[vu] for vu in order], dtype=np.int64)
    lk_rev = np.array([entry[(u, v)] for (v, u) in order], dtype=np.int64)
    return lk_ptr, lk, lk_off, lk_rev


def _chain_arrays(chains: dict[int, tuple[int, ...]], n_vars: int
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The chains as kernel arrays: each variable's chain (-1: none), chain offsets, members."""
    chain_of = np.full(n_vars, -1, dtype=np.int64)
    members = sorted(set(chains.values()))
    for c, chain in enumerate(members):
        chain_of[list(chain)] = c
    chain_ptr = np.concatenate([[0], np.cumsum([len(c) for c in members])]).astype(np.int64)
    chain_members = np.array([v for c in members for v in c], dtype=np.int64)
    return chain_of, chain_ptr, chain_members


def _arc_consistency(dense: DenseCSP, assign: NDArray[np.int64], free_mask: NDArray[np.bool_],
                     lk_ptr: NDArray[np.int64], lk: NDArray[np.int64], lk_off: NDArray[np.int64],
                     lk_rev: NDArray[np.int64]) -> tuple[bool, NDArray[np.uint8], int]:
    """AC-3 kernel call: (consistent, per-value mask of the surviving values, checks)."""
    mask = dense.unary.copy()
    ok, checks = arc_consistency(dense.unary_words.copy(), mask, assign, free_mask, dense.dsz,
                                 dense.voff, dense.words, dense.woff, dense.nb_ptr, dense.nb,
                                 dense.ptab_off, dense.ptab, dense.rev, lk_ptr, lk, lk_off,
                                 lk_rev, dense.ltab)
    return bool(ok), mask, int(checks)


def arc_consistent_values(index: BitIndex, assign: NDArray[np.int64], variables: Sequence[int]
                          ) -> list[NDArray[np.bool_]] | None:
    """Per variable, the values left by AC-3 over ``variables`` (the rest fixed at ``assign``).

    None when a domain empties (no assignment of ``variables`` fits the fixed ones). Frozen
    variables keep their unary masks. The pruning min-conflicts starts from (module DECISION).
    """
    dense: DenseCSP = index.memo("dense", dense_csp)
    free_mask = np.zeros(index.csp.n_vars, dtype=np.bool_)
    free_mask[list(variables)] = True
    ok, mask, _ = _arc_consistency(dense, np.asarray(assign, dtype=np.int64), free_mask,
                                   *_link_lists(index, dense))
    if not ok:
        return None
    return [mask[dense.voff[v]:dense.voff[v + 1]].astype(bool) for v in range(index.csp.n_vars)]


def min_conflicts(index: BitIndex, initial: NDArray[np.int64], *, rng: np.random.Generator,
                  max_steps: int, variables: Sequence[int] | None = None) -> SearchResult:
    """Repair ``initial`` by min-conflicts within ``variables`` (others are frozen).

    Each step picks a conflicted free variable uniformly and gives it a value with the fewest
    conflicting constraints (ties broken uniformly; the unary mask is hard); a variable on a
    chain of imposed transfer constraints moves with its chain (module DECISION: one grasp
    label for every member, chosen by summed conflicts with the variables outside the chain,
    one step per member), over domains made arc consistent first. Status "solved" when no
    constraint is violated; "unsat" when a violation lies between frozen variables only or
    AC-3 empties a free domain (no repair inside the neighbourhood can fix it); "budget"
    after ``max_steps`` steps.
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
    watch = np.array(sorted(free_set.union(*(index.neighbours[v] for v in free))),
                     dtype=np.int64)
    dense: DenseCSP = index.memo("dense", dense_csp)
    free_mask = np.zeros(csp.n_vars, dtype=np.bool_)
    free_mask[free] = True
    chain_of, chain_ptr, chain_members = _chain_arrays(chains, csp.n_vars)
    lk_ptr, lk, lk_off, lk_rev = _link_lists(index, dense)
    ok, mask, checks = _arc_consistency(dense, assign, free_mask, lk_ptr, lk, lk_off, lk_rev)
    stats.checks += checks
    if not ok:  # no assignment of the free variables fits the frozen ones
        return SearchResult("unsat", None, stats)
    longest = max((len(c) for c in chains.values()), default=1)
    block = 4 * (longest + 2) + 4 * min(max_steps, 4096)
    while True:
        draws = rng.random(block)
        status, steps, checks, _ = min_conflicts_steps(
            assign, free_mask, watch, chain_of, chain_ptr, chain_members, lk_ptr, lk,
            max_steps, stats.steps, draws, dense.dsz, dense.voff, mask, dense.labels,
            dense.n_labels, dense.nb_ptr, dense.nb, dense.tab_off, dense.tab)
        stats.steps = int(steps)
        stats.checks += int(checks)
        if status != NEED_DRAWS:
            break
    name = {SOLVED: "solved", BUDGET: "budget", UNSAT: "unsat"}[int(status)]
    return SearchResult(name, assign if name == "solved" else None, stats)
