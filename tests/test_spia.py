"""SPIA (seed B Alg. 2) on hand-built cases: each decision category of Table 5.2."""

import numpy as np
import pytest

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.heuristics import ALL_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import (
    SpiaAuction,
    SpiaProblem,
    pruned_placements,
    spia,
)
from assemblyzoo.planners.scheduling.spia_kernels import (
    bid_separations,
    bid_separations_reference,
)
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT, Timeline


def problem(tasks, ability, current_tool, threshold=3.0):
    """tasks: (x, y, duration, tool) rows; ability: robots x tasks."""
    t = np.array(tasks, dtype=float)
    cities = CitySet(service_time=t[:, 2], x=t[:, 0], y=t[:, 1], radius=np.zeros(len(t)),
                     tool=t[:, 3].astype(np.int64))
    return SpiaProblem(cities=cities, ability=np.array(ability, dtype=bool),
                       current_tool=np.array(current_tool), t0=0.0, threshold=threshold)


def items(result, robot):
    tl = result.timelines[robot]
    return [(int(k), int(t)) for k, t in zip(tl.kind, tl.task, strict=True)]


def h(b1=1, b2=1, b3=1, b4=1):
    return Heuristic(b1, b2, b3, b4).id


def test_heuristic_ids__lexicographic_with_b1_most_significant():
    assert [x.categories for x in ALL_HEURISTICS][:3] == [(1, 1, 1, 1), (1, 1, 1, 2),
                                                           (1, 1, 2, 1)]
    assert Heuristic(2, 2, 2, 2).id == 27 and Heuristic.from_id(27).categories == (2, 2, 2, 2)
    assert sorted(x.id for x in ALL_HEURISTICS) == list(range(32))
    with pytest.raises(ValueError):
        Heuristic.from_id(32)


# a (tool 0, robot 0 only), b (tool 1, both robots): robot 0 holds tool 0 and bids first
D1 = problem([(0, 0, 100, 0), (20, 0, 100, 1)], [[1, 1], [0, 1]], [0, 1])


def test_d1__current_tool_layer_vs_d4_layer():
    assert items(spia(D1, h(b1=1)), 0)[0] == (TASK, 0)
    # b1 = 2 with b4 = 1: the layer of maximum shared reachability (b, reached by both)
    assert items(spia(D1, h(b1=2, b4=1)), 0)[0] == (TASK, 1)


def test_d1__initial_layer_off_the_installed_tool_charges_no_tool_change():
    """Alg. 2 line 7 initialises T_c with no t_tc (appended only at jumps, lines 29/31)."""
    # robot 0 holds tool 0 but d1 = 2 starts it on tool 1's layer (maximal shared reach)
    p = D1
    r = spia(p, h(b1=2, b4=1))
    assert items(r, 0) == [(TASK, 1), (TOOL_CHANGE, -1), (TASK, 0)]
    assert r.tool_changes.tolist() == [1, 0]
    assert r.makespan[0] == pytest.approx(100 + 420 + 100)
    # every buyer's T_c is set before the first bidding round (lines 6-7)
    a = SpiaAuction(p)
    assert a.next_bidder() == 0
    a.step(Heuristic.from_id(h(b1=2, b4=1)))
    assert a.robots[0].layer == 1 and a.robots[0].tool == 1 and a.stats.rounds == 0
    assert a.robots[0].kind == []


def test_jump__from_a_blocked_layer_never_stacks_two_tool_changes():
    """Robot 0 finishes a (tool 0) and jumps to tool 1 (b, the maximal shared reach), where
    robot 1's long task d blocks b; with gamma = 0 it jumps on to tool 2 at once. The tool
    change to 1 is never executed: one change (0 -> 2) is, not two stacked ones."""
    p = problem([(0, 0, 100, 0), (10, 0, 50, 1), (40, 0, 50, 2), (11, 0, 900, 1)],
                [[1, 1, 1, 0], [0, 1, 0, 1]], [0, 1])
    r = spia(p, h(b1=1, b2=1, b3=1, b4=1))
    assert items(r, 0) == [(TASK, 0), (TOOL_CHANGE, -1), (TASK, 2)]
    assert r.timelines[0].start.tolist() == [0.0, 100.0, 520.0]
    assert r.tool_changes.tolist() == [1, 0]
    assert items(r, 1) == [(TASK, 3), (TASK, 1)]
    assert separation_violations(r.timelines, 3.0) == 0


