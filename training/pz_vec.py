"""A PettingZoo parallel env as an SB3 ``VecEnv`` with parameter sharing (extra ``[rl]``).

Every agent of one parallel env is one sub-env slot (slot ``i`` = ``possible_agents[i]``), so a
single SB3 policy acts for all of them. A slot's observation is the agent's ``"observation"``
array; its ``"action_mask"`` is kept aside and served by ``action_masks()`` and by
``env_method("action_masks")``, which is what sb3-contrib's ``get_action_masks`` calls, so
``MaskablePPO`` samples only valid actions. ``step_async`` / ``step_wait`` gather every slot's
action into one parallel ``step``; when the episode ends (the ``agents`` list empties) every
slot is done, its ``info`` carries ``terminal_observation`` (and ``TimeLimit.truncated``), and
the env resets itself. The first reset uses the VecEnv's seed (``seed()`` or the constructor's
``seed``); later resets continue the env's own RNG, so a run is deterministic for a seed.

An agent that leaves before the others ("black death") reports ``done`` once, then shows a
zero observation, an all-valid mask and reward 0 until the episode ends; none of the
assemblyzoo envs does this (their agents all finish together).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

__all__ = ["PettingZooVecEnv"]

#: resets in a row that may yield an episode without agents before giving up
MAX_EMPTY_RESETS = 1000


class PettingZooVecEnv(VecEnv):
    """Parameter sharing over the agents of ``par_env`` (a PettingZoo ``ParallelEnv``).

    All agents must share one observation space (a ``Dict`` with ``"observation"`` and
    optionally ``"action_mask"``, or a plain array space) and one ``Discrete`` action space.
    """

    def __init__(self, par_env: Any, seed: int | None = None) -> None:
        self.par_env = par_env
        self.agent_names: list[str] = list(par_env.possible_agents)
        if not self.agent_names:
            raise ValueError("the parallel env has no possible_agents")
        first = self.agent_names[0]
        obs_space = par_env.observation_space(first)
        act_space = par_env.action_space(first)
        for a in self.agent_names[1:]:
            if par_env.observation_space(a) != obs_space or par_env.action_space(a) != act_space:
                raise ValueError(f"parameter sharing needs identical spaces; {a} differs "
                                 f"from {first}")
        if not isinstance(act_space, gymnasium.spaces.Discrete):
            raise ValueError(f"the action space must be Discrete, got {act_space}")
        self._dict_obs = isinstance(obs_space, gymnasium.spaces.Dict)
        if self._dict_obs:
            if "observation" not in obs_space.spaces:
                raise ValueError("a Dict observation space needs an 'observation' key")
            inner = obs_space["observation"]
        else:
            inner = obs_space
        self.n_actions = int(act_space.n)
        self._actions: np.ndarray | None = None
        self._masks = np.ones((len(self.agent_names), self.n_actions), dtype=bool)
        self._live: list[bool] = [False] * len(self.agent_names)
        self._pending_seed = seed
        super().__init__(len(self.agent_names), inner, act_space)

    # -- observations and masks -------------------------------------------------------------
    def _split(self, agent_obs: Any) -> tuple[np.ndarray, np.ndarray]:
        if self._dict_obs:
            obs = np.asarray(agent_obs["observation"], dtype=self.observation_space.dtype)
            raw = agent_obs.get("action_mask")
            mask = (np.ones(self.n_actions, bool) if raw is None
                    else np.asarray(raw).astype(bool).reshape(self.n_actions))
        else:
            obs = np.asarray(agent_obs, dtype=self.observation_space.dtype)
            mask = np.ones(self.n_actions, bool)
        return obs.copy(), mask

    def _gather(self, obs: dict[str, Any]) -> np.ndarray:
        out = np.zeros((self.num_envs, *(self.observation_space.shape or ())),
                       dtype=self.observation_space.dtype)
        for i, a in enumerate(self.agent_names):
            if a in obs:
                out[i], self._masks[i] = self._split(obs[a])
            else:
                self._masks[i] = True
        return out

    def action_masks(self) -> np.ndarray:
        """The current (num_envs, n_actions) boolean masks, one row per agent slot."""
        return self._masks.copy()

    # -- reset / step ------------------------------------------------------------------------
    def _reset_env(self) -> tuple[np.ndarray, dict[str, Any]]:
        seed = self._pending_seed
        self._pending_seed = None
        for _ in range(MAX_EMPTY_RESETS):
            obs, infos = self.par_env.reset(seed=seed)
            if self.par_env.agents:
                live = set(self.par_env.agents)
                self._live = [a in live for a in self.agent_names]
                return self._gather(obs), infos
            seed = None  # an episode without agents: draw the next one from the env's RNG
        raise RuntimeError(f"{MAX_EMPTY_RESETS} resets in a row gave no agents")

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        seeds = super().seed(seed)
        self._pending_seed = seeds[0]  # one underlying env: its seed is slot 0's
        return seeds

    def reset(self) -> VecEnvObs:
        if self._seeds[0] is not None:
            self._pending_seed = self._seeds[0]
        self._reset_seeds()
        self._reset_options()
        obs, infos = self._reset_env()
        self.reset_infos = [dict(infos.get(a, {})) for a in self.agent_names]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        acts = {a: int(self._actions[i]) for i, a in enumerate(self.agent_names)
                if a in self.par_env.agents}
        self._actions = None
        obs, rewards, terms, truncs, infos = self.par_env.step(acts)
        n = self.num_envs
        rew = np.zeros(n, dtype=np.float32)
        dones = np.zeros(n, dtype=bool)
        out_infos: list[dict[str, Any]] = [{} for _ in range(n)]
        obs_arr = self._gather(obs)
        for i, a in enumerate(self.agent_names):
            if not self._live[i]:
                continue
            rew[i] = float(rewards.get(a, 0.0))
            term, trunc = bool(terms.get(a, False)), bool(truncs.get(a, False))
            info = dict(infos.get(a, {}))
            left = a not in self.par_env.agents
            if term or trunc or left:
                dones[i] = True
                info["TimeLimit.truncated"] = trunc and not term
                info["terminal_observation"] = obs_arr[i].copy()
                self._live[i] = False
            out_infos[i] = info
        if not self.par_env.agents:  # the episode is over: every slot is done
            for i in range(n):
                if not dones[i] and "terminal_observation" not in out_infos[i]:
                    out_infos[i]["terminal_observation"] = obs_arr[i].copy()
                    out_infos[i].setdefault("TimeLimit.truncated", False)
                    dones[i] = True
            obs_arr, infos = self._reset_env()
            self.reset_infos = [dict(infos.get(a, {})) for a in self.agent_names]
        return obs_arr, rew, dones, out_infos

    # -- VecEnv plumbing ---------------------------------------------------------------------
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        target = self if attr_name == "action_masks" else self.par_env
        value = getattr(target, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.par_env, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        idx = self._indices(indices)
        if method_name == "action_masks":
            return [self._masks[i].copy() for i in idx]
        method = getattr(self.par_env, method_name)
        return [method(*method_args, **method_kwargs) for _ in idx]

    def env_is_wrapped(self, wrapper_class: type[gymnasium.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        image = self.par_env.render() if self.render_mode == "rgb_array" else None
        return [image for _ in range(self.num_envs)]

    def close(self) -> None:
        self.par_env.close()
