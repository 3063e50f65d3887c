"""The separation measure of seed B §3.2.2 / §3.3.3 over robot timelines.

At every instant and for every pair of robots, the worst-case distance between end-effector
centres — centroid distance minus both intervals' hole-extent radii — must be at least
alpha * d_ee. ``min_separation`` returns the smallest such distance over all temporally
coincident interval pairs (``inf`` when no two robots are ever in the cell together).

The sweep over a pair of timelines is a numba-compiled two-pointer merge, O(k_a + k_b);
``min_separation_reference`` is the plain all-pairs version the tests compare it against.

An interval with a position occupies its disc for all of [start, end), whatever its kind (an
idle robot standing at a hole counts: ``schedule.explicit_timelines``); a NaN x means out of
the cell. ``min_separation`` and ``separation_violations`` reject anything else that is not a
finite number — NaN or infinite times, an infinite coordinate, a y or radius that is NaN while
x is not — with a ``ScenarioError`` naming the robot, the interval and the field, since the
kernels would silently read such an interval as never in conflict.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.errors import ScenarioError
from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS, Timeline

_FIELDS = ("start", "end", "x", "y", "radius")


@numba.njit(cache=True, nogil=True)
def pair_min_separation(s1: NDArray[np.float64], e1: NDArray[np.float64],
                        x1: NDArray[np.float64], y1: NDArray[np.float64],
                        r1: NDArray[np.float64], s2: NDArray[np.float64],
                        e2: NDArray[np.float64], x2: NDArray[np.float64],
                        y2: NDArray[np.float64], r2: NDArray[np.float64]) -> float:
    """Min over overlapping (half-open) interval pairs of |c1 - c2| - r1 - r2 (inf if none)."""
    best = math.inf
    i = 0
    j = 0
    n1 = s1.shape[0]
    n2 = s2.shape[0]
    while i < n1 and j < n2:
        if (s1[i] < e2[j] - OVERLAP_EPS and s2[j] < e1[i] - OVERLAP_EPS
                and not (math.isnan(x1[i]) or math.isnan(x2[j]))):
            d = math.hypot(x1[i] - x2[j], y1[i] - y2[j]) - r1[i] - r2[j]
            if d < best:
                best = d
        if e1[i] <= e2[j]:
            i += 1
        else:
            j += 1
    return best


@numba.njit(cache=True, nogil=True)
def pair_violations(s1: NDArray[np.float64], e1: NDArray[np.float64],
                    x1: NDArray[np.float64], y1: NDArray[np.float64],
                    r1: NDArray[np.float64], s2: NDArray[np.float64],
                    e2: NDArray[np.float64], x2: NDArray[np.float64],
                    y2: NDArray[np.float64], r2: NDArray[np.float64],
                    threshold: float) -> int:
    """Number of overlapping interval pairs closer than ``threshold``."""
    count = 0
    i = 0
    j = 0
    while i < s1.shape[0] and j < s2.shape[0]:
        if (s1[i] < e2[j] - OVERLAP_EPS and s2[j] < e1[i] - OVERLAP_EPS
                and not (math.isnan(x1[i]) or math.isnan(x2[j]))):
            d = math.hypot(x1[i] - x2[j], y1[i] - y2[j]) - r1[i] - r2[j]
            if d < threshold - 1e-9:
                count += 1
        if e1[i] <= e2[j]:
            i += 1
        else:
            j += 1
    return count


@numba.njit(cache=True, nogil=True)
def first_nonfinite(s: NDArray[np.float64], e: NDArray[np.float64], x: NDArray[np.float64],
                    y: NDArray[np.float64], r: NDArray[np.float64]) -> tuple[int, int]:
    """(interval, field 0..4 of start, end, x, y, radius) of the first value that is not a
    finite number where one is needed (x NaN: out, its y and radius unread); (-1, -1) if
    none."""
    for i in range(s.shape[0]):
        if not np.isfinite(s[i]):
            return i, 0
        if not np.isfinite(e[i]):
            return i, 1
        if math.isnan(x[i]):
            continue
        if not np.isfinite(x[i]):
            return i, 2
        if not np.isfinite(y[i]):
            return i, 3
        if not np.isfinite(r[i]):
            return i, 4
    return -1, -1


def _args(t: Timeline) -> tuple[NDArray[np.float64], ...]:
    return (t.start, t.end, t.x, t.y, t.radius)


def check_finite(timelines: Sequence[Timeline]) -> None:
    """Raise ``ScenarioError`` at the first value the separation check cannot read."""
    for k, t in enumerate(timelines):
        i, f = first_nonfinite(*_args(t))
        if i >= 0:
            v = getattr(t, _FIELDS[f])[i]
            raise ScenarioError(f"timeline {k}, interval {i}: {_FIELDS[f]} is {v}, not a finite "
                                f"number (a robot out of the cell has x = NaN, nothing else)")


def min_separation(timelines: Sequence[Timeline]) -> float:
    """Smallest worst-case end-effector distance (ft) between any two robots at any time."""
    check_finite(timelines)
    best = math.inf
    for a in range(len(timelines)):
        for b in range(a + 1, len(timelines)):
            best = min(best, pair_min_separation(*_args(timelines[a]), *_args(timelines[b])))
    return best


def separation_violations(timelines: Sequence[Timeline], threshold: float) -> int:
    """Count of coincident interval pairs whose separation is below ``threshold`` (ft)."""
    check_finite(timelines)
    return sum(
        pair_violations(*_args(timelines[a]), *_args(timelines[b]), threshold)
        for a in range(len(timelines)) for b in range(a + 1, len(timelines))
    )


def min_separation_reference(timelines: Sequence[Timeline]) -> float:
    """Plain all-pairs version of ``min_separation`` (for tests)."""
    best = math.inf
    for a in range(len(timelines)):
        for b in range(a + 1, len(timelines)):
            ta, tb = timelines[a], timelines[b]
            for i in range(len(ta)):
                for j in range(len(tb)):
                    overlap = (ta.start[i] < tb.end[j] - OVERLAP_EPS
                               and tb.start[j] < ta.end[i] - OVERLAP_EPS)
                    present = not (np.isnan(ta.x[i]) or np.isnan(tb.x[j]))
                    if overlap and present:
                        d = math.hypot(ta.x[i] - tb.x[j], ta.y[i] - tb.y[j])
                        best = min(best, d - ta.radius[i] - tb.radius[j])
    return best
