"""The decomposition of what limits CitySplit and mobility at an event (seed B §4.4.2-4.4.3)."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.wing import mobility as mob
from assemblyzoo.envs.wing.mobility_limits import (
    DECOMPOSITION_KEYS,
    event_decomposition,
    relation,
)
from tests.conftest import plan_for
from tests.test_base_placement import low_cases


@pytest.mark.parametrize(("first", "longest", "expect"), [
    (0, 1, "same_pair"), (3, 2, "same_pair"), (0, 2, "same_side"), (1, 3, "same_side"),
    (0, 3, "diagonal"), (1, 2, "diagonal"),
])
def test_relation__table(first, longest, expect) -> None:
    assert relation(first, longest) == expect


def test_event_decomposition__splits_the_longest_robot_s_work_by_reach() -> None:
    plan = plan_for(1)
    off = mob.candidate_offsets(2)
    for f in low_cases(3, "ch4-5", seed=9, pool=10):
        for state in (mob.leftover_state(plan, f), mob.placement_case(plan, f, off)[0]):
            d = event_decomposition(state, off)
            k, t_c = mob.next_event(state)
            em = mob.event_market(state, k, t_c)
            finish = em.market.t0 + [em.market.cities.service_time[list(s)].sum()
                                     for s in em.seqs]
            longest = int(np.argmax(finish))
            mine = list(em.seqs[longest])
            work = em.market.cities.service_time[mine]
            assert sum(d[key] for key in DECOMPOSITION_KEYS) == pytest.approx(work.sum())
            assert d["idle_s"] == pytest.approx(finish[longest] - t_c)
            # here_* is exactly the work r_i' reaches from where it stands
            here = em.market.ability[k, mine]
            assert sum(d[key] for key in DECOMPOSITION_KEYS if key.startswith("here_")) \
                == pytest.approx(work[here].sum())
            # unreachable is exactly the work no rail stop of r_i' reaches
            anywhere = here.copy()
            for x in mob.rail_candidates(state, k, off):
                b = em.bases.copy()
                b[k, 0] = x
                anywhere |= mob.ability_from_bases(plan, em.cities, b)[k, mine]
            assert d["unreachable"] == pytest.approx(work[~anywhere].sum())


def test_event_decomposition__none_without_an_event() -> None:
    plan = plan_for(1)
    state = mob.finish_events(mob.leftover_state(plan, low_cases(1)[0]), 50)
    assert mob.next_event(state) is None and event_decomposition(state) is None
