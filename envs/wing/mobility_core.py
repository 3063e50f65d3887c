"""The pure core of ``wing_mobility_v0``: one wing case of seed B Ch. 4 driven decision by
decision (no gymnasium; envs/wing_mobility_v0.py is the PettingZoo adapter).

Decisions, in order:

* **start** (``start="choose"``): before the leftover stage, every robot on a rail picks its
  base among the §4.5.1 candidates (the pre-placed reading of §4.4.2, ``mobility.py``: "base
  mobility can produce the same base placement effect as stationary base placement"); the
  Ch. 3 leftover stage is then planned at those bases (``leftover_state``).
* **events** (§4.4.2-4.4.3): each time the first robot finishes its leftover schedule, the
  cities in service are cut (CitySplit) and a new market re-balances the remainders; before it
  runs, that robot may move along its rail (``apply_event``).

DECISIONS where seed B is silent: moving at the start takes no time (the rail moves during the
preventive maintenance before the leftover stage, §3.5); a move costs one rail cost per wing
(eq. 4.4 spread over t_m) per robot that moves, at the start as at an event; rail limits bound
the start as they bound the events.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cost_model import CostParams, rail_cost_per_wing
from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.mobility import (
    LeftoverState,
    apply_event,
    leftover_state,
    next_event,
    nominal_bases,
    schedule_of,
)
from assemblyzoo.envs.wing.two_stage import NominalPlan
from assemblyzoo.envs.wing.types import FailureInstance
from assemblyzoo.planners.scheduling.base_placement import candidate_offsets

__all__ = ["MobilityCore", "MobilityParams", "observation_size"]


def observation_size(n_robots: int) -> int:
    """[acts now, start phase, own offset, events, efficiency] + per robot share and offset."""
    return 5 + 2 * n_robots


@dataclass(frozen=True, slots=True)
class MobilityParams:
    """The env's options that the core needs (costs, rail, episode length)."""

    robots: tuple[int, ...]  # robots on rails, one agent each
    start: str = "choose"  # "choose" | "nominal"
    max_events: int = 3
    increments: int = 5
    rail_limits: tuple[float, float] | None = None
    rail_speed: float = 1.0
    efficiency_weight: float = 1.0
    mobility_weight: float = 1.0
    reward_scale: float = 1e-6
    invalid_weight: float = 0.1
    costs: CostParams = CostParams()


