"""The market-based leftover optimiser, seed B Algorithm 1 (§3.3.2) with §3.3.3's distances.

Robot r_i's utility is u_i = t_i / sum t (its share of the leftover work), the price of a city
c_j it holds is p_ij = t_j / max t (other cities: -inf), and its margin is m_ij = beta u_i + p_ij.
The most motivated seller (max margin) offers the city; candidate buyers are the other robots
able to reach it that pass the margin test (below), ranked by the drop in the spread of
utilities, Delta_k = sigma(U) - sigma(U^p). The best buyer tries every placement of the city in
its schedule and keeps the one of maximum minimum separation w_l; the sale happens if that
separation passes the clearance test (below), otherwise the next buyer is tried, then the next
highest margin (line 29 steps m* down to it), until a sale or the stopping rule of line 32
(m* - p_i*j* <= mu(U)). ``market_optimise`` repeats Algorithm 1 until no sale is made.

The margin test (``Market.margin_test``, seed B §3.3.2, Alg. 1 lines 12-14), by name:

- ``"buyer"`` (default): "each candidate buyer is then checked to see if the maximum margin
  value resulting from proposed transaction, m*^p, is greater than the current m*, and is
  disqualified ... if m*^p > m*": m*^p is the buyer's margin after the purchase,
  max_j m^p_kj = beta u^p_k + max_j p_kj, and the buyer stays a candidate if m*^p < m*
  (line 14). With m* stepped down at line 29, a buyer of a lower offer is held to that offer's
  margin.
- ``"schedule"``: the reading this module had before issue 25: m*^p is the largest margin of
  the whole proposed schedule. Any offer after the first (line 29) then fails, since the most
  loaded robot's margin stays above it.

The clearance test of a placement (``Market.clearance``), by name:

- ``"alpha-d-ee"`` (default): Alg. 1 line 22, a sale needs w* > alpha d_ee (``threshold``),
  w measured between the cities' hole extents (``CitySet.radius``), as the separation
  checker does;
- ``"d-ee"``: §3.3.3, "collision is then detected if w_l < 0 (since the end effector radius is
  already in the cities' collision-free radius)": with radii d_ee / 2 + extent, w_l >= 0 is
  w >= d_ee between the extents (``d_ee``). A sale may then bring two robots closer than
  alpha d_ee; the execution-time wait gaps after the market (planners/scheduling/
  deconflict.py) keep alpha d_ee in the schedule.

The placement rule (l* = argmax_l w_l) is the same under both.

DECISION, measured with ``assemblyzoo bench two-stage --cases 100 --alternatives`` (5 COAs x
100, ch4-1, seed 0; two-stage mean +- std / min, market sales per case; thesis Table 3.2
98.5 +- 0.92 / 93.1): middle spar, buyer 98.40 +- 0.88 / 94.78, 1.43 sales; schedule
98.18 +- 0.99 / 93.30, 0.88; buyer with d-ee 98.31 +- 0.98 / 93.15, 1.49 (spanwise band:
98.26 / 97.76 / 98.01 %, 3.14 / 1.35 / 3.02 sales). Summed over Table 3.2's six figures the
three middle-spar readings are within the seed-to-seed spread of each other (seeds 0-2:
11.9, 11.5, 11.5 points, each +- 0.6, the difference all in the two-stage minimum, one case
of 500); the two-stage mean, the stable figure, is closest with the buyer's test and alpha d_ee
(98.40 / 98.43 / 98.44 % over the seeds, against 98.18-98.22 and 98.31-98.37 %), which is
also Alg. 1 as written: the defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_placement import best_placement
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.readings import (
    CLEARANCES,
    MARGIN_TESTS,
    check_market_readings,
)

__all__ = ["CLEARANCES", "MARGIN_TESTS", "Market", "MarketStats", "market_optimise",
           "sell_one"]



@dataclass(frozen=True, slots=True)
class Market:
    """A leftover market: cities, who can reach them, when each robot's schedule starts."""

    cities: CitySet  # the n_c cities offered (Alg. 1 reads no tool)
    ability: NDArray[np.bool_]  # (R, n_c) a_kj
    t0: NDArray[np.float64]  # (R,) s, start of each robot's leftover schedule
    beta: float = 20.0
    threshold: float = 3.0  # alpha d_ee (ft)
    margin_test: str = "buyer"  # one of MARGIN_TESTS (module docstring)
    clearance: str = "alpha-d-ee"  # one of CLEARANCES (module docstring)
    d_ee: float = 2.0  # ft, end-effector diameter (the "d-ee" clearance)

    def __post_init__(self) -> None:
        check_market_readings(self.margin_test, self.clearance)

    @property
    def sale_clearance(self) -> float:
        """ft: the least w* of a sale, alpha d_ee (Alg. 1 line 22) or d_ee (§3.3.3)."""
        return self.threshold if self.clearance == "alpha-d-ee" else self.d_ee


@dataclass(slots=True)
class MarketStats:
    """Work counted by the optimiser (docs/architecture.md#work-counts-and-budgets)."""

    calls: int = 0  # runs of Algorithm 1
    sales: int = 0
    margins_tried: int = 0  # (seller, city) offers considered
    buyers_checked: int = 0  # candidate buyers evaluated (lines 7-15)
    placements_checked: int = 0  # placements l whose w_l was computed
    capped: bool = False  # stopped by max_sales rather than by Algorithm 1