# robot 0 (tool 0) reaches p (overlap 1) and q (overlap 2); robot 1 has its own task z first
D2 = problem([(0, 0, 50, 0), (10, 0, 50, 0), (30, 0, 50, 1)], [[1, 1, 0], [0, 1, 1]], [0, 1])


@pytest.mark.parametrize("b2, first", [(1, 0), (2, 1)])
def test_d2__priority_to_minimal_or_maximal_reach_overlap(b2, first):
    a = SpiaAuction(D2)
    heuristic = Heuristic.from_id(h(b2=b2))
    assert [a.step(heuristic) for _ in range(2)] == [0, 1]  # lines 6-7, in index order
    assert a.step(heuristic) == 1  # robot 1 buys its own task z
    assert a.step(heuristic) == 0
    assert a.remaining.tolist() == [first == 1, first == 0, False]


# robot 1 drills L (300 s) beside robot 0's tool-0 tasks m, m2; robot 0 also has n (tool 1)
D3 = problem([(0, 0, 300, 0), (1, 0, 50, 0), (1.5, 0, 50, 0), (40, 0, 50, 1)],
             [[0, 1, 1, 1], [1, 0, 0, 0]], [0, 0])


def test_d3__gamma_zero_jumps_at_once_gamma_large_waits():
    jump = spia(D3, h(b3=1))
    kinds = [k for k, _ in items(jump, 0)]
    # the jump before its first task installs tool 1 for free (the first tool is free)
    assert WAIT not in kinds and kinds.count(TOOL_CHANGE) == 1
    assert items(jump, 0)[:2] == [(TASK, 3), (TOOL_CHANGE, -1)]
    wait = spia(D3, h(b3=4))  # gamma = 1.5: 630 s of waiting allowed
    seq = items(wait, 0)
    assert seq[0][0] == WAIT and seq[1][0] == TASK and seq[1][1] in (1, 2)
    assert [k for k, _ in seq].count(TOOL_CHANGE) == 1
    tl = wait.timelines[0]
    assert tl.end[0] > 300.0  # the wait outlasts L
    for r in (jump, wait):
        assert separation_violations(r.timelines, 3.0) == 0


def test_mandatory_wait_gap__when_no_other_layer_remark_2():
    p = problem([(0, 0, 300, 0), (1, 0, 50, 0), (1.5, 0, 50, 0)], [[0, 1, 1], [1, 0, 0]],
                [0, 0])
    r = spia(p, h(b3=1))  # gamma = 0, yet nothing to jump to: it must wait
    kinds = [k for k, _ in items(r, 0)]
    assert kinds[0] == WAIT and TOOL_CHANGE not in kinds
    assert separation_violations(r.timelines, 3.0) == 0


# robot 0: a (tool 0), then jump to tool 1 (b, overlap 2) or tool 2 (c, overlap 1)
D4 = problem([(0, 0, 100, 0), (0, 20, 50, 1), (0, 40, 50, 2), (60, 0, 1000, 3)],
             [[1, 1, 1, 0], [0, 1, 0, 1]], [0, 3])


@pytest.mark.parametrize("b4, nxt", [(1, 1), (2, 2)])
def test_d4__jump_to_maximal_or_minimal_shared_reachability(b4, nxt):
    assert items(spia(D4, h(b4=b4)), 0)[:3] == [(TASK, 0), (TOOL_CHANGE, -1), (TASK, nxt)]


def test_bidder__first_rounds_fewest_tasks_then_shortest_makespan():
    a = SpiaAuction(D2)
    a.step(Heuristic.from_id(0))
    a.step(Heuristic.from_id(0))
    assert a.stats.initialised == 2 and a.stats.rounds == 0
    assert a.next_bidder() == 1  # one task in its current layer against two
    a.step(Heuristic.from_id(0))
    assert a.next_bidder() == 0  # the other robot has not bid yet
    a.step(Heuristic.from_id(0))
    # later rounds: shortest makespan (both 50 s: lowest index)
    assert a.stats.rounds == 2 and a.next_bidder() == 0


