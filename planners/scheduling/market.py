"""The market-based leftover optimiser, seed B Algorithm 1 (§3.3.2) with §3.3.3's distances.

Robot r_i's utility is u_i = t_i / sum t (its share of the leftover work), the price of a city
c_j it holds is p_ij = t_j / max t (other cities: -inf), and its margin is m_ij = beta u_i + p_ij.
The most motivated seller (max margin) offers the city; candidate buyers are the other robots
able to reach it whose purchase lowers the maximum margin (m*^p < m*), ranked by the drop in
the spread of utilities, Delta_k = sigma(U) - sigma(U^p). The best buyer tries every placement
of the city in its schedule and keeps the one of maximum minimum separation w_l; the sale
happens if that separation is at least alpha d_ee, otherwise the next buyer is tried, then the
next highest margin, until a sale or the stopping rule of line 32 (m* - p_i*j* <= mu(U)).
``market_optimise`` repeats Algorithm 1 until no sale is made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_placement import best_placement


@dataclass(frozen=True, slots=True)
class Market:
    """A leftover market: cities, who can reach them, when each robot's schedule starts."""

    service_time: NDArray[np.float64]  # (n_c,) s
    x: NDArray[np.float64]  # (n_c,) ft
    y: NDArray[np.float64]  # (n_c,) ft
    radius: NDArray[np.float64]  # (n_c,) ft
    ability: NDArray[np.bool_]  # (R, n_c) a_kj
    t0: NDArray[np.float64]  # (R,) s, start of each robot's leftover schedule
    beta: float = 20.0
    threshold: float = 3.0  # alpha d_ee (ft)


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
    t = np.array([market.service_time[s].sum() if s else 0.0 for s in seqs])
    total = t.sum()
    return t / total if total > 0 else t


def max_margin(market: Market, seqs: list[list[int]], u: NDArray[np.float64]) -> float:
    """max_ij m_ij = max_i (beta u_i + max_{j in S_i} p_ij)."""
    pmax = market.service_time.max()
    best = -math.inf
    for i, s in enumerate(seqs):
        if s:
            best = max(best, market.beta * u[i] + market.service_time[s].max() / pmax)
    return best


def ranked_margins(market: Market, seqs: list[list[int]], u: NDArray[np.float64]
                   ) -> list[tuple[float, int, int]]:
    """All finite margins (m_ij, i, j), highest first; ties by robot then city index."""
    pmax = market.service_time.max()
    out = [(market.beta * u[i] + market.service_time[j] / pmax, i, j)
           for i, s in enumerate(seqs) for j in s]
    out.sort(key=lambda e: (-e[0], e[1], e[2]))
    return out


def sell_one(market: Market, seqs: list[list[int]], stats: MarketStats
             ) -> tuple[list[list[int]], bool]:
    """One run of seed B Algorithm 1: the new schedule and whether a city was sold."""
    stats.calls += 1
    if len(market.service_time) == 0:
        return seqs, False
    u = utilities(market, seqs)
    sigma, mu = float(np.std(u)), float(np.mean(u))
    pmax = market.service_time.max()
    margins = ranked_margins(market, seqs, u)
    for rank, (m_star, i_star, j_star) in enumerate(margins):
        if rank > 0 and m_star - market.service_time[j_star] / pmax <= mu:
            break  # line 32: the sale is not useful
        stats.margins_tried += 1
        without = [c for c in seqs[i_star] if c != j_star]
        deltas: dict[int, float] = {}
        for k in range(len(seqs)):
            if k == i_star or not market.ability[k, j_star]:
                continue
            stats.buyers_checked += 1
            trial = [list(s) for s in seqs]
            trial[i_star] = without
            trial[k] = seqs[k] + [j_star]
            u_p = utilities(market, trial)
            if max_margin(market, trial, u_p) < m_star:
                deltas[k] = sigma - float(np.std(u_p))
        while deltas:
            k_star = max(deltas, key=lambda k: (deltas[k], -k))
            trial = [list(s) for s in seqs]
            trial[i_star] = without
            w_star, l_star = best_placement(market, trial, k_star, j_star, i_star)
            stats.placements_checked += len(trial[k_star]) + 1
            if w_star >= market.threshold:
                trial[k_star] = seqs[k_star][:l_star] + [j_star] + seqs[k_star][l_star:]
                stats.sales += 1
                return trial, True
            del deltas[k_star]
    return seqs, False


def market_optimise(market: Market, seqs: list[list[int]], max_sales: int | None = None
                    ) -> tuple[list[list[int]], MarketStats]:
    """Repeat Algorithm 1 until no sale (or ``max_sales``, default 20 per city)."""
    stats = MarketStats()
    limit = 20 * max(1, len(market.service_time)) if max_sales is None else max_sales
    current = [list(s) for s in seqs]
    while True:
        if stats.sales >= limit:
            stats.capped = True
            break
        current, sold = sell_one(market, current, stats)
        if not sold:
            break
    return current, stats
