"""Compiled AC-3 (Mackworth 1977) over the free variables of a min-conflicts call.

Seed A §III-A repairs a plan by min-conflicts inside a neighbourhood with the other variables
frozen; :func:`~assemblyzoo.planners.csp.min_conflicts.min_conflicts` first makes the free
domains arc consistent (its module DECISION, pruning). Domains are packed ``uint64`` bitsets
over the :class:`~assemblyzoo.planners.csp.dense_csp.DenseCSP` layout; the pure-Python
reference is :func:`~assemblyzoo.planners.csp.kernel_reference.arc_consistency_reference`.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _revise(v, u, rows, off, dom, dsz, words, woff):
    """Drop the values of v without support in u's domain; returns (changed, emptied)."""
    wu = words[u]
    changed = False
    alive = False
    for b in range(dsz[v]):
        w = woff[v] + (b >> 6)
        bit = np.uint64(1) << np.uint64(b & 63)
        if dom[w] & bit == 0:
            continue
        support = np.uint64(0)
        base = off + b * wu
        for i in range(wu):
            support |= rows[base + i] & dom[woff[u] + i]
        if support == 0:
            dom[w] &= ~bit
            changed = True
        else:
            alive = True
    return changed, not alive


@numba.njit(cache=True, nogil=True)
def _prune_by_frozen(v, lo, hi, nbrs, rev, offs, rows, dom, assign, free, words, woff):
    """Keep in v's domain only the values allowed with each frozen neighbour's value."""
    checks = 0
    for k in range(lo, hi):
        u = nbrs[k]
        if not free[u]:
            checks += 1
            base = offs[rev[k]] + assign[u] * words[v]
            for i in range(words[v]):
                dom[woff[v] + i] &= rows[base + i]
    return checks


@numba.njit(cache=True, nogil=True)
def arc_consistency(dom, mask, assign, free, dsz, voff, words, woff, nb_ptr, nb, ptab_off, ptab,
                    rev, lk_ptr, lk, lk_off, lk_rev, ltab):
    """AC-3 over the free variables, the frozen ones fixed at ``assign``; returns (ok, checks).

    ``dom`` (flat words, ``woff``) starts as the unary masks and ends arc consistent; ``mask``
    (flat per value, ``voff``) gets the surviving values of the free variables.
    """
    n = dsz.shape[0]
    checks = 0
    for v in range(n):  # the frozen boundary prunes first (seed A §IV-B: frozen at the seed)
        if not free[v]:
            continue
        checks += _prune_by_frozen(v, nb_ptr[v], nb_ptr[v + 1], nb, rev, ptab_off, ptab, dom,
                                   assign, free, words, woff)
        checks += _prune_by_frozen(v, lk_ptr[v], lk_ptr[v + 1], lk, lk_rev, lk_off, ltab, dom,
                                   assign, free, words, woff)
    queue = np.empty(n + 1, dtype=np.int64)
    inq = np.zeros(n, dtype=np.bool_)
    head, size = 0, 0
    for v in range(n):
        if free[v]:
            queue[(head + size) % (n + 1)] = v
            size += 1
            inq[v] = True
    ok = True
    while size > 0 and ok:
        u = queue[head]
        head = (head + 1) % (n + 1)
        size -= 1
        inq[u] = False
        for pass_links in range(2):
            lo = lk_ptr[u] if pass_links else nb_ptr[u]
            hi = lk_ptr[u + 1] if pass_links else nb_ptr[u + 1]
            for k in range(lo, hi):
                v = lk[k] if pass_links else nb[k]
                if not free[v]:
                    continue
                checks += 1
                if pass_links:
                    changed, empty = _revise(v, u, ltab, lk_off[lk_rev[k]], dom, dsz, words,
                                             woff)
                else:
                    changed, empty = _revise(v, u, ptab, ptab_off[rev[k]], dom, dsz, words,
                                             woff)
                if empty:
                    ok = False
                    break
                if changed and not inq[v]:
                    queue[(head + size) % (n + 1)] = v
                    size += 1
                    inq[v] = True
            if not ok:
                break
    for v in range(n):
        if free[v]:
            for b in range(dsz[v]):
                bit = np.uint64(1) << np.uint64(b & 63)
                mask[voff[v] + b] = 1 if dom[woff[v] + (b >> 6)] & bit else 0
    return ok, checks

