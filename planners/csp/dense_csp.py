"""The dense layout of a CSP for the compiled kernels (seed A §III, §III-A).

:func:`dense_csp` flattens a :class:`~assemblyzoo.planners.csp.model.CSP` once per CSP into
the arrays read by the AC-3 kernel (:mod:`.arc_consistency_kernel`) and the min-conflicts
steps kernel (:mod:`.min_conflicts_kernel`): per-value unary masks and grasp labels, dense
``uint8`` collision tables (one per directed constraint) and the same tables as packed
``uint64`` bitset rows, plus packed rows of every transfer alternative t(x, y).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.model import CSP, n_words, pack_rows, transfer_table, unpack_rows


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
    rev = [entry[(u, v)] for (v, u) in sorted(entry, key=entry.__getitem__)]
    words = np.array([n_words(d) for d in csp.domain_sizes], dtype=np.int64)
    woff = np.concatenate([[0], np.cumsum(words)]).astype(np.int64)
    unary_words = np.concatenate([pack_rows(np.asarray(m, dtype=bool)[None, :])[0]
                                  for m in csp.unary]).astype(np.uint64)
    link_off, lrows, loff = {}, [], 0
    for transfer in csp.transfers:
        for x, y in transfer.alternatives:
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
