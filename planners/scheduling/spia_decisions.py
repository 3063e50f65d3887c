"""Features of one SPIA decision and of its outcomes (seed B Alg. 2; issue 14).

A decision of ``spia.SpiaAuction`` (a buyer's initial layer, or a bidding round) has a few
distinct outcomes under the 32 heuristics of Table 5.2 (``rollout.distinct_outcomes``).
``outcome_features`` describes one outcome: the acting robot's situation before the decision
(its makespan against the others', the remaining work it reaches and that only it reaches) and
what the outcome does (buy, wait or jump; which task, on which tool, how crowded its layer
is; the makespans and the simple load bound it leaves). Times are in hours. The learned
per-decision policy (``policies/per_decision.py``) and ``wing_auction_v0``'s observation of
the bidder's round both read them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.spia import SpiaAuction
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT

H = 3600.0  # s per hour: times enter the features in hours

FEATURES: tuple[str, ...] = (
    "initialising", "actor_makespan_minus_mean_h", "max_makespan_minus_actor_h",
    "actor_reach_work_h", "actor_exclusive_work_h", "max_exclusive_backlog_h",
    "remaining_work_h", "remaining_tasks_share",
    "bought", "waited", "jumped", "tool_change_added", "actor_makespan_gain_h",
    "task_overlap", "task_service_h", "task_exclusive", "task_on_own_tool",
    "layer_work_after_h", "layer_overlap_after", "actor_layers_after",
    "new_max_makespan_h", "new_makespan_spread_h", "bound_after_h", "mean_load_after_h",
    "same_layer_robots_after", "layer_work_others_reach_h", "task_nearest_other_ft",
)
#: the model sees each outcome's features and their difference to the decision's mean
MODEL_FEATURES: tuple[str, ...] = FEATURES + tuple(f"{f}_vs_mean" for f in FEATURES)


def _robot_work(a: SpiaAuction) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R,) remaining work each robot reaches, and remaining work only it reaches (s)."""
    p = a.problem
    rem = a.remaining
    able = p.ability[:, rem]
    t = p.cities.service_time[rem]
    exclusive = able & (able.sum(axis=0) == 1)
    return able.astype(float) @ t, exclusive.astype(float) @ t


def outcome_features(before: SpiaAuction, after: SpiaAuction, actor: int
                     ) -> NDArray[np.float64]:
    """(len(FEATURES),) the actor's situation before the decision and what ``after`` did."""
    return outcome_rows(before, [after], actor)[0]


def outcome_rows(before: SpiaAuction, afters: Sequence[SpiaAuction], actor: int
                 ) -> NDArray[np.float64]:
    """(len(afters), len(FEATURES)): ``outcome_features`` of each outcome of one decision,
    the situation before it computed once for all of them (issue 23 item 5)."""
    p = before.problem
    c = p.cities
    ms = np.array([r.makespan for r in before.robots])
    others = np.delete(ms, actor)
    reach, excl = _robot_work(before)
    n = max(1, len(c))
    situation = [
        float(bool(before.uninitialised)),
        (ms[actor] - others.mean()) / H if len(others) else 0.0,
        (ms.max() - ms[actor]) / H,
        reach[actor] / H, excl[actor] / H, float((excl + ms).max() - ms[actor]) / H,
        float(c.service_time[before.remaining].sum()) / H, float(before.remaining.sum()) / n,
    ]
    others_able = p.ability[np.arange(p.n_robots) != actor]
    last = _last_tasks(before, actor)
    return np.array([situation + _what_it_did(before, after, actor, others_able, last)
                     for after in afters])


