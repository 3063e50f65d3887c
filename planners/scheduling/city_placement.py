"""Placement of a city in a robot's schedule by maximum minimum separation (seed B §3.3.2-3).

For every placement l of the city in the buyer's sequence, w_l is the minimum worst-case
distance between end effectors over the whole candidate schedule (§3.3.3); the best placement
is l* = argmax_l w_l. Only the pairs that the move changes are swept: the buyer against every
other robot (per l) and the seller, whose later cities move earlier, against the rest.
"""

from __future__ import annotations

import math
from typing import Protocol

import numba
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.separation import pair_min_separation


class CitySchedule(Protocol):
    """What placement needs of a market: the cities and each robot's start time (read-only,
    so a frozen ``Market`` satisfies it)."""

    @property
    def cities(self) -> CitySet: ...
    @property
    def t0(self) -> NDArray[np.float64]: ...


@numba.njit(cache=True, nogil=True)
def placement_separations(t0: float, bt: NDArray[np.float64], bx: NDArray[np.float64],
                          by: NDArray[np.float64], br: NDArray[np.float64], ct: float,
                          cx: float, cy: float, cr: float, o_s: NDArray[np.float64],
                          o_e: NDArray[np.float64], o_x: NDArray[np.float64],
                          o_y: NDArray[np.float64], o_r: NDArray[np.float64],
                          o_ptr: NDArray[np.int64]) -> NDArray[np.float64]:
    """Buyer-vs-others separation for every placement l = 0..n of city c.

    The buyer's cities (bt, bx, by, br) run back to back from ``t0``; the other robots'
    timelines are concatenated in o_* with robot r's intervals at o_ptr[r]:o_ptr[r + 1].
    """
    n = bt.shape[0]
    out = np.empty(n + 1)
    s = np.empty(n + 1)
    e = np.empty(n + 1)
    x = np.empty(n + 1)
    y = np.empty(n + 1)
    r = np.empty(n + 1)
    for pos in range(n + 1):
        t = t0
        k = 0
        for q in range(n + 1):
            if q == pos:
                d, x[q], y[q], r[q] = ct, cx, cy, cr
            else:
                d, x[q], y[q], r[q] = bt[k], bx[k], by[k], br[k]
                k += 1
            s[q] = t
            t += d
            e[q] = t
        best = math.inf
        for o in range(o_ptr.shape[0] - 1):
            a, b = o_ptr[o], o_ptr[o + 1]
            w = pair_min_separation(s, e, x, y, r, o_s[a:b], o_e[a:b], o_x[a:b], o_y[a:b],
                                    o_r[a:b])
            if w < best:
                best = w
        out[pos] = best
    return out


def sequence_arrays(m: CitySchedule, seq: list[int], t0: float
                    ) -> tuple[NDArray[np.float64], ...]:
    """(start, end, x, y, radius) of a back-to-back city sequence starting at ``t0``."""
    c, s = m.cities, np.asarray(seq, dtype=np.int64)
    end = t0 + np.cumsum(c.service_time[s])
    return end - c.service_time[s], end, c.x[s], c.y[s], c.radius[s]


def placement_profile(m: CitySchedule, seqs: list[list[int]], buyer: int, city: int,
                      seller: int | None = None) -> NDArray[np.float64]:
    """w_l for l = 0..n_buyer: ``city`` inserted at l of ``seqs[buyer]`` (which lacks it).

    ``seller`` names the robot whose sequence changed too (its pairs with the robots other
    than the buyer are included in every w_l); pairs untouched by the move are not re-checked.
    """
    others = [k for k in range(len(seqs)) if k != buyer]
    arrays = {k: sequence_arrays(m, seqs[k], float(m.t0[k])) for k in others}
    ptr = np.cumsum([0] + [len(arrays[k][0]) for k in others]).astype(np.int64)
    cat = [np.concatenate([arrays[k][f] for k in others]) if others else np.empty(0)
           for f in range(5)]
    c, s = m.cities, np.asarray(seqs[buyer], dtype=np.int64)
    w = placement_separations(float(m.t0[buyer]), c.service_time[s], c.x[s], c.y[s],
                              c.radius[s], float(c.service_time[city]), float(c.x[city]),
                              float(c.y[city]), float(c.radius[city]), *cat, ptr)
    if seller is not None and seller != buyer:
        for k in others:
            if k != seller:
                w = np.minimum(w, pair_min_separation(*arrays[seller], *arrays[k]))
    return w


def best_placement(m: CitySchedule, seqs: list[list[int]], buyer: int, city: int,
                   seller: int | None = None) -> tuple[float, int]:
    """(w*, l*) = (max_l w_l, argmax_l w_l) of ``placement_profile`` (first on ties)."""
    w = placement_profile(m, seqs, buyer, city, seller)
    l_star = int(np.argmax(w))
    return float(w[l_star]), l_star