def utilities(market: Market, seqs: list[list[int]]) -> NDArray[np.float64]:
    """U = [u_1 .. u_2m], u_i = t_i / sum t (§3.3.2)."""
    return _shares([_work(market, s) for s in seqs])


def _work(market: Market, seq: list[int]) -> float:
    """t_i: the service time of one robot's cities (s): numpy's sum of the sequence (never a
    running total, so a trial's U is ``utilities`` of the trial to the bit)."""
    return market.cities.service_time[seq].sum() if seq else 0.0


def _shares(work: list[float]) -> NDArray[np.float64]:
    """``utilities`` from each robot's t_i."""
    t = np.array(work)
    total = t.sum()
    return t / total if total > 0 else t


def max_margin(market: Market, seqs: list[list[int]], u: NDArray[np.float64]) -> float:
    """max_ij m_ij = max_i (beta u_i + max_{j in S_i} p_ij)."""
    pmax = market.cities.service_time.max()
    best = -math.inf
    for i, s in enumerate(seqs):
        if s:
            best = max(best, market.beta * u[i] + market.cities.service_time[s].max() / pmax)
    return best


def buyer_margin(market: Market, seqs: list[list[int]], u: NDArray[np.float64], k: int
                 ) -> float:
    """m*^p of buyer k (§3.3.2): beta u_k + max_{j in S_k} p_kj, -inf for an empty S_k."""
    if not seqs[k]:
        return -math.inf
    return float(market.beta * u[k] + market.cities.service_time[seqs[k]].max()
                 / market.cities.service_time.max())


def passes_margin_test(market: Market, trial: list[list[int]], u_p: NDArray[np.float64],
                       k: int, m_star: float) -> bool:
    """Alg. 1 lines 13-14 under ``market.margin_test``: m*^p < m* (module docstring)."""
    if market.margin_test == "buyer":
        return buyer_margin(market, trial, u_p, k) < m_star
    return max_margin(market, trial, u_p) < m_star


def ranked_margins(market: Market, seqs: list[list[int]], u: NDArray[np.float64]
                   ) -> list[tuple[float, int, int]]:
    """All finite margins (m_ij, i, j), highest first; ties by robot then city index."""
    pmax = market.cities.service_time.max()
    out = [(market.beta * u[i] + market.cities.service_time[j] / pmax, i, j)
           for i, s in enumerate(seqs) for j in s]
    out.sort(key=lambda e: (-e[0], e[1], e[2]))
    return out


def sell_one(market: Market, seqs: list[list[int]], stats: MarketStats
             ) -> tuple[list[list[int]], bool]:
    """One run of seed B Algorithm 1 (§3.3.2): the new schedule and whether a city was sold."""
    stats.calls += 1
    if len(market.cities) == 0:
        return seqs, False
    work = [_work(market, s) for s in seqs]  # a trial changes only the seller's and buyer's
    u = _shares(work)
    sigma, mu = float(np.std(u)), float(np.mean(u))
    pmax = market.cities.service_time.max()
    margins = ranked_margins(market, seqs, u)
    for rank, (m_star, i_star, j_star) in enumerate(margins):
        if rank > 0 and m_star - market.cities.service_time[j_star] / pmax <= mu:
            break  # line 32: the sale is not useful
        stats.margins_tried += 1
        buyers = [k for k in range(len(seqs)) if k != i_star and market.ability[k, j_star]]
        if not buyers:
            continue  # no candidate buyer: the next margin (line 29)
        without = [c for c in seqs[i_star] if c != j_star]
        work_without = _work(market, without)
        deltas: dict[int, float] = {}
        for k in buyers:
            stats.buyers_checked += 1
            trial = [list(s) for s in seqs]
            trial[i_star] = without
            trial[k] = seqs[k] + [j_star]
            trial_work = list(work)
            trial_work[i_star], trial_work[k] = work_without, _work(market, trial[k])
            u_p = _shares(trial_work)  # = utilities(market, trial)
            if passes_margin_test(market, trial, u_p, k, m_star):
                deltas[k] = sigma - float(np.std(u_p))
        while deltas:
            k_star = max(deltas, key=lambda k: (deltas[k], -k))
            trial = [list(s) for s in seqs]
            trial[i_star] = without
            w_star, l_star = best_placement(market, trial, k_star, j_star, i_star)
            stats.placements_checked += len(trial[k_star]) + 1
            if w_star >= market.sale_clearance:
                trial[k_star] = seqs[k_star][:l_star] + [j_star] + seqs[k_star][l_star:]
                stats.sales += 1
                return trial, True
            del deltas[k_star]
    return seqs, False


def market_optimise(market: Market, seqs: list[list[int]], max_sales: int | None = None
                    ) -> tuple[list[list[int]], MarketStats]:
    """Repeat Algorithm 1 until no sale (or ``max_sales``, default 20 per city)."""
    stats = MarketStats()
    limit = 20 * max(1, len(market.cities)) if max_sales is None else max_sales
    current = [list(s) for s in seqs]
    while True:
        if stats.sales >= limit:
            stats.capped = True
            break
        current, sold = sell_one(market, current, stats)
        if not sold:
            break
    return current, stats