def _what_it_did(before: SpiaAuction, after: SpiaAuction, actor: int,
                 others_able: NDArray[np.bool_], last: list[int]) -> list[float]:
    """The outcome part of ``outcome_features`` (from ``bought`` on); ``others_able``: the
    other robots' ability rows, ``last``: their last tasks (the same for every outcome)."""
    p = before.problem
    c = p.cities
    r0 = before.robots[actor]
    r1 = after.robots[actor]
    bought = np.flatnonzero(before.remaining & ~after.remaining)
    task = int(bought[0]) if len(bought) else -1
    ms1 = np.array([r.makespan for r in after.robots])
    _, excl1 = _robot_work(after)
    left1 = float(c.service_time[after.remaining].sum())
    layer = after.local_layer(actor, r1.layer) if r1.layer >= 0 else np.empty(0, np.int64)
    overlap = p.overlap
    same = sum(1 for k, r in enumerate(after.robots) if k != actor and r.layer == r1.layer)
    others_reach = others_able[:, layer].any(axis=0) if len(layer) else np.zeros(0, bool)
    return [
        float(task >= 0),
        float(r1.kind.count(WAIT) > r0.kind.count(WAIT)),
        float(r1.jumps > r0.jumps),
        float(r1.kind.count(TOOL_CHANGE) - r0.kind.count(TOOL_CHANGE)),
        (r1.makespan - r0.makespan) / H,
        float(overlap[task]) if task >= 0 else 0.0,
        float(c.service_time[task]) / H if task >= 0 else 0.0,
        float(task >= 0 and overlap[task] == 1),
        float(task >= 0 and int(c.tool[task]) == r0.tool),
        float(c.service_time[layer].sum()) / H,
        float(overlap[layer].mean()) if len(layer) else 0.0,
        float(len(after.local_tools(actor))),
        float(ms1.max()) / H, float(ms1.max() - ms1.min()) / H,
        float((ms1 + excl1).max()) / H, (float(ms1.sum()) + left1) / (len(ms1) * H),
        float(same), float(c.service_time[layer][others_reach].sum()) / H,
        _nearest(c, last, task),
    ]


def _last_tasks(a: SpiaAuction, actor: int) -> list[int]:
    """The last task of every other robot that has one (``_nearest``'s targets)."""
    out = []
    for k, r in enumerate(a.robots):
        if k == actor:
            continue
        last = next((t for kind, t in zip(reversed(r.kind), reversed(r.task), strict=True)
                     if kind == TASK), -1)
        if last >= 0:
            out.append(last)
    return out


def _nearest(c: CitySet, last: list[int], task: int) -> float:
    """ft from ``task`` to the nearest other robot's last task (30 ft when none)."""
    if task < 0:
        return 0.0
    best = 30.0
    for t in last:
        best = min(best, float(np.hypot(c.x[task] - c.x[t], c.y[task] - c.y[t])))
    return best


def decision_features(rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """(k, len(MODEL_FEATURES)): a decision's k outcome rows beside their difference to the
    decision's mean row (what tells the outcomes apart)."""
    rows = np.atleast_2d(rows)
    return np.hstack([rows, rows - rows.mean(axis=0, keepdims=True)])


#: what an outcome does (the per-heuristic part of ``wing_auction_v0``'s observation)
OUTCOME_FEATURES: tuple[str, ...] = FEATURES[FEATURES.index("bought"):]
#: the acting robot's situation before the decision (the same for every outcome)
SITUATION_FEATURES: tuple[str, ...] = tuple(
    f for f in FEATURES[:FEATURES.index("bought")] if f != "actor_makespan_minus_mean_h")
_OUT = np.array([FEATURES.index(f) for f in OUTCOME_FEATURES])
_SIT = np.array([FEATURES.index(f) for f in SITUATION_FEATURES])


def decision_view(auction: SpiaAuction, outcomes: list[tuple[SpiaAuction, int]],
                  outcome_of: dict[int, int], n_heuristics: int
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]]:
    """The next decision as fixed-size arrays for a policy over heuristic ids.

    Returns the bidder's situation ``(len(SITUATION_FEATURES),)``; per heuristic id
    ``(n_heuristics, 1 + 2 * len(OUTCOME_FEATURES))``: whether the id represents its outcome
    (the first id of its class), its outcome's features, and those minus their minimum over
    the decision's outcomes (>= 0: what sets this outcome apart); and the mask of
    representative ids."""
    actor = auction.next_bidder()
    rows = outcome_rows(auction, [nxt for nxt, _ in outcomes], actor)
    out = rows[:, _OUT]
    rel = out - out.min(axis=0, keepdims=True)
    per = np.zeros((n_heuristics, 1 + 2 * len(_OUT)))
    mask = np.zeros(n_heuristics, dtype=np.int8)
    for k, i in outcome_of.items():
        per[k, 1:] = np.concatenate([out[i], rel[i]])
    for _, k in outcomes:
        per[k, 0] = 1.0
        mask[k] = 1
    return rows[0, _SIT], per, mask
