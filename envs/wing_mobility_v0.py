"""``wing_mobility_v0``: rail-mounted wing robots choose base offsets at the start of the
leftover stage and at re-optimisation events (seed B Ch. 4, §4.4.2-4.4.3). The core is
envs/wing/mobility_core.py."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding

from assemblyzoo.envs.turn_based import TurnBasedEnv, pettingzoo_forms, pz_metadata
from assemblyzoo.envs.wing.mobility_core import MobilityCore, MobilityParams, observation_size

__all__ = ["env", "parallel_env", "raw_env", "raw_parallel_env"]


DOC = """

    ## Description
    One episode is one wing case of seed B Ch. 4: the nominal stage runs under failures drawn
    from ``profile``. With ``start="choose"`` (the default) every rail robot first picks its
    base (the pre-placed reading of §4.4.2), and the leftover stage is scheduled by the Ch. 3
    market at those bases; then, each time the first robot finishes its leftover schedule (a
    re-optimisation event), CitySplit cuts the cities in service and a new market re-balances
    the remainders (§4.4.3). Before that market runs, the first-to-finish robot may move its
    base along its rail (§4.4.2). The core is envs/wing/mobility_core.py; the forms are
    envs/turn_based.py (one cycle = one decision, every agent steps once per cycle).

    ## Action Space
    ``Discrete(2 increments + 1)`` per agent: the candidate base x = nominal x + (a - increments)
    * 10/12 ft (seed B §4.5.1). The acting robots (every rail robot at the start, the
    first-to-finish robot at an event) may choose freely within the rail limits
    (``action_mask``); every other agent passes: its mask allows only its current position.

    ## Observation Space
    ``Dict(observation=Box(-1, 1, (5 + 2 R,), float32), action_mask=Box(0, 1, (n_cand,),
    int8))``: [this agent acts now, the start decision is pending, own base offset / max
    offset, events so far / max_events, current efficiency, per robot its share of the
    remaining planned work, per robot its base offset / max offset].

    ## Rewards
    Shared by all agents at each event: ``efficiency`` = efficiency_weight * p_w * (eps after
    - eps before) * reward_scale (eq. 4.3 for one wing) and ``mobility`` = -mobility_weight
    * (rail cost per wing, eq. 4.4 spread over t_m) * reward_scale if a robot moved, and
    ``invalid`` = -invalid_weight per masked action in ``masked_action="penalty"`` mode (the
    robot then stays put). The terms are in ``info["reward_<term>"]`` and add up to the
    reward exactly.

    ## Starting State
    A case drawn with the env's RNG (``reset(seed)``), bases nominal, at the start decision
    (``start="choose"``) or at its first event (``start="nominal"``).

    ## Episode End
    Terminated after ``max_events`` events or when no robot is left to finish before another;
    truncated after ``max_cycles`` steps if that comes first (one step = one decision = one
    cycle: every agent acts once). A step after the end raises ``EpisodeEndedError``.

    ## Arguments
    ``profile`` ("ch4-1".."ch4-5"), ``coa`` (1-5), ``rails`` ("all" or "one": robots 2 and 4
    only), ``start`` ("choose" | "nominal"), ``max_events``, ``increments``,
    ``rail_limits`` ((lo, hi) ft or None), ``rail_speed`` (ft/s), ``efficiency_weight``,
    ``mobility_weight``, ``reward_scale``,
    ``masked_action`` ("penalty", the default, because PettingZoo's samplers
    (``parallel_seed_test``) and plain RL algorithms ignore masks: a
    masked action costs ``invalid_weight`` and keeps the robot in place; or "raise":
    ``InvalidActionError``), ``invalid_weight``, ``max_cycles`` (int, default 10 000;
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
    * v0, revised with the turn-based forms (issues 15-16): the start decision (``start="choose"``,
      the default: episodes have at least four decisions, so PettingZoo's ``max_cycles_test``
      holds), a 13-entry observation (the start flag), the logic in ``envs/wing/mobility_core.py``,
      ``raw_env`` is the AEC form of ``raw_parallel_env``; ``mobility_weight`` and
      ``invalid_weight`` (were ``mobility_cost_weight``, ``invalid_penalty``: ``<term>_weight``).
"""


class raw_parallel_env(TurnBasedEnv):  # noqa: N801  (PettingZoo naming)
    __doc__ = "Rail mobility of the wing cell, as a parallel game.\n" + DOC

    metadata = pz_metadata("wing_mobility_v0", render_fps=1)

    def __init__(self, profile: str = "ch4-5", coa: int = 1, rails: str = "all",
                 start: str = "choose", max_events: int = 3, increments: int = 5,
                 rail_limits: tuple[float, float] | None = None, rail_speed: float = 1.0,
                 efficiency_weight: float = 1.0, mobility_weight: float = 1.0,
                 reward_scale: float = 1e-6, masked_action: str = "penalty",
                 invalid_weight: float = 0.1, render_mode: str | None = None,
                 max_cycles: int = 10_000) -> None:
        if rails not in ("all", "one"):
            raise ValueError(f"rails must be 'all' or 'one', got {rails!r}")
        if start not in ("choose", "nominal"):
            raise ValueError(f"start must be 'choose' or 'nominal', got {start!r}")
        if max_events < 1 or increments < 0:
            raise ValueError("max_events must be >= 1 and increments >= 0")
        self._setup(masked_action=masked_action, render_mode=render_mode,
                    max_cycles=max_cycles)
        self.profile, self.coa, self.rails = profile, coa, rails
        self.params = MobilityParams(
            robots=(1, 3) if rails == "one" else (0, 1, 2, 3), start=start,
            max_events=int(max_events), increments=int(increments), rail_limits=rail_limits,
            rail_speed=float(rail_speed), efficiency_weight=float(efficiency_weight),
            mobility_weight=float(mobility_weight),
            reward_scale=float(reward_scale), invalid_weight=float(invalid_weight))
        self.possible_agents = [f"irb120_{k}" for k in self.params.robots]
        self._spaces(observation_size(4), 2 * increments + 1, low=-1.0)
        self.np_random: Any = None

    def _new_core(self, seed: int | None) -> MobilityCore:
        if seed is not None or self.np_random is None:
            self.np_random, _ = seeding.np_random(seed)
        from assemblyzoo.envs.wing.spia_case import plan_for

        return MobilityCore.new(plan_for(self.coa), self.profile, self.np_random, self.params)

    def _actors(self) -> tuple[int, ...]:
        return self.core.actors()

    def _observation(self, k: int) -> np.ndarray:
        return self.core.observation(k)

    def _mask(self, k: int) -> np.ndarray:
        return self.core.mask(k)

    def _masked_message(self, k: int, action: int) -> str:
        return ("only the acting robots (every rail robot at the start, the first to finish "
                "at an event) may move, within the rail limits; pick an index where "
                "action_mask is 1, or pass masked_action='penalty'")

    def _play(self, actions: dict[int, int], masked: set[int]
              ) -> tuple[dict[str, float], dict[str, Any]]:
        """The actors' candidates; a masked one stays put (the documented penalty)."""
        chosen = {j: (self.core.index(self.params.robots[j]) if j in masked else c)
                  for j, c in actions.items()}
        return self.core.step(chosen, len(masked))

    def _done(self) -> bool:
        return self.core.done

    def final_efficiency(self) -> float:
        """Eq. 3.4 of the schedule as planned now."""
        return self.core.efficiency()

    def _ansi(self) -> str:
        return self.core.ansi(self.profile, self.coa)

    def _render_rgb(self) -> Any:
        """The MuJoCo cell with every robot on its current base (arms parked)."""
        import dataclasses

        from assemblyzoo.envs.wing.viewer import render_targets

        st = self.core.state
        key = tuple(np.round(st.bases, 9).ravel().tolist())
        scene = self._scene[1] if self._scene is not None and self._scene[0] == key else None
        robots = tuple(dataclasses.replace(r, base=(float(b[0]), float(b[1])))
                       for r, b in zip(st.plan.cell.robots, st.bases, strict=True))
        cell = dataclasses.replace(st.plan.cell, robots=robots)
        image, scene = render_targets(cell, [None] * len(robots), scene)
        self._scene = (key, scene)
        return image


raw_env, env, parallel_env = pettingzoo_forms(
    raw_parallel_env, "Rail mobility of the wing cell, as an AEC game.\n" + DOC)
