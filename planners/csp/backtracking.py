"""Iterative backtracking search with MRV and forward checking (seed A §III-A, §IV-A).

Seed A solves every operation's CSP with "backtracking search with minimum remaining value
and forward checking" (Russell & Norvig ch. 6). The search is an explicit stack (no recursion),
domains are Python-int bitsets (see :class:`~assemblyzoo.planners.csp.model.BitIndex`), and
the budget counts assignments (values tried).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from assemblyzoo.planners.csp.model import CSP, BitIndex, SearchResult, SearchStats

STOP_EVERY = 256  # assignments between two calls of ``stop()`` (a cap honoured within ms)


def _bits(mask: int) -> list[int]:
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def backtracking_search(csp: CSP, *, variables: Sequence[int] | None = None,
                        fixed: Mapping[int, int] | None = None,
                        rng: np.random.Generator | None = None, budget: int | None = None,
                        mrv: bool = True, forward_checking: bool = True,
                        index: BitIndex | None = None,
                        stop: Callable[[], bool] | None = None) -> SearchResult:
    """Assign ``variables`` (default: all not in ``fixed``) consistently with ``fixed``.

    ``fixed`` values are not searched (a local neighbourhood's boundary, seed A §IV-B);
    variables outside both stay unassigned and unconstrained (``-1`` in the result). With
    ``rng`` the value order of each variable is a random permutation (seeded runs differ);
    without, values are tried in index order. ``mrv`` picks the variable with the fewest
    remaining values (ties: most neighbours, then lowest index); ``forward_checking`` prunes
    the neighbours' domains after each assignment. ``budget`` caps ``stats.assignments``:
    status "budget" when reached, "unsat" when the space is exhausted. ``stop()`` (a
    wall-clock cap) is asked every ``STOP_EVERY`` assignments: status "stopped" once true.
    """
    idx = index if index is not None else BitIndex(csp)
    stats = SearchStats(calls=1)
    n = csp.n_vars
    fixed = dict(fixed or {})
    free = [v for v in (range(n) if variables is None else variables) if v not in fixed]
    assign = np.full(n, -1, dtype=np.int64)
    dom = list(idx.unary)
    for v, val in fixed.items():
        assign[v] = val
    # The boundary is given, not searched: prune the free domains by it up front.
    for v in free:
        for u in idx.neighbours[v]:
            if assign[u] >= 0:
                stats.checks += 1
                dom[v] &= idx.rows[(u, v)][int(assign[u])]
        if dom[v] == 0:
            return SearchResult("unsat", None, stats)
    if not free:
        return SearchResult("solved", assign, stats)
    rank = None
    if rng is not None:
        rank = {v: rng.permutation(csp.domain_sizes[v]) for v in free}
    free_set = set(free)
    degree = {v: sum(1 for u in idx.neighbours[v] if u in free_set) for v in free}
    unassigned = list(free)

    position = {v: k for k, v in enumerate(free)}

    def pick() -> int:
        if not mrv:  # static order: the order of ``variables``
            return min(unassigned, key=position.__getitem__)
        return min(unassigned, key=lambda v: (dom[v].bit_count(), -degree[v], v))

    def values(v: int) -> list[int]:
        vals = _bits(dom[v])
        if rank is not None:
            order = rank[v]
            vals.sort(key=lambda a: order[a])
        return vals

    # frame: [variable, candidate values, next position, trail of (var, old domain)]
    v0 = pick()
    unassigned.remove(v0)
    stack: list[list] = [[v0, values(v0), 0, []]]
    while stack:
        frame = stack[-1]
        v, cand, pos, trail = frame
        if assign[v] >= 0:  # undo the value tried last
            assign[v] = -1
            for u, old in reversed(trail):
                dom[u] = old
            trail.clear()
        if pos >= len(cand):
            stack.pop()
            unassigned.append(v)
            stats.backtracks += 1
            continue
        a = cand[pos]
        frame[2] = pos + 1
        if budget is not None and stats.assignments >= budget:
            return SearchResult("budget", None, stats)
        if stop is not None and stats.assignments % STOP_EVERY == 0 and stop():
            return SearchResult("stopped", None, stats)
        stats.assignments += 1
        ok = True
        for u in idx.neighbours[v]:
            if u not in free_set:
                continue
            if forward_checking:
                if assign[u] >= 0:
                    continue  # already consistent: its row pruned dom[v]
                stats.checks += 1
                new = dom[u] & idx.rows[(v, u)][a]
                if new != dom[u]:
                    trail.append((u, dom[u]))
                    dom[u] = new
                    if new == 0:
                        ok = False
                        break
            elif assign[u] >= 0:
                stats.checks += 1
                if not (idx.rows[(v, u)][a] >> int(assign[u])) & 1:
                    ok = False
                    break
        assign[v] = a
        if not ok:
            continue
        if not unassigned:
            return SearchResult("solved", assign.copy(), stats)
        nxt = pick()
        unassigned.remove(nxt)
        stack.append([nxt, values(nxt), 0, []])
    return SearchResult("unsat", None, stats)


def solve_groups(csp: CSP, *, rng: np.random.Generator | None = None,
                 budget: int | None = None, index: BitIndex | None = None,
                 stop: Callable[[], bool] | None = None) -> SearchResult:
    """Solve each group (operation) on its own: seed A Alg. 1 lines 1-3, "all-regrasps".

    Without transfer constraints the constraint graph splits into one component per operation
    (seed A §IV-A), so each is a small complete search. "unsat" if any operation is.
    """
    if any(csp.groups[i] != csp.groups[j] for i, j in csp.edges):
        raise ValueError("solve_groups needs a CSP without constraints between groups "
                         "(impose no transfers before the all-regrasps plan)")
    idx = index if index is not None else BitIndex(csp)
    stats = SearchStats()
    plan = np.full(csp.n_vars, -1, dtype=np.int64)
    for g in sorted(set(csp.groups)):
        left = None if budget is None else max(budget - stats.assignments, 0)
        res = backtracking_search(csp, variables=csp.group_variables(g), rng=rng, budget=left,
                                  index=idx, stop=stop)
        stats.add(res.stats)
        if not res.solved:
            return SearchResult(res.status, None, stats)
        assert res.assignment is not None  # solved
        members = list(csp.group_variables(g))
        plan[members] = res.assignment[members]
    return SearchResult("solved", plan, stats)
