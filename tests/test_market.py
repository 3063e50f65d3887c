"""Seed B Algorithm 1 on hand-worked markets."""

import dataclasses

import numpy as np
import pytest

from assemblyzoo.planners.scheduling.city_placement import best_placement, sequence_arrays
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.market import (
    Market,
    MarketStats,
    market_optimise,
    ranked_margins,
    sell_one,
    utilities,
)
from assemblyzoo.planners.scheduling.separation import min_separation
from assemblyzoo.planners.scheduling.timeline import Timeline


def _market(times, xs, n_rob, beta=20.0, ability=None, ys=None, threshold=3.0):
    n = len(times)
    cities = CitySet.of(times, xs, np.zeros(n) if ys is None else ys, np.zeros(n))
    return Market(cities, np.ones((n_rob, n), bool) if ability is None else np.array(ability),
                  np.zeros(n_rob), beta, threshold)


def test_margins__seller_is_highest_utility_and_city_its_dearest():
    m = _market([100, 50, 20, 30], [0, 100, 200, 300], 3)
    seqs = [[0, 1], [2], [3]]
    assert utilities(m, seqs) == pytest.approx([0.75, 0.1, 0.15])
    top = ranked_margins(m, seqs, utilities(m, seqs))[0]
    assert top[1:] == (0, 0) and top[0] == pytest.approx(20 * 0.75 + 1.0)


def test_sale__buyer_with_largest_drop_in_utility_spread_buys():
    # by hand: robot 1 buying c0 gives U^p = (.25, .6, .15), sigma .193; robot 2 gives
    # (.25, .1, .65), sigma .232 — robot 1 reduces the spread more and buys.
    m = _market([100, 50, 20, 30], [0, 100, 200, 300], 3)
    stats = MarketStats()
    seqs, sold = sell_one(m, [[0, 1], [2], [3]], stats)
    assert sold and seqs[0] == [1] and 0 in seqs[1] and seqs[2] == [3]
    assert stats.sales == 1 and stats.buyers_checked == 2


def test_sale__rejected_when_buyer_would_become_the_top_margin():
    # selling c0 (100 s) to robot 1 (90 s) gives U^p = (0, 1): max margin 21 > 11.5
    m = _market([100, 90], [0, 100], 2)
    seqs, sold = sell_one(m, [[0], [1]], MarketStats())
    assert not sold and seqs == [[0], [1]]


def test_placement__max_minimum_separation_is_chosen():
    # robot 2 drills at x = 0 during [0, 10); the buyer (robot 1) holds city 0 at x = 50 for
    # [0, 10). Inserting city 2 (x = 0) first puts it beside robot 2 (w = 0); after city 0 it
    # runs [10, 20) when robot 2 is gone, and the closest coincidence is 50 ft.
    m = _market([10, 10, 10], [50, 0, 0], 3)
    from assemblyzoo.planners.scheduling.city_placement import placement_profile

    w = placement_profile(m, [[], [0], [1]], 1, 2)
    assert w == pytest.approx([0.0, 50.0])
    assert best_placement(m, [[], [0], [1]], 1, 2) == (pytest.approx(50.0), 1)


def test_sale__never_introduces_a_collision():
    # the only buyer would have to work beside robot 2 at every placement: no sale
    m = _market([100, 40, 100], [0, 1, 1], 3, ability=[[1, 1, 1], [1, 0, 0], [0, 0, 1]],
                ys=[0, 0, 0.5])
    seqs, sold = sell_one(m, [[0], [1], [2]], MarketStats())
    assert not sold


@pytest.mark.parametrize("beta, tried", [(0.1, 1), (20.0, 3)])
def test_stop_rule_line_32__ends_the_search_when_a_sale_is_not_useful(beta, tried):
    # the top offer has no able buyer; with beta = 0.1 the next margin satisfies
    # m* - p <= mu(U) and the search stops; with beta = 20 it goes on through all offers
    ability = [[1, 1, 1], [0, 0, 1]]
    m = _market([100, 90, 10], [0, 100, 200], 2, beta=beta, ability=ability)
    stats = MarketStats()
    _, sold = sell_one(m, [[0, 1], [2]], stats)
    assert not sold and stats.margins_tried == tried


