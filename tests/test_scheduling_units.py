import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.errors import ScenarioError
from assemblyzoo.planners.scheduling.city_placement import placement_profile
from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.offset import offset_constraint_violations
from assemblyzoo.planners.scheduling.partition import fair_partition
from assemblyzoo.planners.scheduling.separation import (
    min_separation,
    min_separation_reference,
    separation_violations,
)
from assemblyzoo.planners.scheduling.timeline import Timeline, sequence_timeline


@pytest.mark.parametrize("coa", [1, 2, 4, 5])
def test_fair_partition__equal_time_within_one_hole(coa):
    cell = wing_cell(coa)
    labels = fair_partition(cell.x, cell.y, cell.service_time, 2, ability=cell.ability())
    times = np.array([cell.service_time[labels == r].sum() for r in range(4)])
    assert times.max() - times.min() <= 2 * cell.service_time.max()
    assert times.sum() == pytest.approx(cell.total_service_time)


def test_fair_partition__keeps_every_hole_in_its_robots_reach(coa_plan):
    cell = coa_plan.cell
    ability = cell.ability()
    for r, seq in enumerate(coa_plan.offset.sequences):
        assert ability[r, seq].all()


def test_fair_partition__unreachable_hole_is_an_error():
    cell = wing_cell(1)
    ability = cell.ability()
    ability[:, 5] = False
    with pytest.raises(ScenarioError, match="out of reach"):
        fair_partition(cell.x, cell.y, cell.service_time, 2, ability=ability)


def test_offset_schedule__obeys_constraints_1_and_2(coa_plan):
    off, cell = coa_plan.offset, coa_plan.cell
    lim = cell.alpha * cell.d_ee
    assert np.all(off.l_t > lim) and np.all(off.l_t_star > lim)
    assert np.all(np.diff(off.t_t_star) > 0)
    assert off.min_separation >= lim
    assert offset_constraint_violations(off.l_t, off.l_t_star, off.t_t_star, cell.alpha,
                                        cell.d_ee) == []


def test_offset_constraints__report_each_violation():
    bad = offset_constraint_violations(np.array([2.0, 5.0]), np.array([5.0, 5.0]),
                                       np.array([100.0, 90.0]), 1.5, 2.0)
    assert any("Constraint 1" in b and "l_t,1" in b for b in bad)
    assert any("Constraint 2" in b for b in bad)


def test_nominal_schedule__every_hole_once_per_plan(coa_plan):
    cell = coa_plan.cell
    seen = np.concatenate(coa_plan.offset.sequences)
    rel = np.flatnonzero(coa_plan.relegated)
    assert sorted(np.r_[seen, rel]) == list(range(cell.n_holes))


def _random_timeline(draw, n):
    dur = np.array(draw(st.lists(st.floats(0.5, 50), min_size=n, max_size=n)))
    gaps = np.array(draw(st.lists(st.floats(0, 20), min_size=n, max_size=n)))
    end = np.cumsum(dur + gaps)
    start = end - dur
    xy = np.array(draw(st.lists(st.floats(-10, 10), min_size=2 * n, max_size=2 * n)))
    pulled = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    x = np.where(pulled, np.nan, xy[:n])
    r = np.array(draw(st.lists(st.floats(0, 2), min_size=n, max_size=n)))
    return Timeline(start, end, x, xy[n:], r, np.zeros(n, np.int8), np.arange(n))


@st.composite
def timelines(draw):
    return [_random_timeline(draw, draw(st.integers(0, 12))) for _ in range(draw(
        st.integers(2, 4)))]


@settings(max_examples=150, deadline=None)
@given(timelines())
def test_min_separation__compiled_sweep_equals_reference(tls):
    assert min_separation(tls) == pytest.approx(min_separation_reference(tls))


@settings(max_examples=60, deadline=None)
@given(timelines(), st.floats(0.5, 8))
def test_violations__zero_iff_min_separation_at_least_threshold(tls, thr):
    assert (separation_violations(tls, thr) == 0) == (min_separation_reference(tls) >= thr
                                                       - 1e-9)


class _Cities:
    def __init__(self, rng, n, n_rob):
        self.cities = CitySet.of(rng.uniform(10, 100, n), rng.uniform(0, 10, n),
                                 rng.uniform(0, 5, n), rng.uniform(0, 1, n))
        self.t0 = np.full(n_rob, 5.0)


@pytest.mark.parametrize("seed", range(20))
def test_placement_kernel__equals_reference_on_whole_schedule(seed):
    rng = np.random.default_rng(seed)
    m = _Cities(rng, 14, 3)
    cities = rng.permutation(14)
    seqs = [list(cities[:5]), list(cities[5:9]), list(cities[9:13])]
    city = int(cities[13])
    w = placement_profile(m, seqs, 1, city)
    for pos in range(len(seqs[1]) + 1):
        trial = [list(s) for s in seqs]
        trial[1].insert(pos, city)
        c = m.cities
        tls = [sequence_timeline(5.0, c.service_time[s], c.x[s], c.y[s], c.radius[s],
                                 np.array(s)) for s in trial]
        # only buyer pairs are compared: the others did not change
        ref = min(min_separation_reference([tls[1], tls[k]]) for k in (0, 2))
        assert w[pos] == pytest.approx(ref)
