"""Bid separations of seed B Algorithm 2 (lines 12-19), compiled and reference versions.

For each candidate task of the bidder's current layer and each pruned placement, the bidder's
schedule with the task inserted is timed back to back from t0, and w_{k,l} is its minimum
worst-case end-effector distance to every other robot's timeline (inf if never coincident).
Items without a position (waits, tool changes) carry NaN coordinates and never conflict.

``layer_bid`` is one whole bidding round (lines 12-20: the remaining tasks of T_{c,j}, their
beta_k, the pruned placements l-hat, the winning bid) in one compiled call: on the thesis'
case sizes each of those is an array of a handful of elements, where a numpy call costs more
than its work. ``pruned_placements`` is the plain version of its placements.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.separation import (
    min_separation_reference,
    pair_min_separation,
)
from assemblyzoo.planners.scheduling.timeline import TASK, Timeline


@numba.njit(cache=True, nogil=True)
def bid_separations(t0: float, bd: NDArray[np.float64], bx: NDArray[np.float64],
                    by: NDArray[np.float64], br: NDArray[np.float64], cd: NDArray[np.float64],
                    cx: NDArray[np.float64], cy: NDArray[np.float64], cr: NDArray[np.float64],
                    positions: NDArray[np.int64], o_s: NDArray[np.float64],
                    o_e: NDArray[np.float64], o_x: NDArray[np.float64],
                    o_y: NDArray[np.float64], o_r: NDArray[np.float64],
                    o_ptr: NDArray[np.int64], skip: int = -1) -> NDArray[np.float64]:
    """w[k, p, o]: candidate k inserted at item index positions[p] of the bidder's schedule,
    against robot o of the concatenated timelines; robot ``skip`` (the bidder) gets inf.

    The bid separation w_{k,l} of Alg. 2 is the minimum over o.
    """
    n = bd.shape[0]
    n_o = o_ptr.shape[0] - 1
    out = np.full((cd.shape[0], positions.shape[0], n_o), math.inf)
    s = np.empty(n + 1)
    e = np.empty(n + 1)
    x = np.empty(n + 1)
    y = np.empty(n + 1)
    r = np.empty(n + 1)
    for k in range(cd.shape[0]):
        for p in range(positions.shape[0]):
            pos = positions[p]
            t = t0
            j = 0
            for q in range(n + 1):
                if q == pos:
                    d, x[q], y[q], r[q] = cd[k], cx[k], cy[k], cr[k]
                else:
                    d, x[q], y[q], r[q] = bd[j], bx[j], by[j], br[j]
                    j += 1
                s[q] = t
                t += d
                e[q] = t
            for o in range(n_o):
                if o == skip:
                    continue
                a, b = o_ptr[o], o_ptr[o + 1]
                out[k, p, o] = pair_min_separation(s, e, x, y, r, o_s[a:b], o_e[a:b],
                                                   o_x[a:b], o_y[a:b], o_r[a:b])
    return out


def bid_separations_reference(t0: float, bidder: tuple[NDArray[np.float64], ...],
                              candidates: tuple[NDArray[np.float64], ...],
                              positions: NDArray[np.int64], others: list[Timeline]
                              ) -> NDArray[np.float64]:
    """Plain version of ``bid_separations`` (for tests): builds each schedule and compares."""
    bd, bx, by, br = (np.asarray(a, float) for a in bidder)
    cd, cx, cy, cr = (np.asarray(a, float) for a in candidates)
    out = np.empty((len(cd), len(positions)))
    for k in range(len(cd)):
        for p, pos in enumerate(positions):
            d = np.insert(bd, pos, cd[k])
            end = t0 + np.cumsum(d)
            tl = Timeline(end - d, end, np.insert(bx, pos, cx[k]), np.insert(by, pos, cy[k]),
                          np.insert(br, pos, cr[k]), np.zeros(len(d), np.int8),
                          np.zeros(len(d), np.int64))
            out[k, p] = min((min_separation_reference([tl, o]) for o in others),
                            default=math.inf)
    return out


@numba.njit(cache=True, nogil=True)
def best_bid(t0: float, bd: NDArray[np.float64], bx: NDArray[np.float64],
             by: NDArray[np.float64], br: NDArray[np.float64], cd: NDArray[np.float64],
             cx: NDArray[np.float64], cy: NDArray[np.float64], cr: NDArray[np.float64],
             beta: NDArray[np.float64], positions: NDArray[np.int64],
             o: NDArray[np.float64], o_ptr: NDArray[np.int64], skip: int, threshold: float,
             w_cap: float) -> tuple[int, int, float, NDArray[np.bool_]]:
    """Alg. 2 lines 12-20 in one pass: the winning (candidate, placement, bid).

    b_{k,l} = beta_k * min(w_{k,l}, w_cap) if w_{k,l} > threshold else 0, first maximum in
    (candidate, placement) order. Also returns which robots come within the threshold of some
    candidate at the last placement (the robots blocking the end of the schedule). ``o`` holds
    the rows start, end, x, y, radius of every robot side by side.
    """
    w = bid_separations(t0, bd, bx, by, br, cd, cx, cy, cr, positions, o[0], o[1], o[2],
                        o[3], o[4], o_ptr, skip)
    best, bk, bq = 0.0, -1, -1
    n_o = o_ptr.shape[0] - 1
    blocking = np.zeros(n_o, np.bool_)
    last = positions.shape[0] - 1
    for k in range(cd.shape[0]):
        for q in range(positions.shape[0]):
            m = math.inf
            for r in range(n_o):
                if w[k, q, r] < m:
                    m = w[k, q, r]
                if q == last and w[k, q, r] <= threshold:
                    blocking[r] = True
            if m > threshold:
                b = beta[k] * min(m, w_cap)
                if b > best:
                    best, bk, bq = b, k, q
    return bk, bq, best, blocking


@numba.njit(cache=True, nogil=True)
def item_rows(kind: NDArray[np.int8], task: NDArray[np.int64], dur: NDArray[np.float64],
              px: NDArray[np.float64], py: NDArray[np.float64], pr: NDArray[np.float64],
              t0: float) -> NDArray[np.float64]:
    """(6, n) rows start, end, x, y, radius, duration of a robot's back-to-back items (waits
    and tool changes at NaN, radius 0)."""
    n = kind.shape[0]
    out = np.empty((6, n))
    t = t0
    for i in range(n):
        out[0, i] = t
        t += dur[i]
        out[1, i] = t
        if kind[i] == TASK:
            out[2, i], out[3, i], out[4, i] = px[task[i]], py[task[i]], pr[task[i]]
        else:
            out[2, i], out[3, i], out[4, i] = math.nan, math.nan, 0.0
        out[5, i] = dur[i]
    return out


def pruned_placements(item_tool: list[int], tool: int) -> NDArray[np.int64]:
    """Placements l-hat of §5.4.1: insertion indices next to a task of ``tool`` (before or
    after it), and the end of the schedule. ``item_tool`` is the tool of each item (-1 for
    waits and tool changes). The plain version of ``item_placements`` (for tests)."""
    pos = {len(item_tool)}
    for i, t in enumerate(item_tool):
        if t == tool:
            pos.update((i, i + 1))
    return np.array(sorted(pos), dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def item_placements(kind: NDArray[np.int8], task: NDArray[np.int64],
                    task_tool: NDArray[np.int64], tool: int) -> NDArray[np.int64]:
    """``pruned_placements`` of a robot's items (kind, task; the task ``task_tool``s): the
    insertion indices next to a task of ``tool`` and the end, ascending."""
    n = kind.shape[0]
    mark = np.zeros(n + 1, np.bool_)
    mark[n] = True
    for i in range(n):
        if kind[i] == TASK and task_tool[task[i]] == tool:
            mark[i] = True
            mark[i + 1] = True
    return np.flatnonzero(mark)


@numba.njit(cache=True, nogil=True)
def layer_bid(t0: float, kind: NDArray[np.int8], task: NDArray[np.int64],
              rows: NDArray[np.float64], static: NDArray[np.int64],
              remaining: NDArray[np.bool_], cities: NDArray[np.float64],
              task_tool: NDArray[np.int64], overlap: NDArray[np.int64], tool: int,
              min_overlap: bool, priority_beta: float, o: NDArray[np.float64],
              o_ptr: NDArray[np.int64], skip: int, threshold: float, w_cap: float
              ) -> tuple[int, int, float, NDArray[np.int64], int]:
    """One bidding round of Alg. 2 (lines 12-20) on the bidder's current layer, in one call.

    The candidates are the remaining tasks of ``static`` (the bidder's static local layer of
    ``tool``, ascending: T_{c,j}); beta_k is ``priority_beta`` for the candidates of minimal
    (``min_overlap``, b2 = 1) or maximal reach overlap, else 1 (d2, Table 5.2); the
    placements are ``item_placements`` of the bidder's items (kind, task) with rows
    ``item_rows``; ``cities`` holds the rows service time, x, y, radius of every task.
    ``best_bid`` picks the winner. Returns (task, insertion index, bid, the robots blocking
    the end of the schedule, candidates x placements evaluated); task and index are -1 when
    no bid is positive.
    """
    layer = static[remaining[static]]
    ov = overlap[layer]
    target = ov.min() if min_overlap else ov.max()
    beta = np.where(ov == target, priority_beta, 1.0)
    positions = item_placements(kind, task, task_tool, tool)
    k, q, bid, blocking = best_bid(t0, rows[5], rows[2], rows[3], rows[4], cities[0, layer],
                                   cities[1, layer], cities[2, layer], cities[3, layer], beta,
                                   positions, o, o_ptr, skip, threshold, w_cap)
    n = layer.shape[0] * positions.shape[0]
    if k < 0:
        return -1, -1, bid, np.flatnonzero(blocking), n
    return layer[k], positions[q], bid, np.flatnonzero(blocking), n
