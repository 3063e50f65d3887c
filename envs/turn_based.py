"""The PettingZoo forms of the suite's turn-based games, written once
(docs/envs.md#turn-based-games).

The three PettingZoo envs are games where, at each decision, some agents act (SPIA's next
bidder, the youBot holding the chair, the first-to-finish wing robot) and the others wait.
Each env supplies a small :class:`TurnBasedEnv` subclass over its pure core (the hooks below);
this module gives it both PettingZoo forms:

* the **parallel form** (:class:`TurnBasedEnv` itself): one ``step`` is one decision, every
  live agent submits an action, the actors' actions are played;
* the **AEC form** (:class:`TurnBasedAEC`): PettingZoo's own parallel → AEC conversion, so one
  cycle (every agent steps once, in index order) is the same decision; each agent's action
  is checked when that agent steps, not when the cycle's last agent does.

DECISION (PettingZoo is silent on turn-based games with ``max_cycles``): a cycle is one
decision in both forms and every agent has a turn in every cycle; an agent that does not act
in a decision passes, and its ``action_mask`` offers only the pass (its documented no-op:
regrasp for a youBot that does not hold the chair, the current base for a wing robot that does
not move; every id for a SPIA robot that is not bidding, none of which has an effect). So
``max_cycles`` truncates both forms after the same decision, each agent steps exactly
``max_cycles`` times, and PettingZoo's ``max_cycles_test`` holds.

Every agent's action is checked against its own mask: with ``masked_action="raise"`` a masked
action raises :class:`~assemblyzoo.errors.InvalidActionError`; otherwise the env's documented
mode applies (a penalty term, or the class representative's outcome).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import gymnasium
import numpy as np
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

__all__ = ["PZ_RENDER_MODES", "TurnBasedAEC", "TurnBasedEnv", "make_aec",
           "pettingzoo_forms", "pz_metadata"]


def pz_metadata(name: str, render_fps: int) -> dict[str, Any]:
    """The ``metadata`` of a PettingZoo env of the suite."""
    return {"name": name, "render_modes": PZ_RENDER_MODES, "is_parallelizable": True,
            "render_fps": render_fps}


class TurnBasedEnv(ParallelEnv):
    """Parallel form of a turn-based game over a core.

    A subclass sets ``metadata`` (with ``"name"``), ``possible_agents``, ``n_actions`` and
    ``observation_size`` in ``__init__`` (after calling :meth:`_setup`), and implements the
    hooks: ``_new_core(seed)`` (start an episode, return its core), ``_actors()`` (indices of
    the agents whose actions are played now), ``_observation(k)``, ``_mask(k)``,
    ``_masked_message(k, action)``, ``_play(actions, masked)`` (play the actors' actions; the
    set of agents whose action was masked; return the reward terms ``reward_<term>`` and the
    info of this decision), ``_done()``, ``_ansi()`` and ``_render_rgb()``; optionally
    ``_reset_info()`` and ``_core_truncated()``.
    """

    metadata: ClassVar[dict[str, Any]] = {}
    masked_modes: ClassVar[tuple[str, ...]] = ("penalty", "raise")

    def _setup(self, *, masked_action: str, render_mode: str | None, max_cycles: int) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        if masked_action not in self.masked_modes:
            raise ValueError(f"masked_action must be one of {list(self.masked_modes)}, "
                             f"got {masked_action!r}")
        if int(max_cycles) < 1:
            raise ValueError(f"max_cycles must be >= 1, got {max_cycles}")
        self.masked_action, self.render_mode = masked_action, render_mode
        self.max_cycles, self._cycles = int(max_cycles), 0
        self.agents: list[str] = []
        self.core: Any = None
        self._scene: Any = None

    def _spaces(self, observation_size: int, n_actions: int, low: float = 0.0,
                high: float = 1.0) -> None:
        self.n_actions = int(n_actions)
        self._obs_space = gymnasium.spaces.Dict({
            "observation": gymnasium.spaces.Box(low, high, (observation_size,), np.float32),
            "action_mask": gymnasium.spaces.Box(0, 1, (n_actions,), np.int8)})
        self._act_space = gymnasium.spaces.Discrete(n_actions)

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._act_space

    # --- hooks with defaults ------------------------------------------------------------------
    def _reset_info(self) -> dict[str, Any]:
        return {}

    def _core_truncated(self) -> bool:
        return False

    # --- the game ------------------------------------------------------------------------------
    @property
    def _name(self) -> str:
        return str(self.metadata["name"])

    def _observe(self, agent: str) -> dict[str, np.ndarray]:
        k = self.possible_agents.index(agent)
        return {"observation": self._observation(k), "action_mask": self._mask(k)}

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        self.core = self._new_core(seed)
        self._cycles = 0
        self.agents = [] if self._done() else list(self.possible_agents)
        info = self._reset_info()
        return ({a: self._observe(a) for a in self.agents},
                {a: dict(info) for a in self.agents})

    def check_agent_action(self, agent: str, action: Any) -> tuple[int, bool]:
        """(the checked action of ``agent``, whether its mask excludes it): ValueError for an
        action outside the space or of a non-integer type, InvalidActionError for a masked
        one with ``masked_action="raise"``."""
        if self.core is None or not self.agents:
            raise ended_error(self._name, self.core is not None)
        if agent not in self.agents:
            raise ValueError(f"{agent!r} is not a live agent; agents are {self.agents}")
        try:
            act = check_action(action, self.n_actions)
        except ValueError as err:
            raise ValueError(f"{agent}: {err}") from None
        k = self.possible_agents.index(agent)
        masked = not self._mask(k)[act]
        if masked and self.masked_action == "raise":
            raise InvalidActionError(f"{agent}: action {act} is masked: "
                                     f"{self._masked_message(k, act)}")
        return act, masked

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self.core is None or not self.agents:
            raise ended_error(self._name, self.core is not None)
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        checked = {a: self.check_agent_action(a, actions[a]) for a in self.agents}
        actors = self._actors()
        played = {k: checked[self.possible_agents[k]][0] for k in actors}
        masked = {self.possible_agents.index(a) for a, (_, m) in checked.items() if m}
        terms, info = self._play(played, masked)
        self._cycles += 1
        reward = float(sum(terms.values()))
        done = self._done()
        trunc = not done and (self._cycles >= self.max_cycles or self._core_truncated())
        agents = list(self.agents)
        obs = {a: self._observe(a) for a in agents}
        info = {**terms, **info}
        if done or trunc:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return (obs, dict.fromkeys(agents, reward), dict.fromkeys(agents, done),
                dict.fromkeys(agents, trunc), {a: dict(info) for a in agents})

    def render(self) -> Any:
        if self.render_mode is None or self.core is None:
            return None
        if self.render_mode == "human":
            print(self._ansi())
            return None
        if self.render_mode == "ansi":
            return self._ansi()
        return self._render_rgb()

    def close(self) -> None:
        self._scene = None

    # hooks without defaults (documented in the class docstring)
    def _new_core(self, seed: int | None) -> Any: raise NotImplementedError
    def _actors(self) -> tuple[int, ...]: raise NotImplementedError
    def _observation(self, k: int) -> np.ndarray: raise NotImplementedError
    def _mask(self, k: int) -> np.ndarray: raise NotImplementedError
    def _masked_message(self, k: int, action: int) -> str: raise NotImplementedError
    def _done(self) -> bool: raise NotImplementedError
    def _ansi(self) -> str: raise NotImplementedError
    def _render_rgb(self) -> Any: raise NotImplementedError

    def _play(self, actions: dict[int, int], masked: set[int]
              ) -> tuple[dict[str, float], dict[str, Any]]:
        raise NotImplementedError


class TurnBasedAEC(parallel_to_aec_wrapper):
    """AEC form of a :class:`TurnBasedEnv` (PettingZoo's conversion), checking each agent's
    action when that agent steps. A subclass names its ``parallel_class``; ``raw_env(**kw)``
    then builds the parallel env with the same arguments."""

    parallel_class: ClassVar[type[TurnBasedEnv]]

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(self.parallel_class(**kwargs))

    @property
    def core(self) -> Any:
        """The episode's core (read-only access for tests and policies)."""
        return self.env.core

    def step(self, action: Any) -> None:
        if not hasattr(self, "_actions") or not self.agents:
            raise ended_error(str(self.metadata["name"]), hasattr(self, "_actions"))
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            self.env.check_agent_action(agent, action)
        super().step(action)


def make_aec(aec_class: type[TurnBasedAEC], **kwargs: Any) -> Any:
    """``env()``: the AEC form wrapped to raise on a step after the end (PettingZoo's own
    order-enforcing wrapper only warns). No AssertOutOfBoundsWrapper: the env rejects an
    out-of-space action itself with the documented ``ValueError``."""
    return StrictOrderEnforcingWrapper(aec_class(**kwargs))


def pettingzoo_forms(parallel_class: type[TurnBasedEnv], aec_doc: str
                     ) -> tuple[type[TurnBasedAEC], Callable[..., Any], Callable[..., Any]]:
    """``raw_env`` (the AEC class), ``env()`` and ``parallel_env()`` of a module, as
    PettingZoo's own env modules expose them, for the parallel class ``parallel_class``."""
    raw = type("raw_env", (TurnBasedAEC,), {
        "__doc__": aec_doc, "metadata": parallel_class.metadata,
        "parallel_class": parallel_class, "__module__": parallel_class.__module__})

    def env(**kwargs: Any) -> Any:
        """The AEC env with an order-enforcing wrapper that raises on a step after the end."""
        return make_aec(raw, **kwargs)

    def parallel_env(**kwargs: Any) -> TurnBasedEnv:
        """The parallel form (native)."""
        return parallel_class(**kwargs)

    for f in (env, parallel_env):
        f.__module__ = parallel_class.__module__
    return raw, env, parallel_env
