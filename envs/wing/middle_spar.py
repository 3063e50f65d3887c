"""The middle spar as the leftover stage's re-balancing region (seed B Fig. 3.8, §3.3.1).

Fig. 3.8: "The middle spar ... offers regions where all the robots are able to service tasks in
the workload re-balancing stage". §3.3.1 extends "the l_t,i part of r_b,i's partition, and the
l*_t,i part of r_t,i['s] partition" over an overlap region of width w > alpha d_ee: here a
chordwise band between the two robots of pair i, around the middle spar, whose holes are
relegated from the nominal schedule (``relegation="middle-spar"`` of ``two_stage.PlanParams``).

The pieces, each a function of this module:

- relegation (``middle_spar_relegation``): ``overlap_fraction`` of the middle spar's holes
  (default all of them) that both robots of their pair reach (condition (i)), the pair being
  the one of the fair partitions whose axial range holds the hole (``band_pairs``);
- nominal partitions of the holes left (``sides_in_reach``, ``rebalance_cuts``): without the
  middle spar the whole COA's side split no longer gives the two sides equal work slice by
  slice, and the equal-time axial cut of a side can fall on a rib the next robot cannot reach
  (COA 3: rib06, x = 10 ft, beyond r_b,2's reach above y = 3.6 ft);
- leftover cities (``band_cities``): the relegated holes as blocks of one spar bay (a spar
  section between two ribs, seed B §3.4), each split evenly into at most ``max_city_holes``
  (19 holes: 10 + 9); the band of a case is those blocks and the skipped cities whose centroid
  lies within ``band_width`` / 2 of the middle spar and that both robots of their pair reach;
  the band cities in axial order are each robot's extended part (``Cities.extended``, serviced
  first, planners/scheduling/leftover.py), given to the robots by ``band_split``:
  ``"equal-time"`` (default, condition (iii) t_b,i = t*_t,i: each pair's band cut where its
  service time is halved, ``equal_time_owners``), ``"pairs"`` (the pair boundary moved to
  balance the two pairs' leftover work, then (iii) in each pair) or ``"balanced"`` (the band
  cut into one piece per robot, r_b,1, r_t,1, r_b,2, .., that minimises the largest leftover
  load: the fair partitioning of the leftovers, ``balanced_owners``).

DECISIONS, measured with ``assemblyzoo bench two-stage --cases 100 [--band-split S]
[--band-width W] [--seed N]`` (5 COAs x 100, ch4-1; two-stage mean +- std / min, no
optimisation, greedy mean +- std / min, %; "dist": the summed |ours - thesis| over Table 3.2's
six figures, thesis 98.5 +- 0.92 / 93.1 and greedy 85.0 +- 4.27 / 72.4; §3.4.2: no optimisation
about 96). The rule (docs/decisions.md#wing-cell): the smallest dist, averaged over seeds 0-2
where one seed does not settle it; a difference within its seed-to-seed error is a tie, which
the thesis's text breaks, then the smaller change.

- ``band_split`` (seed 0): equal-time 98.40 +- 0.88 / 94.78, 97.18, 88.77 +- 3.42 / 78.3,
  dist 12.35; pairs 98.59 +- 0.73 / 95.97, 97.77, 89.03 +- 3.49 / 78.6, dist 14.13; balanced
  98.69 +- 0.76 / 94.97, 98.38, 89.37 +- 3.59 / 78.3, dist 13.16. Equal-time is closest and is
  §3.3.1's condition (iii) as written; it leaves the market the thesis's role (+1.2 points over
  no optimisation, thesis about +2.5; balanced: +0.3).
- ``band_width`` (equal-time; dist over seeds 0 / 1 / 2): 0 ft 98.31 +- 0.92 / 93.59, dist
  9.97; 3 ft 98.39 / 94.78, 12.18; 4 ft 98.40 +- 0.88 / 94.78, 12.35 / 11.22 / 12.14 (mean
  11.90); 5 ft 98.42 +- 0.86 / 93.63, 10.13 / 11.22 / 12.82 (11.39); 6 ft 98.44 +- 0.84 /
  93.63, 11.52 / 13.25 / 12.69 (12.49). §3.3.1 asks w > alpha d_ee = 3 ft, which rules out 0
  and 3 ft; 4 and 5 ft tie (0.5 +- 0.9 points apart, the greedy's minimum making the
  difference), and 4 ft is the narrower band. The §3.3.1 sequencing then keeps alpha d_ee as
  written in 85 % of the cases (70 % at 0 ft).
- City blocks: the relegated band cut evenly into <= 16 holes along each piece gave 30.2
  cities of 11.9 holes per case and a two-stage mean of 98.17-98.20 % (seeds 0-2), per spar
  bay 39.2 cities of 9.2 holes and 98.40-98.44 %. Per bay is closer to the thesis's cities
  (§3.4.1: about 45 of 2 to 16 holes; §3.4.2: 40 cities for 400 holes) and to its two-stage
  figures; the greedy is the one closer with the long blocks (87.4-87.6 %, dist 10.4 against
  11.9), and the greedy does not choose the two-stage method's settings. A bay at the pair
  boundary can hold holes of both pairs (0.6 cities per case); it goes with its first hole's
  pair, whose robots reach it (all four reach the spar from x = 11.1 to 16.1 ft; checked over
  the 500 cases). Cut per pair as well: 39.6 cities, 98.31 +- 0.90 / 93.96 %.
- Nominal sides and cuts: the whole COA's side split without the middle spar left partitions
  77 to 802 s apart (COA 5, COA 3); these sides and cuts give 10 to 27 s in every COA, within a
  hole's time of Assumption 1's equal partitions. With nothing relegated the cuts are not
  moved and the sides are partition.side_split's wherever its sides are in reach (every COA),
  so such a plan equals the spanwise band's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.envs.wing.types import WingCell
from assemblyzoo.planners.scheduling.partition import side_split
from assemblyzoo.planners.scheduling.readings import BAND_SPLITS

__all__ = ["BAND_SPLITS", "band_blocks", "band_owners", "in_band", "middle_spar_relegation",
           "pair_boundaries", "plan_band_owners", "rebalance_cuts", "sides_in_reach"]

#: element names of the middle spar begin so ("middle_b01" ..; geometry.element_names)
BAND_SPAR = "middle"
#: bisection steps of ``balanced_owners`` (to 2^-40 of the work)
N_BISECT = 40
#: how ``middle_spar_relegation`` picks ``fraction`` of the candidate holes
Pick = Callable[[WingCell, NDArray[np.int64], float], NDArray[np.int64]]


def pair_boundaries(cell: WingCell, labels: NDArray[np.int64]) -> NDArray[np.float64]:
    """x (ft) of the boundary between consecutive robot pairs, averaged over both sides."""
    out = []
    for i in range(cell.n_pairs - 1):
        cuts = [0.5 * (cell.x[labels == 2 * i + s].max() + cell.x[labels == 2 * i + 2 + s].min())
                for s in (0, 1)]
        out.append(float(np.mean(cuts)))
    return np.array(out)


def band_pairs(cell: WingCell, whole: NDArray[np.int64], ability: NDArray[np.bool_]
               ) -> NDArray[np.int64]:
    """(n,) pair whose extended partitions hold each hole of the middle spar, -1 elsewhere:
    the pair of the fair partitions ``whole`` whose axial range holds it, or else a
    neighbouring pair, whose two robots both reach it (seed B §3.3.1 condition (i)); -1 where
    no pair does."""
    on_name = np.array([n.startswith(BAND_SPAR) for n in cell.element_names], dtype=bool)
    out = np.full(cell.n_holes, -1, dtype=np.int64)
    on_spar = on_name[cell.element] if len(on_name) else np.zeros(cell.n_holes, bool)
    idx = np.flatnonzero(on_spar)
    home = np.searchsorted(pair_boundaries(cell, whole), cell.x[idx], side="right")
    for h, p in zip(idx, home, strict=True):
        for q in (p, p - 1, p + 1):
            if 0 <= q < cell.n_pairs and ability[2 * q, h] and ability[2 * q + 1, h]:
                out[h] = q
                break
    return out


def middle_spar_relegation(cell: WingCell, whole: NDArray[np.int64], ability: NDArray[np.bool_],
                           fraction: float, pick: Pick) -> NDArray[np.bool_]:
    """(n,) relegated: ``fraction`` of the middle spar's holes that both robots of their pair
    reach (``band_pairs``), as ``pick(cell, holes, fraction)`` chooses them (evenly spaced
    blocks, ``two_stage``)."""
    idx = np.flatnonzero(band_pairs(cell, whole, ability) >= 0)
    relegated = np.zeros(cell.n_holes, dtype=bool)
    relegated[pick(cell, idx, fraction)] = True
    return relegated


def plan_band_owners(cell: WingCell, whole: NDArray[np.int64], ability: NDArray[np.bool_],
                     relegated: NDArray[np.bool_], start_x: NDArray[np.float64]
                     ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The failure-free extended parts of the relegated holes: each pair's cut where their
    service time is halved (condition (iii)), r_b,i before it, r_t,i from it on. Returns the
    owner of every hole (-1 off the band) and x_s,i per pair (``start_x[2i + 1]`` where the
    pair has no relegated hole)."""
    out = np.full(cell.n_holes, -1, dtype=np.int64)
    cut = np.array([start_x[2 * i + 1] for i in range(cell.n_pairs)], dtype=float)
    pair = band_pairs(cell, whole, ability)
    for i in range(cell.n_pairs):
        idx = np.flatnonzero(relegated & (pair == i))
        if len(idx) == 0:
            continue
        idx = idx[np.lexsort((cell.y[idx], cell.x[idx]))]
        k = _half(cell.service_time[idx])
        out[idx] = 2 * i + 1
        out[idx[:k]] = 2 * i
        cut[i] = float(cell.x[idx[min(k, len(idx) - 1)]])
    return out, cut