def test_pruned_placements__next_to_same_tool_and_the_end():
    item_tool = [0, -1, 1, 1]  # A task, tool change, two B tasks
    assert pruned_placements(item_tool, 1).tolist() == [2, 3, 4]
    assert pruned_placements(item_tool, 0).tolist() == [0, 1, 4]
    assert pruned_placements([], 2).tolist() == [0]


@pytest.mark.parametrize("seed", range(15))
def test_bid_kernel__equals_reference(seed):
    rng = np.random.default_rng(seed)
    n, c = 6, 4
    bd = rng.uniform(10, 60, n)
    bx = np.where(rng.random(n) < 0.2, np.nan, rng.uniform(0, 10, n))
    by, br = rng.uniform(0, 5, n), rng.uniform(0, 1, n)
    cand = (rng.uniform(10, 60, c), rng.uniform(0, 10, c), rng.uniform(0, 5, c),
            rng.uniform(0, 1, c))
    others = []
    for _ in range(2):
        d = rng.uniform(10, 80, 5)
        end = np.cumsum(d)
        others.append(Timeline(end - d, end, rng.uniform(0, 10, 5), rng.uniform(0, 5, 5),
                               rng.uniform(0, 1, 5), np.zeros(5, np.int8), np.zeros(5, np.int64)))
    bidder = Timeline(np.zeros(n), np.zeros(n), bx, by, br, np.zeros(n, np.int8),
                      np.zeros(n, np.int64))
    cat = [np.concatenate([getattr(t, f) for t in [bidder, *others]])
           for f in ("start", "end", "x", "y", "radius")]
    ptr = np.array([0, n, n + 5, n + 10], dtype=np.int64)
    positions = np.array([0, 2, n], dtype=np.int64)
    w = bid_separations(0.0, bd, bx, by, br, *cand, positions, *cat, ptr, 0).min(axis=2)
    ref = bid_separations_reference(0.0, (bd, bx, by, br), cand, positions, others)
    assert np.allclose(w, ref)


def test_auction__steppable_rounds_reproduce_spia():
    from assemblyzoo.planners.scheduling.spia import result_of

    for k in (0, 13, 27, 31):
        a = SpiaAuction(D3)
        while not a.done:
            a.step(Heuristic.from_id(k))
        r = spia(D3, k)
        for j in range(2):
            assert np.array_equal(result_of(a).timelines[j].start, r.timelines[j].start)


@pytest.mark.parametrize("seed", range(4))
def test_auction_copy__stepped_alike_equals_the_original_and_shares_no_state(seed):
    from assemblyzoo.envs.wing.spia_case import generate_case
    from assemblyzoo.planners.scheduling.spia import result_of

    p = generate_case("ch5-1", seed).problem
    rng = np.random.default_rng(seed)
    a = SpiaAuction(p)
    for _ in range(int(rng.integers(3, 25))):
        a.step(Heuristic.from_id(int(rng.integers(32))))
    b = a.copy()
    frozen = [list(r.kind) for r in a.robots], a.remaining.copy(), a.stats.rounds
    # the copy runs to the end with other heuristics: the original does not move
    c = a.copy()
    while not c.done:
        c.step(Heuristic.from_id(int(rng.integers(32))))
    assert [list(r.kind) for r in a.robots] == frozen[0]
    assert np.array_equal(a.remaining, frozen[1]) and a.stats.rounds == frozen[2]
    seq = [int(k) for k in rng.integers(0, 32, 400)]
    for aa in (a, b):
        for k in seq:
            if aa.done:
                break
            aa.step(Heuristic.from_id(k))
    ra, rb = result_of(a), result_of(b)
    assert a.stats == b.stats
    for ta, tb in zip(ra.timelines, rb.timelines, strict=True):
        assert np.array_equal(ta.start, tb.start) and np.array_equal(ta.task, tb.task)


