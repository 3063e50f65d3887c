"""Pure-Python references of the compiled CSP kernels (seed A §III-A; Mackworth 1977).

Readable first, fast never: the tests check the numba kernels against these, draw for draw.

- :func:`min_conflicts_steps_reference` is :func:`.min_conflicts_kernel.min_conflicts_steps`:
  the min-conflicts local search (Minton et al. 1992) that seed A §III-A runs to repair a plan
  inside a neighbourhood of the constraint graph, with the compound chain move of
  :mod:`.min_conflicts` (module DECISION). It takes the kernel's positional arguments, in the
  same order, and returns the same ``(status, steps, checks, used)``.
- :func:`arc_consistency_reference` is :func:`.arc_consistency_kernel.arc_consistency`:
  Mackworth's AC-3 over the free variables with the frozen ones fixed at the seed plan
  (:mod:`.min_conflicts` module DECISION, pruning). It works on a
  :class:`~assemblyzoo.planners.csp.dense_csp.DenseCSP` with boolean domains (one array per
  variable) and checks collisions on the dense ``uint8`` tables and transfers on the grasp
  labels, not on the packed bitset rows the kernel reads; :func:`kernel_domains` converts its
  domains to the kernel's outputs.

Both count ``checks`` and revise/visit in exactly the kernels' order, so the counters agree as
well as the results.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.dense_csp import DenseCSP
from assemblyzoo.planners.csp.min_conflicts_kernel import BUDGET, NEED_DRAWS, SOLVED, UNSAT
from assemblyzoo.planners.csp.model import pack_rows

BIG = 1 << 40  # the kernels' cost of a value outside the unary mask (hard constraint)


@dataclass(frozen=True)
class _Layout:
    """The kernel arrays of one call, with the few look-ups both references need.

    ``tab[tab_off[k] + a * d_v + b]`` is 1 when (u = a, v = b) is allowed, for the collision
    entry k of v whose neighbour is ``u = nb[k]``; link partners (imposed transfer constraints,
    seed A §III t(x, x')) are satisfied by equal grasp labels.
    """

    dsz: NDArray[np.int64]
    voff: NDArray[np.int64]
    unary: NDArray[np.uint8]
    labels: NDArray[np.int64]
    nb_ptr: NDArray[np.int64]
    nb: NDArray[np.int64]
    tab_off: NDArray[np.int64]
    tab: NDArray[np.uint8]
    lk_ptr: NDArray[np.int64]
    lk: NDArray[np.int64]

    def collisions(self, v: int) -> Iterator[tuple[int, int]]:
        """(entry k, neighbour u) of every collision constraint of v, in list order."""
        for k in range(self.nb_ptr[v], self.nb_ptr[v + 1]):
            yield k, int(self.nb[k])

    def links(self, v: int) -> Iterator[int]:
        """The link partners of v (one per imposed transfer constraint), in list order."""
        for k in range(self.lk_ptr[v], self.lk_ptr[v + 1]):
            yield int(self.lk[k])

    def allowed(self, k: int, v: int, a: int, b: int) -> bool:
        """Collision entry k of v allows (neighbour = a, v = b)."""
        return bool(self.tab[self.tab_off[k] + a * self.dsz[v] + b])

    def label(self, v: int, b: int) -> int:
        return int(self.labels[self.voff[v] + b])

    def in_unary(self, v: int, b: int) -> bool:
        return bool(self.unary[self.voff[v] + b])


# --- min-conflicts (seed A §III-A) --------------------------------------------------------


def _conflicted(lay: _Layout, v: int, assign: NDArray[np.int64]) -> bool:
    """Does v's value break its unary mask, a collision or an imposed transfer?"""
    a = int(assign[v])
    return (not lay.in_unary(v, a)
            or any(not lay.allowed(k, v, int(assign[u]), a) for k, u in lay.collisions(v))
            or any(lay.label(w, int(assign[w])) != lay.label(v, a) for w in lay.links(v)))


def _value_conflicts(lay: _Layout, v: int, assign: NDArray[np.int64],
                     skip: set[int]) -> tuple[list[int], int]:
    """Per value of v: constraints it would break with the neighbours not in ``skip``.

    Values outside the unary mask cost :data:`BIG`. Also returns the checks: one per
    neighbour (collision or link) looked at.
    """
    d = int(lay.dsz[v])
    cost = [0] * d
    checks = 0
    for k, u in lay.collisions(v):
        if u in skip:
            continue
        checks += 1
        for b in range(d):
            cost[b] += not lay.allowed(k, v, int(assign[u]), b)
    for w in lay.links(v):
        if w in skip:
            continue
        checks += 1
        for b in range(d):
            cost[b] += lay.label(v, b) != lay.label(w, int(assign[w]))
    return [BIG if not lay.in_unary(v, b) else c for b, c in enumerate(cost)], checks


def _pick_min(cost: list[int], draw: float) -> int:
    """The index among the minima of ``cost`` that the uniform ``draw`` selects."""
    low = min(cost)
    ties = [b for b, c in enumerate(cost) if c == low]
    return ties[min(int(draw * len(ties)), len(ties) - 1)]


def min_conflicts_steps_reference(assign, free, watch, chain_of, chain_ptr, chain_members,
                                  lk_ptr, lk, max_steps, steps, draws, dsz, voff, unary,
                                  labels, n_labels, nb_ptr, nb, tab_off, tab):
    """Min-conflicts steps on ``assign`` in place (seed A §III-A); the kernel's arguments.

    Arguments (every array ``np.int64`` unless said otherwise; n variables):

    - ``assign`` (n,): the complete current assignment (value index per variable); changed in
      place, and on any status holds the last state reached.
    - ``free`` (n,) bool: the variables of the neighbourhood, the only ones that move.
    - ``watch``: sorted variables whose conflict state can change (the free ones and their
      neighbours); only these are checked for conflicts.
    - ``chain_of`` (n,): index of the chain of imposed transfers a free variable is on, -1
      if none. Chain c is ``chain_members[chain_ptr[c]:chain_ptr[c + 1]]`` (sorted).
    - ``chain_ptr``, ``chain_members``: those chains as offsets and concatenated members.
    - ``lk_ptr``, ``lk``: imposed transfer constraints as partner lists: the partners of v
      are ``lk[lk_ptr[v]:lk_ptr[v + 1]]``; each pair must take equal grasp labels.
    - ``max_steps``: the step budget, counted from the start of the search.
    - ``steps``: steps already taken (by earlier calls of the same search).
    - ``draws`` float64: uniforms in [0, 1), consumed from index 0; a step needs at most
      (longest chain + 2) of them, and the call returns ``NEED_DRAWS`` rather than start a
      step the block may not cover (the caller draws a new block and calls again).
    - ``dsz`` (n,), ``voff`` (n + 1,): domain sizes; variable v's values are
      ``voff[v]:voff[v + 1]`` in the per-value arrays.
    - ``unary`` uint8 (per value): 1 where a value may be taken (min-conflicts passes the
      AC-3 survivors; the frozen variables keep their unary masks).
    - ``labels`` (per value), ``n_labels``: compact grasp-label ids ``0..n_labels-1``.
    - ``nb_ptr``, ``nb``, ``tab_off``, ``tab`` uint8: collision constraints of
      :class:`~assemblyzoo.planners.csp.dense_csp.DenseCSP`: v's neighbours are
      ``nb[nb_ptr[v]:nb_ptr[v + 1]]``, entry k's table is ``tab[tab_off[k]:]`` (d_u, d_v).

    One step: if no watched variable is conflicted the status is ``SOLVED``. Otherwise a
    conflicted free variable is drawn uniformly (if every conflicted one is frozen: a free
    neighbour of one, ``UNSAT`` if there is none) and takes a value with the fewest broken
    constraints, ties drawn uniformly. A drawn variable on a chain first tries the chain move:
    each grasp label gets the summed best costs of the members against variables outside the
    chain (unusable if a member lacks an allowed value with it); a drawn minimal label, if
    usable, is given to every member in order, each member taking its cheapest value with
    that label counting collisions with the members already placed; one step per member.
    ``BUDGET`` when the next move would pass ``max_steps``.

    Returns ``(status, steps, checks, used)``: the status code, the step count, the
    constraint checks of this call and the draws used.
    """
    del n_labels  # the kernel sizes scratch arrays with it; dicts need no size here
    lay = _Layout(dsz, voff, unary, labels, nb_ptr, nb, tab_off, tab, lk_ptr, lk)
    chains = [[int(u) for u in chain_members[chain_ptr[c]:chain_ptr[c + 1]]]
              for c in range(len(chain_ptr) - 1)]
    max_chain = max([1, *(len(c) for c in chains)])
    checks, used = 0, 0

    def draw() -> float:
        nonlocal used
        used += 1
        return float(draws[used - 1])

    while True:
        checks += len(watch)
        conflicted = [int(v) for v in watch if _conflicted(lay, int(v), assign)]
        if not conflicted:
            return SOLVED, steps, checks, used
        movable = [v for v in conflicted if free[v]]
        if not movable:  # conflicts between frozen variables and free neighbours only
            near = {u for v in conflicted
                    for u in [*(u for _, u in lay.collisions(v)), *lay.links(v)]}
            movable = sorted(u for u in near if free[u])
            if not movable:
                return UNSAT, steps, checks, used
        if steps >= max_steps:
            return BUDGET, steps, checks, used
        if len(draws) - used < max_chain + 2:
            return NEED_DRAWS, steps, checks, used
        v = movable[min(int(draw() * len(movable)), len(movable) - 1)]
        if chain_of[v] >= 0:
            chain = chains[chain_of[v]]
            if steps + len(chain) > max_steps:
                return BUDGET, steps, checks, used
            outside: dict[int, list[int]] = {}  # member -> per-value cost outside the chain
            for u in chain:
                outside[u], c = _value_conflicts(lay, u, assign, set(chain))
                checks += c
            best = {u: {} for u in chain}  # member -> label -> cheapest value's cost
            for u in chain:
                for b, c in enumerate(outside[u]):
                    g = lay.label(u, b)
                    best[u][g] = min(best[u].get(g, BIG + 1), c)
            first = chain[0]  # candidate labels: the first member's, in order of appearance
            total = {g: (sum(best[u][g] for u in chain)
                         if all(best[u].get(g, BIG) < BIG for u in chain) else BIG)
                     for g in best[first]}
            cand = list(total)
            g = cand[_pick_min([total[lab] for lab in cand], draw())]
            if total[g] < BIG:
                placed: set[int] = set()
                for u in chain:
                    cost = list(outside[u])
                    for k, w in lay.collisions(u):
                        if w in placed:
                            checks += 1
                            for b in range(len(cost)):
                                cost[b] += not lay.allowed(k, u, int(assign[w]), b)
                    cost = [c if lay.label(u, b) == g else BIG for b, c in enumerate(cost)]
                    assign[u] = _pick_min(cost, draw())
                    placed.add(u)
                steps += len(chain)
                continue
        steps += 1  # a one-variable move (also when the chain has no usable label)
        cost, c = _value_conflicts(lay, v, assign, set())
        checks += c
        assign[v] = _pick_min(cost, draw())


# --- AC-3 (Mackworth 1977) ------------------------------------------------------------------


def arc_consistency_reference(dense: DenseCSP, assign: NDArray[np.int64],
                              free: NDArray[np.bool_], lk_ptr: NDArray[np.int64],
                              lk: NDArray[np.int64]
                              ) -> tuple[bool, list[NDArray[np.bool_]], int]:
    """AC-3 over the free variables, the frozen ones fixed at ``assign``.

    ``free`` (n,) bool marks the neighbourhood; ``lk_ptr``, ``lk`` are the imposed transfer
    constraints as partner lists (as for :func:`min_conflicts_steps_reference`). Domains start
    as the unary masks. First each free variable keeps only the values allowed with every
    frozen neighbour's value (collisions in list order, then links; one check each). Then
    AC-3: a FIFO queue of the free variables (in index order); popping u revises every free
    neighbour v of u (collisions, then links; one check each): values of v without a
    supporting value in u's domain are dropped, and v is queued again if not queued. It stops
    at the first revision that leaves a domain empty.

    Returns ``(consistent, domains, checks)``: ``domains[v]`` (d_v,) bool, the unary mask
    for frozen variables.
    """
    n = len(dense.dsz)
    lay = _Layout(dense.dsz, dense.voff, dense.unary, dense.labels, dense.nb_ptr, dense.nb,
                  dense.tab_off, dense.tab, lk_ptr, lk)
    values = [range(int(dense.dsz[v])) for v in range(n)]
    dom = [np.array([lay.in_unary(v, b) for b in values[v]], dtype=bool) for v in range(n)]
    checks = 0

    def supports(v: int, u: int, k: int | None, b: int, a: int) -> bool:
        """(v = b, u = a) allowed by v's collision entry k (None: a link, equal labels)."""
        if k is None:
            return lay.label(v, b) == lay.label(u, a)
        return lay.allowed(k, v, a, b)

    def constraints(v: int) -> Iterator[tuple[int | None, int]]:
        """(v's collision entry k, or None for a link; neighbour u): collisions, then links."""
        yield from lay.collisions(v)
        yield from ((None, u) for u in lay.links(v))

    entry = {(v, u): k for v in range(n) for k, u in lay.collisions(v)}
    for v in range(n):
        if not free[v]:
            continue
        for k, u in constraints(v):
            if not free[u]:
                checks += 1
                dom[v] &= [supports(v, u, k, b, int(assign[u])) for b in values[v]]
    queue = deque(v for v in range(n) if free[v])
    queued = set(queue)
    ok = True
    while queue and ok:
        u = queue.popleft()
        queued.discard(u)
        for k_u, v in constraints(u):
            if not free[v]:
                continue
            checks += 1
            k = None if k_u is None else entry[(v, u)]  # v's entry for the same constraint
            alive = [b for b in values[v] if dom[v][b]
                     and any(supports(v, u, k, b, a) for a in values[u] if dom[u][a])]
            changed = len(alive) < int(dom[v].sum())
            dom[v][:] = False
            dom[v][alive] = True
            if not alive:
                ok = False
                break
            if changed and v not in queued:
                queue.append(v)
                queued.add(v)
    return ok, dom, checks


def kernel_domains(dense: DenseCSP, domains: list[NDArray[np.bool_]],
                   free: NDArray[np.bool_]) -> tuple[NDArray[np.uint64], NDArray[np.uint8]]:
    """The AC-3 kernel's outputs for ``domains``: flat bitset words and per-value mask.

    The mask is ``domains`` for the free variables and the unary mask for the frozen ones
    (the kernel writes only the free variables' values).
    """
    words = np.concatenate([pack_rows(d[None, :])[0] for d in domains]).astype(np.uint64)
    mask = dense.unary.copy()
    for v, d in enumerate(domains):
        if free[v]:
            mask[dense.voff[v]:dense.voff[v + 1]] = d
    return words, mask