def _half(t: NDArray[np.float64]) -> int:
    """k such that t[:k] holds as near half of sum(t) as one item allows (0 if empty)."""
    if len(t) == 0:
        return 0
    cum = np.r_[0.0, np.cumsum(t)]
    return int(np.argmin(np.abs(cum - 0.5 * cum[-1])))


def sides_in_reach(cell: WingCell, keep: NDArray[np.int64], ability: NDArray[np.bool_],
                   bin_width: float) -> NDArray[np.bool_]:
    """(len(keep),) bottom side of the holes ``keep``, split as ``partition.side_split`` does
    (slice by slice along x, the lowest holes of a slice to the bottom side, the running
    bottom-minus-top time as close to 0 as a hole allows: seed B Assumptions 2-3) with each
    slice's cut kept where each hole's side reaches it; a hole no cut can give a side that
    reaches it is moved across afterwards."""
    x, y, t = cell.x[keep], cell.y[keep], cell.service_time[keep]
    if len(x) == 0:
        return side_split(x, y, t, bin_width)
    reach_b = np.asarray(ability[0::2][:, keep].any(axis=0), dtype=bool)
    reach_t = np.asarray(ability[1::2][:, keep].any(axis=0), dtype=bool)
    bottom = np.zeros(len(keep), dtype=bool)
    bins = np.floor((x - x.min()) / bin_width).astype(np.int64)
    order = np.lexsort((y, bins))
    starts = np.flatnonzero(np.r_[True, bins[order][1:] != bins[order][:-1]])
    imbalance = 0.0  # bottom time - top time so far
    for s, e in zip(starts, np.r_[starts[1:], len(order)], strict=True):
        idx = order[s:e]
        k = _slice_cut(t[idx], ~reach_t[idx], ~reach_b[idx], imbalance)
        bottom[idx[:k]] = True
        imbalance += 2.0 * float(t[idx[:k]].sum()) - float(t[idx].sum())
    bottom[bottom & ~reach_b & reach_t] = False
    bottom[~bottom & ~reach_t & reach_b] = True
    return bottom


