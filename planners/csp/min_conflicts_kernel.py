"""Compiled inner loop of min-conflicts (seed A §IV-B local search; Minton et al.).

:func:`~assemblyzoo.planners.csp.min_conflicts.min_conflicts` prepares the data and owns the
semantics; this module only runs its steps fast. The collision tables are dense ``uint8``
matrices (one per directed constraint, built once per CSP by :func:`dense_csp`); imposed
transfer constraints are checked as equal grasp labels (compact label ids) over a per-call link
list. Randomness comes in as a block of uniforms drawn from the caller's
``np.random.Generator``: the kernel returns ``NEED_DRAWS`` when the block may not cover the next
step, and the caller refills it and calls again with the same state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.model import CSP, n_words, pack_rows, transfer_table, unpack_rows

SOLVED, BUDGET, UNSAT, NEED_DRAWS = 0, 1, 2, 3
_BIG = np.int64(1) << 40


@dataclass(frozen=True, slots=True)
class DenseCSP:
    """A CSP's collision constraints as flat arrays for the kernel.

    Variable v's values are ``voff[v]:voff[v + 1]`` in ``unary`` / ``labels``; its collision
    neighbours are ``nb[nb_ptr[v]:nb_ptr[v + 1]]``, and ``tab[tab_off[k] + a * d_v + b]`` is
    1 when (neighbour = a, v = b) is allowed. For arc consistency the same entry k has packed
    rows ``ptab[ptab_off[k] + b * words[u]:][:words[u]]``: the neighbour's values allowed with
    v = b; ``rev[k]`` is the entry of v in u's list. ``link_off[(x, y)]`` gives the packed rows
    of every transfer alternative t(x, y) in ``ltab`` (same layout), both directions.
    """

    dsz: NDArray[np.int64]
    voff: NDArray[np.int64]
    unary: NDArray[np.uint8]
    labels: NDArray[np.int64]
    n_labels: int
    nb_ptr: NDArray[np.int64]
    nb: NDArray[np.int64]
    tab_off: NDArray[np.int64]
    tab: NDArray[np.uint8]
    words: NDArray[np.int64]
    woff: NDArray[np.int64]
    unary_words: NDArray[np.uint64]
    ptab_off: NDArray[np.int64]
    ptab: NDArray[np.uint64]
    rev: NDArray[np.int64]
    link_off: dict[tuple[int, int], int]
    ltab: NDArray[np.uint64]


def dense_csp(csp: CSP) -> DenseCSP:
    """Flatten ``csp``'s domains, labels and collision tables (both directions)."""
    n = csp.n_vars
    dsz = np.asarray(csp.domain_sizes, dtype=np.int64)
    voff = np.concatenate([[0], np.cumsum(dsz)]).astype(np.int64)
    unary = np.concatenate([np.asarray(m, dtype=np.uint8) for m in csp.unary])
    uniq, labels = np.unique(np.concatenate(csp.labels), return_inverse=True)
    directed: list[list[tuple[int, NDArray[np.uint8]]]] = [[] for _ in range(n)]
    for (i, j), t in zip(csp.edges, csp.tables, strict=True):
        allowed = unpack_rows(t, csp.domain_sizes[j]).astype(np.uint8)  # (d_i, d_j)
        directed[j].append((i, allowed))
        directed[i].append((j, np.ascontiguousarray(allowed.T)))
    nb_ptr, nb, tab_off, blocks, off = [0], [], [], [], 0
    ptab_off, packed, poff = [], [], 0
    for v in range(n):
        for u, table in sorted(directed[v], key=lambda item: item[0]):
            nb.append(u)
            tab_off.append(off)
            blocks.append(table.ravel())
            off += table.size
            rows = pack_rows(table.T.astype(bool))  # (d_v, W(d_u))
            ptab_off.append(poff)
            packed.append(rows.ravel())
            poff += rows.size
        nb_ptr.append(len(nb))
    entry = {(v, u): k for v in range(n) for k, u in enumerate(nb[nb_ptr[v]:nb_ptr[v + 1]],
                                                               start=nb_ptr[v])}
    rev = [entry[(u, v)] for (v, u) in sorted(entry, key=entry.get)]
    words = np.array([n_words(d) for d in csp.domain_sizes], dtype=np.int64)
    woff = np.concatenate([[0], np.cumsum(words)]).astype(np.int64)
    unary_words = np.concatenate([pack_rows(np.asarray(m, dtype=bool)[None, :])[0]
                                  for m in csp.unary]).astype(np.uint64)
    link_off, lrows, loff = {}, [], 0
    for t in csp.transfers:
        for x, y in t.alternatives:
            for a, b in ((x, y), (y, x)):
                if (a, b) not in link_off:
                    rows = pack_rows(transfer_table(csp, a, b))
                    link_off[(a, b)] = loff
                    lrows.append(rows.ravel())
                    loff += rows.size
    tab = np.concatenate(blocks) if blocks else np.zeros(0, dtype=np.uint8)

    def flat(parts: list[NDArray[np.uint64]]) -> NDArray[np.uint64]:
        return np.concatenate(parts).astype(np.uint64) if parts else np.zeros(0, np.uint64)

    return DenseCSP(dsz, voff, unary, labels.astype(np.int64), len(uniq),
                    np.asarray(nb_ptr, dtype=np.int64), np.asarray(nb, dtype=np.int64),
                    np.asarray(tab_off, dtype=np.int64), tab, words, woff, unary_words,
                    np.asarray(ptab_off, dtype=np.int64), flat(packed),
                    np.asarray(rev, dtype=np.int64), link_off, flat(lrows))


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
