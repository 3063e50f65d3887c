"""Compiled inner loop of min-conflicts (seed A §III-A, §IV-B local search; Minton et al.).

:func:`~assemblyzoo.planners.csp.min_conflicts.min_conflicts` prepares the data and owns the
semantics; this module only runs its steps fast. The collision tables are dense ``uint8``
matrices (one per directed constraint, built once per CSP by
:func:`~assemblyzoo.planners.csp.dense_csp.dense_csp`); imposed transfer constraints are
checked as equal grasp labels (compact label ids) over a per-call link list. Randomness comes
in as a block of uniforms drawn from the caller's ``np.random.Generator``: the kernel returns
``NEED_DRAWS`` when the block may not cover the next step, and the caller refills it and calls
again with the same state. The pure-Python reference, with every argument documented, is
:func:`~assemblyzoo.planners.csp.kernel_reference.min_conflicts_steps_reference`.
"""

from __future__ import annotations

import numba
import numpy as np

SOLVED, BUDGET, UNSAT, NEED_DRAWS = 0, 1, 2, 3
_BIG = np.int64(1) << 40


@numba.njit(cache=True, nogil=True)
def _conflicted(v, assign, dsz, voff, unary, labels, nb_ptr, nb, tab_off, tab, lk_ptr, lk):
    a = assign[v]
    if unary[voff[v] + a] == 0:
        return True
    for k in range(nb_ptr[v], nb_ptr[v + 1]):
        if tab[tab_off[k] + assign[nb[k]] * dsz[v] + a] == 0:
            return True
    g = labels[voff[v] + a]
    for k in range(lk_ptr[v], lk_ptr[v + 1]):
        w = lk[k]
        if labels[voff[w] + assign[w]] != g:
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _value_conflicts(v, skip, out, assign, dsz, voff, unary, labels, nb_ptr, nb, tab_off, tab,
                     lk_ptr, lk):
    """out[0:d_v] = violated constraints per value of v with neighbours not in ``skip``."""
    d = dsz[v]
    base = voff[v]
    checks = 0
    for b in range(d):
        out[b] = 0
    for k in range(nb_ptr[v], nb_ptr[v + 1]):
        u = nb[k]
        if skip[u]:
            continue
        checks += 1
        row = tab_off[k] + assign[u] * d
        for b in range(d):
            out[b] += 1 - tab[row + b]
    for k in range(lk_ptr[v], lk_ptr[v + 1]):
        w = lk[k]
        if skip[w]:
            continue
        checks += 1
        g = labels[voff[w] + assign[w]]
        for b in range(d):
            if labels[base + b] != g:
                out[b] += 1
    for b in range(d):
        if unary[base + b] == 0:
            out[b] = _BIG
    return checks


@numba.njit(cache=True, nogil=True)
def _pick_min(count, d, draw):
    """A uniformly drawn index among the minima of count[0:d]."""
    low = count[0]
    ties = 0
    for b in range(d):
        if count[b] < low:
            low = count[b]
            ties = 1
        elif count[b] == low:
            ties += 1
    k = min(int(draw * ties), ties - 1)
    for b in range(d):
        if count[b] == low:
            if k == 0:
                return b
            k -= 1
    return 0