def _slice_cut(t: NDArray[np.float64], must_bottom: NDArray[np.bool_],
               must_top: NDArray[np.bool_], imbalance: float) -> int:
    """How many of a slice's holes (lowest first) go to the bottom side: the running imbalance
    nearest 0, among the cuts that give every ``must_bottom`` hole to the bottom and every
    ``must_top`` hole to the top (all cuts if none does)."""
    cum = np.r_[0.0, np.cumsum(t)]
    ks = np.arange(len(t) + 1)
    lo = int(np.flatnonzero(must_bottom).max()) + 1 if must_bottom.any() else 0
    hi = int(np.flatnonzero(must_top).min()) if must_top.any() else len(t)
    if lo <= hi:
        ks = ks[lo:hi + 1]
    target = (cum[-1] - imbalance) / 2.0
    return int(ks[np.argmin(np.abs(cum[ks] - target))])


def rebalance_cuts(cell: WingCell, keep: NDArray[np.int64], labels: NDArray[np.int64],
                   ability: NDArray[np.bool_]) -> NDArray[np.int64]:
    """``labels`` (of the holes ``keep``) with the axial cut between the robots of one side of
    consecutive pairs moved hole by hole, from the bigger partition's slice at the cut (the
    smaller robot's nearest hole first) to the smaller robot where it reaches the hole, while
    the two partitions' difference shrinks (seed B Assumption 1: equal-time partitions)."""
    labels = labels.copy()
    for side in (0, 1):
        for i in range(cell.n_pairs - 1):
            for _ in range(len(keep)):
                if not _move_one(cell, keep, labels, ability, 2 * i + side, 2 * i + 2 + side):
                    break
    return labels