def _random_states(seed, steps=60):
    """(auction, bidder) at every decision of a run with random heuristics on a Ch. 5 case."""
    from assemblyzoo.envs.wing.spia_case import generate_case

    a = SpiaAuction(generate_case("ch5-2" if seed % 2 else "ch5-1", seed).problem)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        if a.done:
            break
        yield a, a.next_bidder()
        a.step(Heuristic.from_id(int(rng.integers(32))))


@pytest.mark.parametrize("seed", range(6))
def test_item_placements__equal_pruned_placements(seed):
    from assemblyzoo.planners.scheduling.spia_kernels import item_placements

    for a, j in _random_states(seed):
        kind, task, _, _ = a._cached(j)
        tools = a.problem.cities.tool
        item_tool = [int(tools[t]) if k == TASK else -1 for k, t in zip(kind, task, strict=True)]
        for tool in sorted(set(tools.tolist())):
            assert np.array_equal(item_placements(kind, task, tools, tool),
                                  pruned_placements(item_tool, tool))


@pytest.mark.parametrize("seed", range(6))
def test_layer_bid__equals_best_bid_on_the_layer_with_numpy_inputs(seed):
    """The one-call round equals Alg. 2 lines 12-20 prepared step by step in numpy."""
    from assemblyzoo.planners.scheduling.heuristics import PRIORITY_BETA
    from assemblyzoo.planners.scheduling.spia import W_CAP
    from assemblyzoo.planners.scheduling.spia_kernels import best_bid, layer_bid

    for a, j in _random_states(seed):
        r, p = a.robots[j], a.problem
        layer = a.local_layer(j, r.layer)
        if r.layer < 0 or len(layer) == 0:
            continue
        kind, task, rows, _ = a._cached(j)
        cat, ptr = a._all_timelines()
        tools = p.cities.tool
        positions = pruned_placements(
            [int(tools[t]) if k == TASK else -1 for k, t in zip(kind, task, strict=True)],
            r.layer)
        c = p.cities
        for b2 in (1, 2):
            ov = p.overlap[layer]
            beta = np.where(ov == (ov.min() if b2 == 1 else ov.max()), PRIORITY_BETA, 1.0)
            k, q, bid, blocking = best_bid(p.t0, rows[5], rows[2], rows[3], rows[4],
                                           c.service_time[layer], c.x[layer], c.y[layer],
                                           c.radius[layer], beta, positions, cat[:5], ptr, j,
                                           p.threshold, W_CAP)
            got = layer_bid(p.t0, kind, task, rows, a._static[(j, r.layer)], a.remaining,
                            a._rows, tools, a._overlap, r.layer, b2 == 1, PRIORITY_BETA, cat,
                            ptr, j, p.threshold, W_CAP)
            want = ((int(layer[k]), int(positions[q])) if k >= 0 else (-1, -1))
            assert (got[0], got[1]) == want and got[2] == bid
            assert got[3].tolist() == np.flatnonzero(blocking).tolist()
            assert got[4] == len(layer) * len(positions)


@pytest.mark.parametrize("seed", range(4))
def test_auction_counters__equal_what_the_remaining_mask_says(seed):
    """The layer counts and overlap sums kept per purchase, the makespans cached per version
    and the tasks left equal their recomputation from the auction's state."""
    for a, _ in _random_states(seed, steps=400):
        p = a.problem
        assert a.done == (not a.remaining.any() or not a.buyers)
        for (j, t), n in a._count.items():
            layer = a.local_layer(j, t)
            assert n == len(layer) and a._overlap_sum[(j, t)] == int(p.overlap[layer].sum())
        for r in a.robots:
            assert r.makespan == float(sum(r.dur))


def test_robot_clone__copies_every_field_and_shares_no_list():
    import dataclasses

    from assemblyzoo.planners.scheduling.spia import _Robot

    r = _Robot([TASK], [3], [10.0], 1, 2, 1, {0}, 5.0, 2.0, 1, True, None, 4, 10.0, 4)
    c = r.clone()
    assert all(getattr(c, f.name) == getattr(r, f.name) for f in dataclasses.fields(_Robot))
    assert c.kind is not r.kind and c.task is not r.task and c.dur is not r.dur
    assert c.tried is not r.tried