@dataclass(slots=True)
class MobilityCore:
    """One episode: the plan in hand, the pending decision and the reward bookkeeping."""

    params: MobilityParams
    state: LeftoverState
    failures: FailureInstance
    starting: bool  # the start decision is pending
    event: tuple[int, float] | None  # (r_i', t_c) of the pending event

    @staticmethod
    def new(plan: NominalPlan, profile: str, rng: np.random.Generator,
            params: MobilityParams) -> MobilityCore:
        """A case drawn with ``rng`` with at least one event at the nominal bases (virtually
        every case has one)."""
        while True:
            failures = sample_failures(profile, plan.cell.n_robots, rng)
            state = leftover_state(plan, failures)
            event = next_event(state)
            if event is not None:
                return MobilityCore(params, state, failures, params.start == "choose", event)

    # --- the decision -----------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return not self.starting and self.event is None

    def offsets(self) -> NDArray[np.float64]:
        return candidate_offsets(self.params.increments)

    def actors(self) -> tuple[int, ...]:
        """Agent indices that act now: every rail robot at the start, the mover at an event
        (none when the first to finish has no rail)."""
        if self.starting:
            return tuple(range(len(self.params.robots)))
        if self.event is None or self.event[0] not in self.params.robots:
            return ()
        return (self.params.robots.index(self.event[0]),)

    def _nominal_x(self, k: int) -> float:
        return float(nominal_bases(self.state.plan)[k, 0])

    def index(self, k: int) -> int:
        """The candidate robot ``k`` stands on."""
        dx = self.state.bases[k, 0] - self._nominal_x(k)
        return int(np.argmin(np.abs(self.offsets() - dx)))

    def mask(self, j: int) -> NDArray[np.int8]:
        """Agent ``j``: the candidates within the rail limits when it acts, else only where it
        stands (a pass)."""
        k = self.params.robots[j]
        mask = np.zeros(2 * self.params.increments + 1, np.int8)
        if j in self.actors():
            xs = self._nominal_x(k) + self.offsets()
            lo, hi = self.params.rail_limits or (-np.inf, np.inf)
            mask[(xs >= lo - 1e-9) & (xs <= hi + 1e-9)] = 1
        mask[self.index(k)] = 1
        return mask

    def observation(self, j: int) -> NDArray[np.float32]:
        st, p = self.state, self.params
        span = max(abs(self.offsets()).max(), 1e-9)
        dx = (st.bases[:, 0] - nominal_bases(st.plan)[:, 0]) / span
        work = np.array([st.cities.sites.service_time[list(s)].sum() for s in st.seqs])
        share = work / work.sum() if work.sum() > 0 else work
        k = p.robots[j]
        vec = np.r_[float(j in self.actors()), float(self.starting), dx[k],
                    len(st.events) / p.max_events, schedule_of(st).efficiency, share, dx]
        return np.clip(vec, -1, 1).astype(np.float32)

    def step(self, chosen: dict[int, int], n_masked: int
             ) -> tuple[dict[str, float], dict[str, object]]:
        """Play the actors' candidates (agent index → candidate; a masked one is replaced by
        where the robot stands): reward terms and info."""
        p, plan = self.params, self.state.plan
        before = schedule_of(self.state).efficiency
        xs = {p.robots[j]: self._nominal_x(p.robots[j]) + float(self.offsets()[c])
              for j, c in chosen.items()}
        if self.starting:
            bases = self.state.bases.copy()
            for k, x in xs.items():
                bases[k, 0] = x
            moved = int(np.sum(bases[:, 0] != self.state.bases[:, 0]))
            self.state = leftover_state(plan, self.failures, bases, nominal=self.state.nominal)
            info: dict[str, object] = {"phase": "start", "event_time": self.state.nominal.end,
                                       "mover": ""}
            self.starting = False
        else:
            assert self.event is not None
            k, t_c = self.event
            self.state = apply_event(self.state, k, t_c, xs.get(k), p.rail_speed)
            ev = self.state.events[-1]
            moved = int(ev.base_x_after != ev.base_x_before)
            info = {"phase": "event", "event_time": t_c, "mover": f"irb120_{k}"}
        self.event = next_event(self.state)
        if len(self.state.events) >= p.max_events:
            self.event = None
        after = schedule_of(self.state).efficiency
        terms = {
            "reward_efficiency": p.efficiency_weight * p.costs.p_w * (after - before)
            * p.reward_scale,
            "reward_mobility": -p.mobility_weight * rail_cost_per_wing(p.costs)
            * p.reward_scale * moved,
            "reward_invalid": -p.invalid_weight * n_masked}
        return terms, {**info, "efficiency": after, "moved": bool(moved)}

    def efficiency(self) -> float:
        """Eq. 3.4 of the schedule as planned now."""
        return schedule_of(self.state).efficiency

    def ansi(self, profile: str, coa: int) -> str:
        st = self.state
        phase = "start: choose bases" if self.starting else f"events {len(st.events)}/" \
            f"{self.params.max_events}"
        lines = [f"wing_mobility_v0 {profile} COA {coa}: {phase}, efficiency "
                 f"{self.efficiency():.4f}"]
        for k, r in enumerate(st.plan.cell.robots):
            work = st.cities.sites.service_time[list(st.seqs[k])].sum()
            mark = " <- first to finish" if not self.starting and self.event and \
                self.event[0] == k else ""
            lines.append(f"  {r.name}: base x {st.bases[k, 0]:6.2f} ft, remaining "
                         f"{work:7.0f} s in {len(st.seqs[k])} cities{mark}")
        return "\n".join(lines)