def _move_one(cell: WingCell, keep: NDArray[np.int64], labels: NDArray[np.int64],
              ability: NDArray[np.bool_], lo: int, hi: int) -> bool:
    """One step of ``rebalance_cuts`` between robots ``lo`` and ``hi`` (in place); False when
    no move shrinks their difference."""
    t = cell.service_time[keep]
    gap = float(t[labels == lo].sum() - t[labels == hi].sum())
    big, small = (lo, hi) if gap > 0 else (hi, lo)
    cand = np.flatnonzero((labels == big) & ability[small, keep])
    if len(cand) == 0:
        return False
    x = cell.x[keep]
    edge = x[cand].max() if big == lo else x[cand].min()
    cand = cand[np.abs(x[cand] - edge) < 1e-9]
    base = cell.robots[small].base
    h = int(cand[np.argmin(np.hypot(x[cand] - base[0], cell.y[keep][cand] - base[1]))])
    if abs(abs(gap) - 2.0 * t[h]) >= abs(gap):
        return False
    labels[h] = small
    return True


def band_blocks(cell: WingCell, relegated: NDArray[np.bool_], max_holes: int
                ) -> list[NDArray[np.int64]]:
    """The relegated holes as cities' hole groups in axial order: one spar bay each, split
    evenly into at most ``max_holes`` holes (module docstring)."""
    rel = np.flatnonzero(relegated)
    rel = rel[np.lexsort((cell.y[rel], cell.x[rel]))]
    blocks: list[NDArray[np.int64]] = []
    for e in np.unique(cell.element[rel]):
        mine = rel[cell.element[rel] == e]
        blocks += np.array_split(mine, -(-len(mine) // max_holes))
    blocks.sort(key=lambda b: (float(cell.x[b].min()), float(cell.y[b].min())))
    return blocks


def band_line(cell: WingCell, relegated: NDArray[np.bool_], x: NDArray[np.float64]
              ) -> NDArray[np.float64]:
    """y (ft) of the relegated middle spar at each ``x`` (interpolated; NaN without one)."""
    rel = np.flatnonzero(relegated)
    if len(rel) == 0:
        return np.full(len(x), np.nan)
    o = np.argsort(cell.x[rel], kind="stable")
    return np.interp(x, cell.x[rel][o], cell.y[rel][o])


def in_band(cell: WingCell, relegated: NDArray[np.bool_], cities: Cities,
            from_band: NDArray[np.bool_], able: NDArray[np.bool_], width: float
            ) -> NDArray[np.bool_]:
    """(n_c,) the band of a case: the cities of relegated holes (``from_band``) and the
    skipped ones whose centroid lies within ``width`` / 2 ft of the middle spar and that both
    robots of their owner's pair reach."""
    pair = cities.owner // 2
    c = np.arange(len(pair))
    near = np.abs(cities.sites.y - band_line(cell, relegated, cities.sites.x)) <= width / 2
    return from_band | (near & able[2 * pair, c] & able[2 * pair + 1, c])


def _fill(limit: float, base: NDArray[np.float64], t: NDArray[np.float64],
          able: NDArray[np.bool_]) -> NDArray[np.int64] | None:
    """Owners of the band cities (axial order) as consecutive pieces in robot order, each
    robot's base load plus its piece at most ``limit`` (s), every piece in its robot's reach;
    None if there is none (each robot taking as much as fits is optimal for a fixed order)."""
    out = np.empty(len(t), dtype=np.int64)
    load = base.astype(float).copy()
    k = 0
    for c in range(len(t)):
        while k < len(base) and (not able[k, c] or load[k] + t[c] > limit + 1e-9):
            k += 1
        if k == len(base):
            return None
        out[c] = k
        load[k] += t[c]
    return out


def balanced_owners(base: NDArray[np.float64], t: NDArray[np.float64],
                    able: NDArray[np.bool_]) -> NDArray[np.int64] | None:
    """The band cities (axial order, service times ``t``) cut into consecutive pieces in the
    order of ``base`` (each robot's, or pair's, other leftover work, s), the cuts minimising the
    largest load, by bisection on it; None if no cut keeps every piece in reach."""
    if len(t) == 0:
        return np.empty(0, dtype=np.int64)
    lo, hi = float(base.max()), float(base.sum() + t.sum())
    if _fill(hi, base, t, able) is None:
        return None
    for _ in range(N_BISECT):
        mid = 0.5 * (lo + hi)
        if _fill(mid, base, t, able) is None:
            lo = mid
        else:
            hi = mid
    return _fill(hi, base, t, able)


def equal_time_owners(pair: NDArray[np.int64], t: NDArray[np.float64], n_pairs: int
                      ) -> NDArray[np.int64]:
    """Condition (iii), t_b,i = t*_t,i: the band cities (axial order) of each pair cut where
    their service time is halved, the first part to r_b,i, the rest to r_t,i."""
    out = np.empty(len(t), dtype=np.int64)
    for i in range(n_pairs):
        mine = np.flatnonzero(pair == i)
        out[mine] = 2 * i + 1
        out[mine[:_half(t[mine])]] = 2 * i
    return out


def band_owners(cell: WingCell, plan_pair: NDArray[np.int64], cities: Cities,
                band: NDArray[np.bool_], able: NDArray[np.bool_], split: str
                ) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
    """(band cities in axial order, their owners) under ``split`` (module docstring); None if
    no cut keeps the pieces in reach. ``plan_pair`` is each city's pair in the nominal plan
    (its extended partition's)."""
    idx = np.flatnonzero(band)
    sites = cities.sites
    idx = idx[np.lexsort((sites.y[idx], sites.x[idx]))]
    t = sites.service_time[idx]
    base = np.zeros(cell.n_robots)
    np.add.at(base, cities.owner[~band], sites.service_time[~band])
    if split == "balanced":
        got = balanced_owners(base, t, able[:, idx])
    elif split == "pairs":
        both = able[0::2][:, idx] & able[1::2][:, idx]
        pair = balanced_owners(base[0::2] + base[1::2], t, both)
        got = None if pair is None else equal_time_owners(pair, t, cell.n_pairs)
    else:
        got = equal_time_owners(plan_pair[idx], t, cell.n_pairs)
    return None if got is None else (idx, got)
