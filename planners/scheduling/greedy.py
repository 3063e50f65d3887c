"""The greedy baseline of seed B §3.4: nearest-neighbour sequencing with wait gaps.

Same partitions and start locations as the proposed method, but each robot visits its holes
(or leftover cities) in nearest-neighbour order. Nearest neighbour does not keep robots apart,
so "the robot whose next move towards the next task would result in a collision must wait
until the robot with whom the conflict would've arisen moves on": a discrete-event simulation
in which the robot that is free first starts its next item unless that comes within the
threshold of an interval another robot has committed (its tasks and waits) or of the spot where
another robot stands parked; then it waits where it is until the next event. A robot that is
blocked only by robots parked at the same instant pulls out for its wait, which breaks the
deadlock. Failures are handled as in the two-stage method (§3.2.3): finish the hole in
progress, leave for the repair, skip the work that would have been done meanwhile.

Which missing rib hurts this greedy (seed B footnote 3: COA 2's missing rib causes "the robots
to move toward each other, leading to long wait times"). The greedy's loss is its wait gaps,
and they come from nearest-neighbour tours that jump into a neighbour's area, which depends on
the holes around each robot's start and the partition boundaries. The fair partitions of the
mock wing put the pair boundary at x = 12 ft (root ribs have more holes), so rib07 lies on the
boundary: in COA 1 it is the rib both pairs drill and the one r_b,2's tour starts on; from
there nearest neighbour leaps from x = 12 to 20 ft, into r_t,2's offset start, and waits, and
without it the greedy does better. Footnote 3's mechanism appears when the missing rib is
inside a pair's region. Measured before issue 25 on failure-free greedy schedules without
relegation (efficiency; waits of r_b,1, r_t,1, r_b,2, r_t,2): COA 1 92.2 % (0, 100, 1220,
206 s); without rib07 95.2 % (152, 699, 293, 1 s); without rib05 (x = 8 ft) 88.7 %, without
rib03 (x = 4 ft, where r_t,1 starts) 90.1 %, without rib14 (x = 26 ft) 99.1 %. So COA 2 misses
rib05 (envs/wing/geometry.py ``COA_MISSING``, with the measurements on today's plan); the
order of the COAs for the greedy follows from which rib each COA misses, not from this
scheduler, and nothing here is tuned to it.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS


@numba.njit(cache=True, nogil=True)
def nearest_neighbour_order(x: NDArray[np.float64], y: NDArray[np.float64],
                            first: int) -> NDArray[np.int64]:
    """Indices 0..n-1 in nearest-neighbour order from item ``first`` (ties: lowest index)."""
    n = x.shape[0]
    order = np.empty(n, np.int64)
    used = np.zeros(n, np.bool_)
    cur = first
    for k in range(n):
        order[k] = cur
        used[cur] = True
        best, nxt = math.inf, -1
        for j in range(n):
            if not used[j]:
                d = (x[j] - x[cur]) ** 2 + (y[j] - y[cur]) ** 2
                if d < best:
                    best, nxt = d, j
        cur = nxt
    return order


@numba.njit(cache=True, nogil=True)
def _put(ev: NDArray[np.float64], i: int, k: float, kind: float, s: float, e: float, x: float,
         y: float) -> None:
    if i >= ev.shape[0]:
        raise ValueError("greedy_simulate: event buffer full")
    ev[i, 0], ev[i, 1], ev[i, 2], ev[i, 3], ev[i, 4], ev[i, 5] = k, kind, s, e, x, y


@numba.njit(cache=True, nogil=True)
def greedy_simulate(t0: NDArray[np.float64], ptr: NDArray[np.int64], dur: NDArray[np.float64],
                    x: NDArray[np.float64], y: NDArray[np.float64], r: NDArray[np.float64],
                    first_fail: NDArray[np.float64], recurrence: NDArray[np.float64],
                    repairs: NDArray[np.float64], threshold: float):  # noqa: ANN201
    """Simulate robot k's items ptr[k]:ptr[k+1] in order from t0[k] with wait gaps.

    Returns (start (n,) with NaN for skipped items, events (m, 6): robot, kind (1 wait,
    3 repair), start, end, x, y — NaN x, y when pulled out).
    """
    n_rob = ptr.shape[0] - 1
    n = dur.shape[0]
    start = np.full(n, np.nan)
    cap = 4 * n + 64 * n_rob + 16
    ev = np.full((cap, 6), np.nan)
    n_ev = 0
    # committed intervals per robot, in time order (items, waits, repairs)
    c_s = np.empty((n_rob, cap))
    c_e = np.empty((n_rob, cap))
    c_x = np.empty((n_rob, cap))
    c_y = np.empty((n_rob, cap))
    c_r = np.empty((n_rob, cap))
    c_n = np.zeros(n_rob, np.int64)
    c_lo = np.zeros(n_rob, np.int64)  # first committed interval that may still matter
    nxt = ptr[:-1].copy()
    free = t0.copy()
    px = np.full(n_rob, np.nan)  # parked position (NaN: pulled out)
    py = np.full(n_rob, np.nan)
    pr = np.zeros(n_rob)
    yielded = np.zeros(n_rob, np.bool_)
    next_fail = first_fail.copy()
    n_rep = np.zeros(n_rob, np.int64)
    while True:
        k = -1
        for q in range(n_rob):
            if nxt[q] < ptr[q + 1]:
                if k < 0 or (free[q], yielded[q], q) < (free[k], yielded[k], k):
                    k = q
        if k < 0:
            break
        t = free[k]
        if t >= next_fail[k] and n_rep[k] < repairs.shape[1]:
            rep = repairs[k, n_rep[k]]
            n_rep[k] += 1
            _put(ev, n_ev, k, 3, t, t + rep, np.nan, np.nan)
            n_ev += 1
            c = c_n[k]
            if c >= cap:
                raise ValueError("greedy_simulate: interval buffer full")
            c_s[k, c], c_e[k, c], c_x[k, c], c_y[k, c], c_r[k, c] = t, t + rep, np.nan, 0, 0
            c_n[k] += 1
            skipped = 0.0
            while nxt[k] < ptr[k + 1] and skipped + dur[nxt[k]] <= rep:
                skipped += dur[nxt[k]]
                nxt[k] += 1
            free[k] = t + rep
            px[k] = np.nan
            next_fail[k] = t + rep + recurrence[k]
            continue
        i = nxt[k]
        te = math.inf  # next event after t if blocked
        blocked = False
        parked_only = True
        for q in range(n_rob):
            if q == k:
                continue
            while c_lo[q] < c_n[q] and c_e[q, c_lo[q]] <= t + OVERLAP_EPS:
                c_lo[q] += 1
            for c in range(c_lo[q], c_n[q]):
                if c_s[q, c] >= t + dur[i] - OVERLAP_EPS:
                    break
                if not math.isnan(c_x[q, c]):
                    d = math.hypot(x[i] - c_x[q, c], y[i] - c_y[q, c]) - r[i] - c_r[q, c]
                    if d < threshold - 1e-9:
                        blocked = True
                        parked_only = False
                        te = min(te, c_e[q, c])
            if (nxt[q] < ptr[q + 1] and free[q] < t + dur[i] - OVERLAP_EPS
                    and not math.isnan(px[q])):
                d = math.hypot(x[i] - px[q], y[i] - py[q]) - r[i] - pr[q]
                if d < threshold - 1e-9:
                    blocked = True
                    if free[q] > t:
                        parked_only = False
                        te = min(te, free[q])
        if blocked:
            if parked_only or te == math.inf:
                # blocked only by robots parked now: pull out and let them move first
                px[k] = np.nan
                yielded[k] = True
                for q in range(n_rob):
                    if free[q] > t:
                        te = min(te, free[q])
                if te == math.inf:
                    continue
            c = c_n[k]
            if c >= cap:
                raise ValueError("greedy_simulate: interval buffer full")
            c_s[k, c], c_e[k, c], c_x[k, c], c_y[k, c], c_r[k, c] = t, te, px[k], py[k], pr[k]
            c_n[k] += 1
            _put(ev, n_ev, k, 1, t, te, px[k], py[k])
            n_ev += 1
            free[k] = te
            continue
        start[i] = t
        c = c_n[k]
        c_s[k, c], c_e[k, c], c_x[k, c], c_y[k, c], c_r[k, c] = t, t + dur[i], x[i], y[i], r[i]
        c_n[k] += 1
        free[k] = t + dur[i]
        px[k], py[k], pr[k] = x[i], y[i], r[i]
        yielded[k] = False
        nxt[k] += 1
    return start, ev[:n_ev]
