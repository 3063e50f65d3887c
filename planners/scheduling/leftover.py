"""Initial leftover schedule on extended partitions (seed B §3.3.1).

Robots are in seed B §3.3.2 order: robot 2i is r_b,i+1 (bottom side), robot 2i + 1 is r_t,i+1
(top side). Every leftover city belongs to the robot whose extended partition holds it
(``owner``; envs/wing/two_stage.py builds the extended partitions: r_b,i's partition reaches
back over the overlap region before pair i, r_t,i's forward over the one after it).

For pair i a leftover offset x_s,i splits both partitions as the nominal offset does (§3.2.2):
the extended part of r_b,i is its cities with x < x_s,i (its l_t,i part, with the overlap
region before it), that of r_t,i its cities with x >= x_s,i (its l*_t,i part, with the overlap
region after it); the rest are the gray, non-extended parts. Every robot services its extended
part first and then its gray part, each in the axial direction (+x, then y): r_b,i sweeps its
whole partition from the start, r_t,i starts at x_s,i and returns to the start of its partition
for the rest (``extended_part_sequences``). Conditions of §3.3.1 on the offsets, per pair on the
cities' service times (``offset_conditions``): (ii) eq. 3.5, l_t,i > alpha d_ee (r_b,i's first
city to x_s,i) and l*_t,i > alpha d_ee (x_s,i to r_t,i's last extended city); (iii) t_b,i <=
t*_t,i, the service times of the two extended parts ("not more than", the text then writes
equality); (iv) t_b,i < t_b,i+1.

DECISIONS where the text leaves a choice:

- The offsets: only the top robots' sequences depend on x_s,i (a bottom robot's extended part
  then its gray part is its whole partition in axial order), so the candidates for x_s,i are the
  x of r_t,i's cities and ``start_x[2i + 1]`` (the nominal offset location). As the nominal
  stage picks its offset (planners/scheduling/offset.py) the choice is by separation of the
  back-to-back schedule: candidates are ranked by whether they keep alpha d_ee, then by the
  number of conditions (ii)-(iv) they meet, then by minimum separation, then by
  |t*_t,i - t_b,i| (the equality of (iii)); pairs are searched one at a time, left to right,
  twice (``choose_offsets``). Ranking the conditions first left the start unsafe in 56 % of
  250 cases instead of 41 % (ch4-1, default relegation).
- The fallback. §3.3.1's claim needs even axial traversal rates in the extended parts, which
  random failures do not give: a skipped run is one to three cities, a robot with little work
  reaches its gray part long before its partner leaves its extended part, and the relegated
  blocks are a dense band. Measured with ``bench two-stage`` (ch4-1, 100 cases per COA, seed
  0): the §3.3.1 sequencing keeps alpha d_ee as written in 60 % of the cases, with or without
  relegation; in the other 40 % (``LeftoverStats.fallback``) it is repaired by list scheduling
  in time (``_repair``): the robot that is free first takes the first city of its §3.3.1 order
  that keeps separation from every interval already committed, else a city of another robot's
  order it can reach and keep separation with, else it hands its next city to the able robot
  that is free last, else a robot that has finished takes it where that is safe. A city left
  over is re-placed by Alg. 1's placement rule (§3.3.2, lines 18-21: the placement of maximum
  minimum separation over every able robot), and what is still in conflict is counted in
  ``unsafe`` (execution-time wait gaps keep separation then). Measured: 0 unsafe cities in 500
  cases at the spanwise band's relegation, 0.006 per case without relegation.
- The middle spar (issue 25; envs/wing/middle_spar.py): the cities give each robot's extended
  part (``first``, ``Cities.extended``: its share of the chordwise band, cut for condition
  (iii)), serviced first in axial order; the gray part follows as above, and x_s,i is searched
  over the top robot's gray cities. Measured (500 cases, defaults): the §3.3.1 sequencing keeps
  alpha d_ee as written in 85 % of the cases (60 % on the spanwise band).
- Where the repair's last resort still leaves cities in conflict and the §3.3.1 order leaves
  fewer (``kept_order``), that order is kept: in COA 3 case 69 of ``bench two-stage`` the
  repair left 4 cities in conflict and a leftover stage of 3755 s, the §3.3.1 order 2 cities and
  3101 s (both after the execution-time wait gaps); the bench's two-stage minimum went from
  90.73 % to 94.78 %, its mean from 98.39 % to 98.40 %.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_placement import (
    CitySchedule,
    best_placement,
    sequence_arrays,
)
from assemblyzoo.planners.scheduling.separation import pair_min_separation
from assemblyzoo.planners.scheduling.timeline import OVERLAP_EPS

N_SEARCH_PASSES = 2


@dataclass(slots=True)
class LeftoverStats:
    """Work and outcomes of building the initial leftover schedule."""

    offsets: tuple[float, ...] = ()  # ft, the chosen leftover offset x_s,i per pair
    conditions: tuple[int, int, int] = (0, 0, 0)  # pairs meeting (ii), (iii), (iv)
    min_separation: float = math.inf  # ft, of the §3.3.1 sequencing before any repair
    fallback: int = 0  # 1 when the §3.3.1 sequencing had to be repaired
    appended: int = 0  # repair: cities taken in their robot's §3.3.1 order
    inserted: int = 0  # repair: cities a robot took ahead of its order
    reassigned: int = 0  # repair: moves of a city to another robot
    unsafe: int = 0  # repair: cities still closer than alpha d_ee to another robot's
    kept_order: int = 0  # 1 when the §3.3.1 order left fewer such cities than the repair
    extended_time: tuple[float, ...] = ()  # s, per robot, its extended part


def axial_sequences(x: NDArray[np.float64], y: NDArray[np.float64], owner: NDArray[np.int64],
                    start_x: NDArray[np.float64]) -> list[list[int]]:
    """Per robot, its cities in axial order from ``start_x[r]`` (ft), wrapping round (§3.2.2).

    One stable sort by (owner, x, y) gives every robot's axial order (ties by city index)."""
    order = np.lexsort((y, x, owner))
    bounds = np.searchsorted(owner[order], np.arange(len(start_x) + 1), side="left").tolist()
    cities, xs = order.tolist(), x[order].tolist()
    sequences: list[list[int]] = []
    for r in range(len(start_x)):
        lo, hi = bounds[r], bounds[r + 1]
        k = bisect.bisect_left(xs, float(start_x[r]) - 1e-9, lo, hi)  # np.searchsorted's
        sequences.append(cities[k:hi] + cities[lo:k])
    return sequences


