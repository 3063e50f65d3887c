"""The pure core of ``wing_auction_v0``: one SPIA episode driven round by round.

Each round, SPIA's next bidder (seed B Alg. 2, line 9) is the acting robot and the heuristic id
it chooses drives that round (Table 5.2 categories). Observations are plain float vectors;
adapters (envs/wing_auction_v0.py) turn them into PettingZoo spaces. No gymnasium here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.features import characteristic_variables
from assemblyzoo.envs.wing.ladder import case_wing_cell, rung_case
from assemblyzoo.envs.wing.spia_case import LeftoverCase, efficiency_eq_5_3
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.rollout import completion_cost, outcome_classes
from assemblyzoo.planners.scheduling.spia import SpiaAuction, result_of
from assemblyzoo.planners.scheduling.spia_decisions import (
    OUTCOME_FEATURES,
    SITUATION_FEATURES,
    decision_view,
)

N_TOOLS = 4
#: scales of the seven characteristic variables in observations (s, ft, s, -, robots, ft, 1/h)
FEATURE_SCALE = np.array([3600.0, 28.0, 3600.0, 1.0, 4.0, 28.0, 1.0])
ROUND_SIZE = 2 + N_TOOLS * 3 + 2 + len(FEATURE_SCALE)  # the robot's view of its round
#: per heuristic id: represents its outcome, the outcome's features, minus their minimum
PER_HEURISTIC = 1 + 2 * len(OUTCOME_FEATURES)
OBS_SIZE = ROUND_SIZE + 1 + len(SITUATION_FEATURES) + N_HEURISTICS * PER_HEURISTIC
OBS_HIGH = 1000.0  # observations are clipped to [0, OBS_HIGH]


@dataclass(slots=True)
class AuctionCore:
    """One episode: the case, the auction, and the reward bookkeeping."""

    case: LeftoverCase
    auction: SpiaAuction
    features: NDArray[np.float64]
    makespan_weight: float = 0.0
    last_max_makespan: float = 0.0
    conflicts: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    observe_outcomes: bool = True
    shaping_weight: float = 0.0
    shaping_base: int = 5
    _potential: float | None = None  # makespan (h) of the base's completion of the state
    _view: tuple | None = None  # (decision it describes, situation, per-heuristic, mask)

    @staticmethod
    def new(profile: str, coa: int, rng: np.random.Generator, makespan_weight: float = 0.0,
            case_seeds: tuple[int, ...] | None = None, observe_outcomes: bool = True,
            shaping: tuple[float, int] = (0.0, 5), rung: str = "S") -> AuctionCore:
        """A case of ``rung`` (``envs/wing/ladder.py``) drawn with ``rng``: its failure-instance
        seed is one draw, or one draw of an index into ``case_seeds`` when given (training on a
        fixed set of cases)."""
        if case_seeds:
            seed = int(case_seeds[int(rng.integers(0, len(case_seeds)))])
        else:
            seed = int(rng.integers(0, 2**31 - 1))
        return AuctionCore.for_case(rung_case(rung, profile, seed, coa), makespan_weight,
                                    observe_outcomes, shaping)

    @staticmethod
    def for_case(case: LeftoverCase, makespan_weight: float = 0.0, observe_outcomes: bool = True,
                 shaping: tuple[float, int] = (0.0, 5)) -> AuctionCore:
        """An episode on ``case``; ``shaping`` = (weight, base heuristic id) of the
        potential-based shaping term (weight 0: none)."""
        return AuctionCore(case, SpiaAuction(case.problem), characteristic_variables(case),
                           makespan_weight, 0.0, np.zeros(case.problem.n_robots),
                           observe_outcomes, float(shaping[0]), int(shaping[1]))

    @property
    def n_robots(self) -> int:
        return self.case.problem.n_robots

    @property
    def done(self) -> bool:
        return self.auction.done

    def bidder(self) -> int:
        return self.auction.next_bidder()

    def observation(self, k: int) -> NDArray[np.float32]:
        """Robot k's view (see the env docstring for the layout); all entries >= 0."""
        a, p = self.auction, self.case.problem
        r = a.robots[k]
        n = max(1, len(p.cities))
        sizes = np.zeros(N_TOOLS)
        overlap = np.zeros(N_TOOLS)
        for t in range(N_TOOLS):
            layer = a.local_layer(k, t)
            sizes[t] = len(layer) / n
            overlap[t] = p.overlap[layer].mean() / self.n_robots if len(layer) else 0.0
        tool = np.zeros(N_TOOLS)
        tool[r.tool] = 1.0
        is_bidder = float(not a.done and a.next_bidder() == k)
        situation = np.zeros(1 + len(SITUATION_FEATURES))
        per = np.zeros((N_HEURISTICS, PER_HEURISTIC))
        if is_bidder and self.observe_outcomes:
            sit, per, _ = self.view()
            situation = np.concatenate([[a.stats.rounds / n], sit])
        obs = np.concatenate([[is_bidder, r.makespan / 3600.0], tool, sizes, overlap,
                              [self.conflicts[k] / self.n_robots,
                               float(a.remaining.sum()) / n],
                              self.features / FEATURE_SCALE, situation, per.ravel()])
        return np.clip(obs, 0.0, OBS_HIGH).astype(np.float32)

    def view(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]]:
        """``spia_decisions.decision_view`` of the next decision (cached until the step)."""
        a = self.auction
        key = (id(a), a.stats.rounds, a.stats.initialised)
        if self._view is None or self._view[0] != key:
            outcomes, of = outcome_classes(a, [Heuristic.from_id(k)
                                               for k in range(N_HEURISTICS)])
            reps = {k: outcomes[i][1] for k, i in of.items()}
            self._view = (key, *decision_view(a, outcomes, of, N_HEURISTICS), reps)
        return self._view[1], self._view[2], self._view[3]

    def representative(self, heuristic_id: int) -> int:
        """The lowest heuristic id whose decision has the same outcome as ``heuristic_id``'s
        (the id the bidder's mask keeps)."""
        self.view()
        assert self._view is not None
        return int(self._view[4][int(heuristic_id)])

    def action_mask(self, k: int | None = None) -> NDArray[np.int8]:
        """For the bidder (``k`` None or the next bidder) with ``observe_outcomes``: one
        heuristic id per distinct outcome of its decision (the lowest id of each class).
        Otherwise all ones. Every id stays a legal action: a masked one has the outcome of
        its class's representative."""
        a = self.auction
        if (not self.observe_outcomes or a.done
                or (k is not None and k != a.next_bidder())):
            return np.ones(N_HEURISTICS, dtype=np.int8)
        return self.view()[2].copy()

    def step(self, heuristic_id: int) -> dict[str, float]:
        """One bidding round; returns the shared reward terms of this step."""
        a = self.auction
        before = self.potential() if self.shaping_weight > 0 else 0.0
        j = a.step(Heuristic.from_id(heuristic_id))
        self._potential = None
        self.conflicts[j] = len(a.blocking_robots) if a.robots[j].waits_since_purchase else 0.0
        max_ms = max(r.makespan for r in a.robots)
        terms = {"makespan": -self.makespan_weight * (max_ms - self.last_max_makespan) / 3600.0,
                 "efficiency": self.efficiency() if a.done else 0.0}
        if self.shaping_weight > 0:
            terms["shaping"] = -self.shaping_weight * (self.potential() - before)
        self.last_max_makespan = max_ms
        return terms

    def potential(self) -> float:
        """Ng et al.'s shaping potential, negated: the makespan (h) of the schedule the base
        heuristic finishes from this state (the one-step rollout's value, ``rollout``).
        Shaping terms telescope to ``shaping_weight`` * (the base's makespan from the
        start - the final makespan): what the episode gained over the base."""
        if self._potential is None:
            self._potential = completion_cost(self.auction,
                                              Heuristic.from_id(self.shaping_base))[0] / 3600.0
        return self._potential

    def efficiency(self) -> float:
        """Eq. 5.3 of the schedule so far (of the finished schedule once done)."""
        r = result_of(self.auction)
        return efficiency_eq_5_3(self.case, r.makespan, r.tool_changes)

    def ansi(self) -> str:
        a = self.auction
        lines = [f"wing auction: {int(a.remaining.sum())}/{len(a.remaining)} tasks left, "
                 f"round {a.stats.rounds}"]
        for k, r in enumerate(a.robots):
            lines.append(f"  irb120_{k}: tool {r.tool} layer {r.layer} makespan "
                         f"{r.makespan:7.0f} s items {len(r.kind)}")
        return "\n".join(lines)

    def case_cell(self) -> Any:
        """The wing cell the case was drawn on (for rendering)."""
        return case_wing_cell(self.case)

    def current_targets(self) -> list[tuple[float, float] | None]:
        """Each robot's latest task centroid (ft), None if it has none yet (for rendering)."""
        c, out = self.case.problem.cities, []
        for r in self.auction.robots:
            tasks = [t for k, t in zip(r.kind, r.task, strict=True) if k == 0]
            out.append((float(c.x[tasks[-1]]), float(c.y[tasks[-1]])) if tasks else None)
        return out