@numba.njit(cache=True, nogil=True)
def min_conflicts_steps(assign, free, watch, chain_of, chain_ptr, chain_members, lk_ptr, lk,
                        max_steps, steps, draws, dsz, voff, unary, labels, n_labels, nb_ptr, nb,
                        tab_off, tab):
    """Run min-conflicts steps on ``assign`` in place; returns (status, steps, checks, used).

    One step: a uniformly drawn conflicted free variable takes a value with the fewest
    violated constraints; a variable on a chain of imposed transfers moves with its chain
    (one grasp label for every member, chosen by summed conflicts, one step per member).
    """
    n = dsz.shape[0]
    dmax = 0
    for v in range(n):
        dmax = max(dmax, dsz[v])
    count = np.zeros(max(dmax, n_labels), dtype=np.int64)
    scratch = np.zeros(voff[n], dtype=np.int64)
    lcost = np.zeros(n_labels, dtype=np.int64)
    ltotal = np.zeros(n_labels, dtype=np.int64)
    lmark = np.zeros(n_labels, dtype=np.int64)
    cand = np.zeros(n_labels, dtype=np.int64)
    epoch = 0
    movable = np.zeros(n, dtype=np.int64)
    mark = np.zeros(n, dtype=np.bool_)
    in_chain = np.zeros(n, dtype=np.bool_)
    no_skip = np.zeros(n, dtype=np.bool_)
    max_chain = 1
    for c in range(chain_ptr.shape[0] - 1):
        max_chain = max(max_chain, chain_ptr[c + 1] - chain_ptr[c])
    checks = 0
    used = 0
    while True:
        checks += watch.shape[0]
        n_mov = 0
        any_conflict = False
        for i in range(n):
            mark[i] = False
        for v in watch:
            if _conflicted(v, assign, dsz, voff, unary, labels, nb_ptr, nb, tab_off, tab,
                           lk_ptr, lk):
                any_conflict = True
                if free[v]:
                    movable[n_mov] = v
                    n_mov += 1
        if not any_conflict:
            return SOLVED, steps, checks, used
        if n_mov == 0:  # conflicts between frozen variables and free neighbours only
            for v in watch:
                if not _conflicted(v, assign, dsz, voff, unary, labels, nb_ptr, nb, tab_off,
                                   tab, lk_ptr, lk):
                    continue
                for k in range(nb_ptr[v], nb_ptr[v + 1]):
                    mark[nb[k]] = mark[nb[k]] or free[nb[k]]
                for k in range(lk_ptr[v], lk_ptr[v + 1]):
                    mark[lk[k]] = mark[lk[k]] or free[lk[k]]
            for u in range(n):
                if mark[u]:
                    movable[n_mov] = u
                    n_mov += 1
            if n_mov == 0:
                return UNSAT, steps, checks, used
        if steps >= max_steps:
            return BUDGET, steps, checks, used
        if draws.shape[0] - used < max_chain + 2:
            return NEED_DRAWS, steps, checks, used
        v = movable[min(int(draws[used] * n_mov), n_mov - 1)]
        used += 1
        c = chain_of[v]
        if c >= 0:
            lo, hi = chain_ptr[c], chain_ptr[c + 1]
            if steps + hi - lo > max_steps:
                return BUDGET, steps, checks, used
            for k in range(lo, hi):
                in_chain[chain_members[k]] = True
            n_cand = 0  # labels of the first member; ltotal[l]: summed best conflicts
            for k in range(lo, hi):
                u = chain_members[k]
                out = scratch[voff[u]:voff[u + 1]]
                checks += _value_conflicts(u, in_chain, out, assign, dsz, voff, unary, labels,
                                           nb_ptr, nb, tab_off, tab, lk_ptr, lk)
                epoch += 1
                for b in range(dsz[u]):
                    lab = labels[voff[u] + b]
                    if lmark[lab] != epoch:
                        lmark[lab] = epoch
                        lcost[lab] = out[b]
                        if k == lo:
                            cand[n_cand] = lab
                            n_cand += 1
                    elif out[b] < lcost[lab]:
                        lcost[lab] = out[b]
                for i in range(n_cand):
                    lab = cand[i]
                    if k == lo:
                        ltotal[lab] = lcost[lab]
                    elif ltotal[lab] < _BIG:
                        if lmark[lab] == epoch and lcost[lab] < _BIG:
                            ltotal[lab] += lcost[lab]
                        else:
                            ltotal[lab] = _BIG
            for i in range(n_cand):
                count[i] = ltotal[cand[i]]
            g = cand[_pick_min(count, n_cand, draws[used])]
            used += 1
            if ltotal[g] < _BIG:
                for k in range(lo, hi):
                    in_chain[chain_members[k]] = False
                for k in range(lo, hi):  # members in order, counting those already placed
                    u = chain_members[k]
                    d = dsz[u]
                    for b in range(d):
                        count[b] = scratch[voff[u] + b]
                    for q in range(nb_ptr[u], nb_ptr[u + 1]):
                        w = nb[q]
                        if in_chain[w]:
                            checks += 1
                            row = tab_off[q] + assign[w] * d
                            for b in range(d):
                                count[b] += 1 - tab[row + b]
                    for b in range(d):
                        if labels[voff[u] + b] != g:
                            count[b] = _BIG
                    assign[u] = _pick_min(count, d, draws[used])
                    used += 1
                    in_chain[u] = True
                for k in range(lo, hi):
                    in_chain[chain_members[k]] = False
                steps += hi - lo
                continue
            for k in range(lo, hi):
                in_chain[chain_members[k]] = False
        steps += 1
        checks += _value_conflicts(v, no_skip, count, assign, dsz, voff, unary, labels, nb_ptr,
                                   nb, tab_off, tab, lk_ptr, lk)
        assign[v] = _pick_min(count, dsz[v], draws[used])
        used += 1
