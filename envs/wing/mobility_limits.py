"""What limits CitySplit and mobility at an event: a measured decomposition (seed B §4.4.2-4.4.3).

At the first event r_i' is idle from t_c while the longest robot L still works; eq. 3.4 only
rises when work leaves L (or whoever is longest after a sale). ``event_decomposition`` opens the
event's market (mobility.event_market) at every rail stop of r_i' and classes each city of L's
remainder by the first test of seed B Alg. 1 that r_i' fails as its buyer, L the seller:

* ``unreachable``: a_i'j = 0 from every rail stop (line 8);
* ``no_margin_drop``: r_i' reaches it but the purchase does not lower the margin m_Lj (line 14);
* ``separation``: the only placement in S_i' = {} keeps less than alpha d_ee (line 22);
* ``saleable``: every test passes (a sale Alg. 1 may still pass over for a higher margin).

The reachable classes are split into ``here`` (from r_i''s base at the event) and ``moved``
(reached from another stop only; the best class over those stops). Work is in seconds of
service time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.mobility import (
    RAIL_SPEED,
    EventMarket,
    LeftoverState,
    event_market,
    next_event,
    rail_candidates,
)
from assemblyzoo.planners.scheduling.base_placement import candidate_offsets
from assemblyzoo.planners.scheduling.city_placement import placement_profile
from assemblyzoo.planners.scheduling.market import max_margin, utilities

CLASSES = ("unreachable", "no_margin_drop", "separation", "saleable")  # worst to best
RELATIONS = ("same_pair", "same_side", "diagonal")  # r_i' to L (index order r_b1, r_t1, ...)
DECOMPOSITION_KEYS = ("unreachable", *(f"{w}_{c}" for w in ("moved", "here")
                                        for c in CLASSES[1:]))


def _buyer_class(em: EventMarket, buyer: int, seller: int, city: int) -> str:
    """First Alg. 1 test (lines 8, 14, 22) that ``buyer`` fails buying ``city``."""
    m, seqs = em.market, [list(s) for s in em.seqs]
    if not m.ability[buyer, city]:
        return "unreachable"
    u = utilities(m, seqs)
    m_lj = m.beta * u[seller] + m.cities.service_time[city] / m.cities.service_time.max()
    trial = [list(s) for s in seqs]
    trial[seller] = [c for c in seqs[seller] if c != city]
    bought = [list(s) for s in trial]
    bought[buyer] = seqs[buyer] + [city]
    if max_margin(m, bought, utilities(m, bought)) >= m_lj:
        return "no_margin_drop"
    w = placement_profile(m, trial, buyer, city, seller)
    return "saleable" if float(w.max()) >= m.threshold else "separation"


def relation(first: int, longest: int) -> str:
    """Where r_i' sits relative to L: same pair, same side (other pair) or diagonal."""
    if first // 2 == longest // 2:
        return "same_pair"
    return "same_side" if first % 2 == longest % 2 else "diagonal"


def event_decomposition(state: LeftoverState, offsets: NDArray[np.float64] | None = None,
                        rail_limits: tuple[float, float] | None = None,
                        rail_speed: float = RAIL_SPEED) -> dict[str, float | str] | None:
    """Decomposition of L's remaining work at the next event (module docstring); ``None``
    when no event is left. Keys ``unreachable``, ``here_<class>`` and ``moved_<class>`` (s)
    for the other classes, ``relation``, ``idle_s`` (L's planned finish minus t_c)."""
    ev = next_event(state)
    if ev is None:
        return None
    k, t_c = ev
    offsets = candidate_offsets() if offsets is None else offsets
    here = float(state.bases[k, 0])
    em = event_market(state, k, t_c, None, rail_speed)
    work = em.market.cities.service_time
    finish = em.market.t0 + np.array([work[list(s)].sum() for s in em.seqs])
    longest = int(np.argmax(finish))
    others = [event_market(state, k, t_c, x, rail_speed)
              for x in rail_candidates(state, k, offsets, rail_limits).tolist()
              if abs(x - here) >= 1e-12]
    out: dict[str, float | str] = dict.fromkeys(DECOMPOSITION_KEYS, 0.0)
    for city in em.seqs[longest]:
        key = "here_" + _buyer_class(em, k, longest, city)
        if key == "here_unreachable":
            best = max([_buyer_class(o, k, longest, city) for o in others] or ["unreachable"],
                       key=CLASSES.index)
            key = "unreachable" if best == "unreachable" else "moved_" + best
        out[key] = float(out[key]) + float(work[city])
    out["relation"] = relation(k, longest)
    out["idle_s"] = float(finish[longest] - t_c)
    return out