def extended_part_sequences(x: NDArray[np.float64], y: NDArray[np.float64],
                            owner: NDArray[np.int64], offsets: NDArray[np.float64],
                            first: NDArray[np.bool_] | None = None) -> list[list[int]]:
    """Per robot, its extended part then its gray part, each in axial order (see module).

    ``first`` marks the cities of each robot's extended part when the cities say so (the
    middle spar, envs/wing/two_stage.py): those come first, in axial order, then the rest as
    without it (a bottom robot from the start, a top robot from x_s,i round to the start)."""
    start = np.repeat(np.asarray(offsets, float), 2)
    start[0::2] = -math.inf  # a bottom robot sweeps its whole partition from the start
    if first is None:
        return axial_sequences(x, y, owner, start)
    head = axial_sequences(x, y, np.where(first, owner, -1), np.full(len(start), -math.inf))
    tail = axial_sequences(x, y, np.where(first, -1, owner), start)
    return [h + t for h, t in zip(head, tail, strict=True)]


def _top_sequences(x: NDArray[np.float64], y: NDArray[np.float64], alone: NDArray[np.int64],
                   first: NDArray[np.bool_] | None) -> Callable[[float], list[int]]:
    """``xs -> extended_part_sequences(x, y, alone, [xs], first)[1]``: the sequence of the
    top robot of a pair (robot 1 of ``alone``) for each candidate offset x_s,i, its cities
    sorted once and the axial order rotated at x_s,i per candidate."""
    none = np.full(2, -math.inf)
    head = [] if first is None else axial_sequences(x, y, np.where(first, alone, -1), none)[1]
    gray = axial_sequences(x, y, alone if first is None else np.where(first, -1, alone), none)[1]
    gray_x = x[gray].tolist()

    def sequence(xs: float) -> list[int]:
        k = bisect.bisect_left(gray_x, float(xs) - 1e-9)  # as ``axial_sequences`` rotates
        return head + gray[k:] + gray[:k]

    return sequence