@pytest.mark.parametrize("seed", range(12))
def test_market_optimise__balances_without_breaking_separation(seed):
    rng = np.random.default_rng(seed)
    n, n_rob = 24, 4
    cities = CitySet.of(rng.uniform(50, 400, n), rng.uniform(0, 28, n), rng.uniform(0, 10, n),
                        rng.uniform(0, 1, n))
    m = Market(cities, rng.random((n_rob, n)) < 0.7, np.zeros(n_rob), 20.0, 3.0)
    owner = np.array([int(np.flatnonzero(np.r_[m.ability[:, c], True])[0]) % n_rob
                      for c in range(n)])
    seqs = [[c for c in range(n) if owner[c] == k] for k in range(n_rob)]
    for c in range(n):
        m.ability[owner[c], c] = True

    def tls(s):
        return [Timeline(*sequence_arrays(m, q, 0.0), np.zeros(len(q), np.int8),
                         np.array(q, np.int64)) for q in s]

    before = min_separation(tls(seqs))
    new, stats = market_optimise(m, seqs)
    assert sorted(c for s in new for c in s) == list(range(n))
    for k, s in enumerate(new):
        assert all(m.ability[k, c] for c in s)
    if before >= 3.0:
        assert min_separation(tls(new)) >= 3.0
    assert np.std(utilities(m, new)) <= np.std(utilities(m, seqs)) + 1e-12 or stats.sales == 0


def test_margin_test__a_lower_offer_sells_under_the_buyer_reading_only():
    # seed B §3.3.2, Alg. 1 lines 13-14 and 29: r0's two 100 s cities have no able buyer, so
    # m* steps down to r1's offer of c2 (m* = 20 * 120/330 + 0.6 = 7.87). Bought by r2, r2's
    # margin becomes 20 * 70/330 + 0.6 = 4.84 < m* (buyer reading: sold); the whole schedule's
    # largest margin stays r0's 20 * 200/330 + 1 = 13.12 > m* (old reading: no sale).
    ability = [[1, 1, 0, 0, 0], [0, 0, 1, 1, 0], [0, 0, 1, 0, 1]]
    base = _market([100, 100, 60, 60, 10], [0, 1, 50, 60, 100], 3, ability=ability)
    seqs = [[0, 1], [2, 3], [4]]
    buyer = dataclasses.replace(base, margin_test="buyer")
    old = dataclasses.replace(base, margin_test="schedule")
    stats = MarketStats()
    new, sold = sell_one(buyer, seqs, stats)
    assert sold and new[1] == [3] and sorted(new[2]) == [2, 4] and stats.margins_tried == 3
    stats = MarketStats()
    assert sell_one(old, seqs, stats) == (seqs, False)
    assert stats.margins_tried >= 3 and stats.buyers_checked >= 1
    assert Market.__dataclass_fields__["margin_test"].default == "buyer"


def test_clearance__d_ee_sells_a_placement_alpha_d_ee_refuses():
    # the only placement keeps 2.5 ft between the buyer's c0 (x = 17.5) and the seller's c1
    # (x = 20): at least d_ee = 2 ft (§3.3.3) but less than alpha d_ee = 3 ft (Alg. 1 line 22)
    base = _market([100, 100, 10], [17.5, 20.0, 22.5], 2)
    seqs = [[0, 1], [2]]
    assert sell_one(dataclasses.replace(base, clearance="alpha-d-ee"), seqs,
                    MarketStats()) == (seqs, False)
    new, sold = sell_one(dataclasses.replace(base, clearance="d-ee"), seqs, MarketStats())
    assert sold and new[0] == [1] and sorted(new[1]) == [0, 2]


@pytest.mark.parametrize("kwargs", [{"margin_test": "seller"}, {"clearance": "3ft"}])
def test_market__rejects_an_unknown_reading(kwargs):
    with pytest.raises(ValueError):
        dataclasses.replace(_market([1.0], [0.0], 1), **kwargs)
