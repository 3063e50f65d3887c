"""``wing_mobility_v0``: rail-mounted wing robots choose base offsets at re-optimisation
events (seed B Ch. 4, §4.4.2-4.4.3). The core model is envs/wing/mobility.py."""

from __future__ import annotations

import functools
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from assemblyzoo.envs.actions import (
    PZ_RENDER_MODES,
    StrictOrderEnforcingWrapper,
    check_action,
    check_render_mode,
    ended_error,
)
from assemblyzoo.errors import InvalidActionError

__all__ = ["env", "parallel_env", "raw_env"]


@functools.cache
def _plan(coa: int) -> Any:
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.two_stage import nominal_plan

    return nominal_plan(wing_cell(coa))


class raw_env(ParallelEnv):  # noqa: N801  (PettingZoo naming)
    """Rail mobility of the wing cell.

    ## Description
    One episode is one wing case of seed B Ch. 4: the nominal stage runs under failures drawn
    from ``profile``, the leftover stage is scheduled by the Ch. 3 market; then, each time the
    first robot finishes its leftover schedule (a re-optimisation event), CitySplit cuts the
    cities in service and a new market re-balances the remainders (§4.4.3). Before that market
    runs, the first-to-finish robot may move its base along its rail (§4.4.2).

    ## Action Space
    ``Discrete(2 increments + 1)`` per agent: the candidate base x = nominal x + (a - increments)
    * 10/12 ft (seed B §4.5.1). Only the first-to-finish robot may choose freely (within the
    rail limits, ``action_mask``); every other agent's mask allows only its current position.

    ## Observation Space
    ``Dict(observation=Box(-1, 1, (4 + 2 R,), float32), action_mask=Box(0, 1, (n_cand,),
    int8))``: [this agent is the mover, own base offset / max offset, events so far /
    max_events, current efficiency, per robot its share of the remaining planned work, per
    robot its base offset / max offset].

    ## Rewards
    Shared by all agents at each event: ``efficiency`` = efficiency_weight * p_w * (eps after
    - eps before) * reward_scale (eq. 4.3 for one wing) and ``mobility`` = -mobility_cost_weight
    * (rail cost per wing, eq. 4.4 spread over t_m) * reward_scale if a robot moved, and
    ``invalid`` = -invalid_penalty per masked action in ``masked_action="penalty"`` mode (the
    robot then stays put). The terms are in ``info["reward_<term>"]`` and add up to the
    reward exactly.

    ## Starting State
    A case drawn with the env's RNG (``reset(seed)``), at its first event, bases nominal.

    ## Episode End
    Terminated after ``max_events`` events or when no robot is left to finish before another;
    truncated after ``max_cycles`` steps if that comes first (one step = one event = one
    cycle: every agent acts once). A step after the end raises ``EpisodeEndedError``.

    ## Arguments
    ``profile`` ("ch4-1".."ch4-5"), ``coa`` (1-5), ``rails`` ("all" or "one": robots 2 and 4
    only), ``max_events``, ``increments``, ``rail_limits`` ((lo, hi) ft or None),
    ``rail_speed`` (ft/s), ``efficiency_weight``, ``mobility_cost_weight``, ``reward_scale``,
    ``masked_action`` ("penalty", the default, because PettingZoo's samplers
    (``parallel_seed_test``) and plain RL algorithms ignore masks: a
    masked action costs ``invalid_penalty`` and keeps the robot in place; or "raise":
    ``InvalidActionError``), ``invalid_penalty``, ``max_cycles`` (int, default 10 000;
    PettingZoo's utilities set it), ``render_mode`` (None | "human": prints the text view at
    every step, ``render()`` returns None | "ansi" | "rgb_array": the MuJoCo cell, robots
    on their current bases). An action outside the space (an integer of any size), of a
    non-integer type, or a missing agent's action raises ``ValueError``. In the AEC form
    (``env()``) each agent's action is checked when that agent steps, not when the cycle's
    last agent does.

    ## Version History
    * v0: initial version.
    * v0, revised with the PettingZoo conventions (issue 15; kept as v0 since nothing was
      released): ``masked_action`` defaults to "penalty" (was "raise"), ``max_cycles``
      (truncation), the "human" render mode, the AEC form checks each action at once, an
      integer beyond int64 is a ``ValueError`` (was ``OverflowError``), and a step after the
      end raises ``EpisodeEndedError``.
    """

    metadata = {"name": "wing_mobility_v0", "render_modes": PZ_RENDER_MODES,
                "is_parallelizable": True, "render_fps": 1}

    def __init__(self, profile: str = "ch4-5", coa: int = 1, rails: str = "all",
                 max_events: int = 3, increments: int = 5,
                 rail_limits: tuple[float, float] | None = None, rail_speed: float = 1.0,
                 efficiency_weight: float = 1.0, mobility_cost_weight: float = 1.0,
                 reward_scale: float = 1e-6, masked_action: str = "penalty",
                 invalid_penalty: float = 0.1, render_mode: str | None = None,
                 max_cycles: int = 10_000) -> None:
        if rails not in ("all", "one"):
            raise ValueError(f"rails must be 'all' or 'one', got {rails!r}")
        check_render_mode(render_mode, self.metadata["render_modes"])
        if masked_action not in ("raise", "penalty"):
            raise ValueError(f"masked_action must be 'raise' or 'penalty', got {masked_action!r}")
        if max_events < 1 or increments < 0 or max_cycles < 1:
            raise ValueError("max_events and max_cycles must be >= 1 and increments >= 0")
        self.max_cycles = int(max_cycles)
        self.profile, self.coa, self.rails = profile, coa, rails
        self.max_events, self.increments = max_events, increments
        self.rail_limits, self.rail_speed = rail_limits, rail_speed
        self.efficiency_weight, self.mobility_cost_weight = efficiency_weight, mobility_cost_weight
        self.reward_scale, self.render_mode = reward_scale, render_mode
        self.masked_action, self.invalid_penalty = masked_action, invalid_penalty
        self.robots = (1, 3) if rails == "one" else (0, 1, 2, 3)
        self.possible_agents = [f"irb120_{k}" for k in self.robots]
        self.agents: list[str] = []
        n_cand = 2 * increments + 1
        self._obs_space = {a: gymnasium.spaces.Dict({
            "observation": gymnasium.spaces.Box(-1.0, 1.0, (12,), np.float32),
            "action_mask": gymnasium.spaces.Box(0, 1, (n_cand,), np.int8)})
            for a in self.possible_agents}
        self._act_space = {a: gymnasium.spaces.Discrete(n_cand) for a in self.possible_agents}
        self.np_random, self._state, self._event = None, None, None
        self._scene: Any = None

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._obs_space[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._act_space[agent]

    # --- core -----------------------------------------------------------------------------
    def _offsets(self) -> np.ndarray:
        from assemblyzoo.planners.scheduling.base_placement import candidate_offsets

        return candidate_offsets(self.increments)

    def _index(self, k: int) -> int:
        from assemblyzoo.envs.wing.mobility import nominal_bases

        dx = self._state.bases[k, 0] - nominal_bases(self._state.plan)[k, 0]
        return int(np.argmin(np.abs(self._offsets() - dx)))

    def _mask(self, k: int) -> np.ndarray:
        mask = np.zeros(2 * self.increments + 1, np.int8)
        if self._event is not None and self._event[0] == k:
            from assemblyzoo.envs.wing.mobility import nominal_bases

            xs = nominal_bases(self._state.plan)[k, 0] + self._offsets()
            lo, hi = self.rail_limits or (-np.inf, np.inf)
            mask[(xs >= lo - 1e-9) & (xs <= hi + 1e-9)] = 1
        mask[self._index(k)] = 1
        return mask

    def _observe(self) -> dict[str, dict[str, np.ndarray]]:
        from assemblyzoo.envs.wing.mobility import nominal_bases, schedule_of

        st = self._state
        span = max(abs(self._offsets()).max(), 1e-9)
        dx = (st.bases[:, 0] - nominal_bases(st.plan)[:, 0]) / span
        work = np.array([st.cities.service_time[list(s)].sum() for s in st.seqs])
        share = work / work.sum() if work.sum() > 0 else work
        eff = schedule_of(st).efficiency
        out = {}
        for a, k in zip(self.possible_agents, self.robots, strict=True):
            mover = float(self._event is not None and self._event[0] == k)
            vec = np.r_[mover, dx[k], len(st.events) / self.max_events, eff, share, dx]
            out[a] = {"observation": np.clip(vec, -1, 1).astype(np.float32),
                      "action_mask": self._mask(k)}
        return out

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict, dict]:
        from assemblyzoo.envs.wing.failures import sample_failures
        from assemblyzoo.envs.wing.mobility import leftover_state, next_event

        if seed is not None or self.np_random is None:
            self.np_random, _ = seeding.np_random(seed)
        plan = _plan(self.coa)
        while True:  # a case with at least one event (virtually every case)
            failures = sample_failures(self.profile, plan.cell.n_robots, self.np_random)
            self._state = leftover_state(plan, failures)
            self._event = next_event(self._state)
            if self._event is not None:
                break
        self.agents = list(self.possible_agents)
        return self._observe(), {a: {} for a in self.agents}

    def check_agent_action(self, agent: str, action: Any) -> tuple[int, bool]:
        """(the index agent ``agent`` plays, whether ``action`` was masked): ValueError for
        an action outside the space or not an integer, InvalidActionError for a masked one
        with ``masked_action="raise"``; with "penalty" a masked action plays the robot's
        current position."""
        if not self.agents:
            raise ended_error("wing_mobility_v0")
        if agent not in self.agents:
            raise ValueError(f"{agent!r} is not a live agent; agents are {self.agents}")
        k = self.robots[self.possible_agents.index(agent)]
        try:
            act = check_action(action, int(self.action_space(agent).n))
        except ValueError as err:
            raise ValueError(f"{agent}: {err}") from None
        if self._mask(k)[act]:
            return act, False
        if self.masked_action == "raise":
            raise InvalidActionError(
                f"{agent}: action {act} is masked (only the first-to-finish robot may move, "
                "within the rail limits); pick an index where action_mask is 1, or pass "
                "masked_action='penalty'")
        return self._index(k), True  # documented penalty mode: the robot stays put

    def _check(self, actions: dict[str, Any]) -> tuple[dict[int, int], int]:
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        chosen, n_masked = {}, 0
        for a, k in zip(self.possible_agents, self.robots, strict=True):
            chosen[k], masked = self.check_agent_action(a, actions[a])
            n_masked += masked
        return chosen, n_masked

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        from assemblyzoo.envs.wing.cost_model import CostParams, rail_cost_per_wing
        from assemblyzoo.envs.wing.mobility import (
            apply_event,
            next_event,
            nominal_bases,
            schedule_of,
        )

        if self._state is None or not self.agents:
            raise ended_error("wing_mobility_v0", self._state is not None)
        chosen, n_masked = self._check(actions)
        k, t_c = self._event
        before = schedule_of(self._state).efficiency
        x = None
        if k in chosen:
            x = float(nominal_bases(self._state.plan)[k, 0] + self._offsets()[chosen[k]])
        self._state = apply_event(self._state, k, t_c, x, self.rail_speed)
        after = schedule_of(self._state).efficiency
        ev = self._state.events[-1]
        moved = ev.base_x_after != ev.base_x_before
        params = CostParams()
        r_eff = self.efficiency_weight * params.p_w * (after - before) * self.reward_scale
        r_mob = -self.mobility_cost_weight * rail_cost_per_wing(params) * self.reward_scale \
            if moved else 0.0
        r_inv = -self.invalid_penalty * n_masked
        reward = r_eff + r_mob + r_inv
        self._event = next_event(self._state)
        done = self._event is None or len(self._state.events) >= self.max_events
        trunc = not done and len(self._state.events) >= self.max_cycles
        if done or trunc:
            self._event = None
        obs = self._observe()
        info = {"reward_efficiency": r_eff, "reward_mobility": r_mob, "reward_invalid": r_inv,
                "efficiency": after,
                "event_time": t_c, "mover": f"irb120_{k}", "moved": bool(moved)}
        agents = list(self.agents)
        if done or trunc:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return (obs, dict.fromkeys(agents, reward), dict.fromkeys(agents, done),
                dict.fromkeys(agents, trunc), {a: dict(info) for a in agents})

    def final_efficiency(self) -> float:
        """Eq. 3.4 of the schedule as planned now."""
        from assemblyzoo.envs.wing.mobility import schedule_of

        return schedule_of(self._state).efficiency

    def render(self) -> Any:
        if self.render_mode is None or self._state is None:
            return None
        if self.render_mode == "rgb_array":
            return self._render_rgb()
        if self.render_mode == "human":
            print(self._ansi())
            return None
        return self._ansi()

    def _ansi(self) -> str:
        from assemblyzoo.envs.wing.mobility import schedule_of

        st = self._state
        lines = [f"wing_mobility_v0 {self.profile} COA {self.coa}: events {len(st.events)}/"
                 f"{self.max_events}, efficiency {schedule_of(st).efficiency:.4f}"]
        for k, r in enumerate(st.plan.cell.robots):
            work = st.cities.service_time[list(st.seqs[k])].sum()
            mark = " <- first to finish" if self._event and self._event[0] == k else ""
            lines.append(f"  {r.name}: base x {st.bases[k, 0]:6.2f} ft, remaining "
                         f"{work:7.0f} s in {len(st.seqs[k])} cities{mark}")
        return "\n".join(lines)

    def _render_rgb(self) -> Any:
        """The MuJoCo cell with every robot on its current base (arms parked)."""
        import dataclasses

        from assemblyzoo.envs.wing.viewer import render_targets

        st = self._state
        key = tuple(np.round(st.bases, 9).ravel().tolist())
        scene = self._scene[1] if self._scene is not None and self._scene[0] == key else None
        robots = tuple(dataclasses.replace(r, base=(float(b[0]), float(b[1])))
                       for r, b in zip(st.plan.cell.robots, st.bases, strict=True))
        cell = dataclasses.replace(st.plan.cell, robots=robots)
        image, scene = render_targets(cell, [None] * len(robots), scene)
        self._scene = (key, scene)
        return image

    def close(self) -> None:
        self._scene = None


def parallel_env(**kwargs: Any) -> raw_env:
    """The Parallel env (PettingZoo convention)."""
    return raw_env(**kwargs)


class _AecView(parallel_to_aec_wrapper):
    """PettingZoo's AEC view of the Parallel env, checking each agent's action when that
    agent steps (PettingZoo's own view passes them on when the cycle's last agent steps)."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            self.env.check_agent_action(agent, action)
        super().step(action)


def env(**kwargs: Any) -> Any:
    """The AEC view of the Parallel env (PettingZoo convention), with an order-enforcing
    wrapper that raises on a step after the end."""
    return StrictOrderEnforcingWrapper(_AecView(raw_env(**kwargs)))