def _extended(x: NDArray[np.float64], owner: NDArray[np.int64], offsets: NDArray[np.float64],
              first: NDArray[np.bool_] | None, robot: int) -> NDArray[np.bool_]:
    """The cities of ``robot``'s extended part: ``first`` where given, else those before
    x_s,i (a bottom robot) or from x_s,i on (a top robot)."""
    if first is not None:
        return (owner == robot) & first
    xs = offsets[robot // 2]
    side = x < xs - 1e-9 if robot % 2 == 0 else x >= xs - 1e-9
    return (owner == robot) & side


def extended_times(service_time: NDArray[np.float64], x: NDArray[np.float64],
                   owner: NDArray[np.int64], offsets: NDArray[np.float64],
                   first: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """(2m,) s: t_b,i for robot 2i (cities x < x_s,i), t*_t,i for robot 2i + 1 (x >= x_s,i);
    with ``first``, the time of each robot's ``first`` cities."""
    return np.array([service_time[_extended(x, owner, offsets, first, r)].sum()
                     for r in range(2 * len(offsets))])


def offset_conditions(service_time: NDArray[np.float64], x: NDArray[np.float64],
                      owner: NDArray[np.int64], offsets: NDArray[np.float64],
                      threshold: float, first: NDArray[np.bool_] | None = None
                      ) -> NDArray[np.bool_]:
    """(m, 3) bool: conditions (ii), (iii), (iv) of §3.3.1 per pair (see module); (iv) of the
    last pair is True."""
    t = extended_times(service_time, x, owner, offsets, first)
    return _conditions(t, x, owner, offsets, threshold, first)


def _conditions(t: NDArray[np.float64], x: NDArray[np.float64], owner: NDArray[np.int64],
                offsets: NDArray[np.float64], threshold: float,
                first: NDArray[np.bool_] | None) -> NDArray[np.bool_]:
    """``offset_conditions`` given ``t``, the ``extended_times`` of the same arguments."""
    m = len(offsets)
    out = np.ones((m, 3), dtype=bool)
    for i, xs in enumerate(offsets):
        xb = x[owner == 2 * i]
        xt = x[_extended(x, owner, offsets, first, 2 * i + 1)]
        l_t = xs - xb.min() if len(xb) else math.inf
        l_star = xt.max() - xs if len(xt) else 0.0
        out[i, 0] = l_t > threshold and l_star > threshold
        out[i, 1] = t[2 * i] <= t[2 * i + 1] + 1e-9
        if i + 1 < m:
            out[i, 2] = t[2 * i] < t[2 * i + 2]
    return out


def _separation(arrays: list[tuple[NDArray[np.float64], ...]], robots: list[int]) -> float:
    """Min separation between each robot of ``robots`` and every other robot."""
    best = math.inf
    for a in robots:
        for b in range(len(arrays)):
            if b != a and (b not in robots or b > a):
                best = min(best, pair_min_separation(*arrays[a], *arrays[b]))
    return best


def choose_offsets(m: CitySchedule, owner: NDArray[np.int64], start_x: NDArray[np.float64],
                   threshold: float, first: NDArray[np.bool_] | None = None
                   ) -> tuple[NDArray[np.float64], float]:
    """The leftover offsets x_s,i (ft) and the minimum separation (ft) of the back-to-back
    §3.3.1 sequences they give (see module docstring)."""
    cs = m.cities
    n_pairs = len(start_x) // 2
    offsets = np.array([start_x[2 * i + 1] for i in range(n_pairs)], dtype=float)
    seqs = extended_part_sequences(cs.x, cs.y, owner, offsets, first)
    arrays = [sequence_arrays(m, s, float(m.t0[k])) for k, s in enumerate(seqs)]
    gray = np.ones(len(owner), bool) if first is None else ~first
    # with ``first`` the extended parts, and so their times, do not depend on the offsets
    fixed = None if first is None else extended_times(cs.service_time, cs.x, owner, offsets,
                                                       first)
    for _ in range(N_SEARCH_PASSES):
        for i in range(n_pairs):
            top = 2 * i + 1
            best: tuple[tuple[float, ...], float, tuple[NDArray[np.float64], ...]] | None = None
            candidates = np.concatenate((cs.x[(owner == top) & gray], start_x[top:top + 1]))
            top_sequence = _top_sequences(cs.x, cs.y, np.where(owner == top, 1, -1), first)
            for xs in np.unique(candidates):
                trial = offsets.copy()
                trial[i] = xs
                arrays[top] = sequence_arrays(m, top_sequence(xs), float(m.t0[top]))
                t = extended_times(cs.service_time, cs.x, owner, trial, first) \
                    if fixed is None else fixed
                ok = _conditions(t, cs.x, owner, trial, threshold, first)
                met = int(ok[i].sum()) + (int(ok[i - 1, 2]) if i else 0)
                sep = _separation(arrays, [top])
                key = (float(sep >= threshold - 1e-9), float(met), sep,
                       -abs(float(t[top] - t[top - 1])), -float(xs))
                if best is None or key > best[0]:
                    best = (key, float(xs), arrays[top])
            assert best is not None
            offsets[i] = best[1]
            arrays[top] = best[2]
    return offsets, _separation(arrays, list(range(len(arrays))))


def initial_leftover_schedule(m: CitySchedule, ability: NDArray[np.bool_],
                              owner: NDArray[np.int64], start_x: NDArray[np.float64],
                              threshold: float, first: NDArray[np.bool_] | None = None
                              ) -> tuple[list[list[int]], LeftoverStats]:
    """Seed B §3.3.1: per robot, its cities in service order (see module docstring).

    ``start_x[2i + 1]`` (ft) is the nominal offset location of pair i, a candidate for x_s,i;
    ``start_x[2i]`` is not used (r_b,i starts at the start of its extended partition). With an
    odd number of robots the cities are sequenced by ``axial_sequences`` and repaired.
    ``first`` (``Cities.extended``) marks each robot's extended part where the cities give it.
    """
    n_robots = len(start_x)
    stats = LeftoverStats()
    cs = m.cities
    if len(cs) == 0:
        return [[] for _ in range(n_robots)], stats
    if n_robots % 2:
        seqs = axial_sequences(cs.x, cs.y, owner, start_x)
    else:
        offsets, sep = choose_offsets(m, owner, start_x, threshold, first)
        seqs = extended_part_sequences(cs.x, cs.y, owner, offsets, first)
        ok = offset_conditions(cs.service_time, cs.x, owner, offsets, threshold, first)
        stats.offsets = tuple(float(v) for v in offsets)
        stats.conditions = (int(ok[:, 0].sum()), int(ok[:, 1].sum()), int(ok[:-1, 2].sum()))
        stats.min_separation = sep
        stats.extended_time = tuple(float(v) for v in
                                    extended_times(cs.service_time, cs.x, owner, offsets, first))
        if sep >= threshold - 1e-9:
            return seqs, stats
    stats.fallback = 1
    repaired = _repair(m, ability, seqs, threshold, stats)
    if stats.unsafe:  # the repair's last resort left conflicts: keep the fewer (module)
        left = len(conflicting_cities(m, seqs, threshold))
        if left < stats.unsafe:
            stats.unsafe, stats.kept_order = left, 1
            return seqs, stats
    return repaired, stats


def conflicting_cities(m: CitySchedule, seqs: list[list[int]], threshold: float) -> list[int]:
    """The later-starting city of every pair of back-to-back intervals of two robots that come
    closer than ``threshold`` (ft), in order of start."""
    rows = [(k, s, e, x, y, r, c) for k, seq in enumerate(seqs)
            for s, e, x, y, r, c in zip(*sequence_arrays(m, seq, float(m.t0[k])), seq,
                                        strict=True)]
    a = np.array([row[:6] for row in rows]).reshape(-1, 6)
    late: dict[int, float] = {}
    for i, (k, s, e, x, y, r, c) in enumerate(rows):
        other = (a[:, 0] != k) & (a[:, 1] < e - OVERLAP_EPS) & (s < a[:, 2] - OVERLAP_EPS) \
            & (a[:, 1] <= s)
        other[i] = False
        d = np.hypot(a[other, 3] - x, a[other, 4] - y) - a[other, 5] - r
        if len(d) and d.min() < threshold - 1e-9:
            late[int(c)] = float(s)
    return sorted(late, key=lambda c: (late[c], c))


def _conflict_free(c: int, t: float, k: int, m: CitySchedule, com: NDArray[np.float64],
                   n_com: int, threshold: float) -> bool:
    """City ``c`` served by robot ``k`` over [t, t + t_c) keeps ``threshold`` from every
    committed interval of the other robots (rows of ``com``: robot, start, end, x, y, radius)."""
    cs = m.cities
    rows = com[:n_com]
    end = t + float(cs.service_time[c])
    near = (rows[:, 0] != k) & (rows[:, 1] < end - OVERLAP_EPS) & (t < rows[:, 2] - OVERLAP_EPS)
    if not near.any():
        return True
    d = (np.hypot(rows[near, 3] - cs.x[c], rows[near, 4] - cs.y[c]) - rows[near, 5]
         - cs.radius[c])
    return bool(d.min() >= threshold - 1e-9)


def _repair(m: CitySchedule, ability: NDArray[np.bool_], order: list[list[int]],
            threshold: float, stats: LeftoverStats) -> list[list[int]]:
    """List-scheduling repair of the module docstring: identical to ``order`` when that is
    conflict free, otherwise the first city of a robot's order that keeps separation."""
    n_robots = len(order)
    cs = m.cities
    pending = [list(o) for o in order]
    hops = dict.fromkeys((c for o in order for c in o), 0)
    seqs: list[list[int]] = [[] for _ in range(n_robots)]
    free = np.asarray(m.t0, dtype=float).copy()
    com = np.empty((len(hops), 6))
    n_com = 0
    unsafe: list[int] = []
    while any(pending):
        k = min((r for r in range(n_robots) if pending[r]), key=lambda r: (free[r], r))
        t = float(free[k])
        pick = next((i for i, c in enumerate(pending[k])
                     if _conflict_free(c, t, k, m, com, n_com, threshold)), None)
        if pick is not None:
            c = pending[k].pop(pick)
            if pick == 0:
                stats.appended += 1
            else:
                stats.inserted += 1
        else:
            stolen = next(((j, i) for j in range(n_robots) if j != k
                           for i, c in enumerate(pending[j]) if ability[k, c]
                           and _conflict_free(c, t, k, m, com, n_com, threshold)), None)
            if stolen is not None:
                c = pending[stolen[0]].pop(stolen[1])
                stats.reassigned += 1
            else:
                c = pending[k].pop(0)
                later = [j for j in range(n_robots) if j != k and ability[j, c]
                         and (free[j] > t or (free[j] == t and pending[j]))]
                if later and hops[c] < 2 * n_robots:  # to the able robot that is free last
                    j = max(later, key=lambda r: (free[r], -r))
                    pending[j].append(c)
                    hops[c] += 1
                    stats.reassigned += 1
                    continue
                done = [j for j in range(n_robots) if j != k and ability[j, c] and not pending[j]
                        and _conflict_free(c, float(free[j]), j, m, com, n_com, threshold)]
                if done:  # a robot that has finished can still take it safely
                    k = min(done, key=lambda r: (free[r], r))
                    t = float(free[k])
                    stats.reassigned += 1
                else:
                    unsafe.append(c)
        com[n_com] = (k, t, t + cs.service_time[c], cs.x[c], cs.y[c], cs.radius[c])
        n_com += 1
        seqs[k].append(c)
        free[k] = t + cs.service_time[c]
    for _ in range(N_SEARCH_PASSES):  # last resort: Alg. 1's placement rule for what is left
        if not unsafe:
            break
        for c in unsafe:
            owner = next(k for k, s in enumerate(seqs) if c in s)
            seqs[owner].remove(c)
            options = [(best_placement(m, seqs, k, c, owner), k) for k in range(n_robots)
                       if ability[k, c]] or [((-math.inf, len(seqs[owner])), owner)]
            _, l_best, k_best = max(((w, pos, k) for (w, pos), k in options),
                                    key=lambda o: (o[0], o[2] == owner, -o[2]))
            seqs[k_best].insert(l_best, c)
            stats.reassigned += k_best != owner
        unsafe = conflicting_cities(m, seqs, threshold)
    stats.unsafe = len(unsafe)
    return seqs
