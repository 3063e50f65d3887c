"""``chair_assembly_v0``: the youBots of the chair cell decide, transfer by transfer, whether
to regrasp or hand the assembly over (seed A §II-IV). The core is envs/chair/assembly_core.py."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import AECEnv, ParallelEnv

from assemblyzoo.envs.actions import (
    PZ_RENDER_MODES,
    StrictOrderEnforcingWrapper,
    check_action,
    check_render_mode,
    ended_error,
)
from assemblyzoo.envs.chair.assembly_core import (
    REGRASP,
    AssemblyCore,
    check_options,
    cost_terms,
    load_problem,
)
from assemblyzoo.errors import InvalidActionError
from assemblyzoo.planners.csp.anytime import STEPS_PER_VARIABLE

__all__ = ["env", "parallel_env", "raw_env", "raw_parallel_env"]
TERMS = ("reward_regrasp", "reward_planning", "reward_invalid")
DOC = """
    ## Description
    One episode plans the grasps of one task (the chair of seed A Fig. 4a by default; Stairs-N
    or Grid-N by argument). It starts from Alg. 1's all-regrasps plan (seed A §IV-A) and walks
    the potential transfers (Fig. 4a arrows) in execution order of their receiving operation.
    At each one the robot holding the assembly (the robot of the transfer's first alternative
    in the current plan, ``assign_robots``) acts: regrasp, or transfer through alternative k
    (which of the earlier operation's grasps carries the assembly over, seed A §III). A
    transfer runs the CSP local search ``impose_transfers`` on every transfer honoured so far
    plus the new one (h = 0, 1, ... within ``step_budget`` work units); if it succeeds the
    plan is replaced and the transfer stays imposed, otherwise the robot regrasps.

    ## Action Space
    ``Discrete(1 + max alternatives)`` (4 for the chair): 0 = regrasp, 1 + k = transfer via
    alternative k. Alternatives a transfer does not have are masked.

    ## Observation Space
    ``Dict(observation=Box(0, 1, (3 T + 2 C + 4,), float32), action_mask=Box(0, 1, (A,),
    int8))`` with T potential transfers and C transfer constraints: [this agent holds the
    assembly now, current transfer one-hot (T), decided (T), satisfied by the plan (T),
    imposed (C), conflicts of the cheapest one-variable repair per constraint / n_vars (C),
    regrasps so far / T, work / (step_budget T), opportunities done / T]. Only the holder's
    mask offers transfers; every other agent's mask is regrasp only.

    ## Rewards
    Shared. ``reward_regrasp`` = -regrasp_cost x (change in the decided transfers that the plan
    does not keep), ``reward_planning`` = -planning_cost x (work units of this step's search;
    the first step also carries the all-regrasps plan's), ``reward_invalid`` =
    -invalid_penalty per masked action ("penalty" mode). The return is -(regrasp_cost x the
    final plan's regrasps + planning_cost x all work units). The terms are in
    ``info[agent]``; they add up to the reward exactly; work units are counts, so rewards are
    deterministic.

    ## Starting State
    ``reset(seed)`` draws the plan seed from the env's RNG (``info[agent]["plan_seed"]``); the
    all-regrasps plan and every search use ``np.random.default_rng(plan_seed)``.

    ## Episode End
    Terminates after the last potential transfer is decided (T steps); truncates after
    ``max_cycles`` steps if that comes first. A step after the end (once every agent took its
    final ``step(None)`` in the AEC form; once ``agents`` is empty in the parallel form)
    raises ``EpisodeEndedError``.

    ## Arguments
    ``problem`` ("chair" | "stairs-N" | "grid-N"; agents ``youbot_0..R-1`` with R = max(4,
    robots of the largest operation): 5 for Grid-N), ``step_budget`` (work units per search),
    ``method`` ("min-conflicts" | "backtracking"), ``steps_per_variable``, ``regrasp_cost``,
    ``planning_cost`` (per work unit), ``masked_action`` ("penalty", the default, because
    PettingZoo's samplers (``parallel_seed_test``) and plain RL
    algorithms ignore masks: costs ``invalid_penalty`` and the robot regrasps; or "raise":
    ``InvalidActionError``), ``invalid_penalty``, ``max_cycles`` (int, default 10 000:
    steps, i.e. cycles of this turn-based game, one acting agent each in both forms;
    PettingZoo's utilities set it), ``render_mode`` (None | "human": prints the text view at
    every step, ``render()`` returns None | "ansi" | "rgb_array"). An action outside the
    space, of a non-integer type, NaN or None (for a live agent) raises ``ValueError``.

    ## Version History
    * v0: initial version.
    * v0, revised with the PettingZoo conventions (issue 15; kept as v0 since nothing was
      released): ``masked_action`` defaults to "penalty" (was "raise"), ``max_cycles``
      (truncation), the "human" render mode, and a step after the end raises
      ``EpisodeEndedError``.
"""


class _Base:
    metadata = {"name": "chair_assembly_v0", "render_modes": PZ_RENDER_MODES,
                "is_parallelizable": True, "render_fps": 2}

    def __init__(self, problem: str = "chair", step_budget: int = 300,
                 method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                 regrasp_cost: float = 1.0, planning_cost: float = 1e-3,
                 masked_action: str = "penalty", invalid_penalty: float = 0.1,
                 render_mode: str | None = None, max_cycles: int = 10_000) -> None:
        check_options(method, masked_action, None, regrasp_cost, planning_cost,
                      invalid_penalty)
        check_render_mode(render_mode, self.metadata["render_modes"])
        if step_budget < 1 or steps_per_variable < 1 or max_cycles < 1:
            raise ValueError("step_budget, steps_per_variable and max_cycles must be >= 1")
        self.max_cycles, self._cycles = int(max_cycles), 0
        self.problem_name, self.step_budget, self.method = problem, int(step_budget), method
        self.steps_per_variable = int(steps_per_variable)
        self.regrasp_cost, self.planning_cost = float(regrasp_cost), float(planning_cost)
        self.masked_action, self.invalid_penalty = masked_action, float(invalid_penalty)
        self.render_mode = render_mode
        self.problem = load_problem(problem)
        csp = self.problem.csp
        sizes = [len(csp.group_variables(g)) for g in sorted(set(csp.groups))]
        self.n_robots = max(4, *sizes)
        self.possible_agents = [f"youbot_{k}" for k in range(self.n_robots)]
        n_t, n_c = len(csp.transfers), len(csp.choices())
        self.n_actions = 1 + max(len(t.alternatives) for t in csp.transfers)
        self._obs_space = gymnasium.spaces.Dict({
            "observation": gymnasium.spaces.Box(0.0, 1.0, (3 * n_t + 2 * n_c + 4,), np.float32),
            "action_mask": gymnasium.spaces.Box(0, 1, (self.n_actions,), np.int8)})
        self._act_space = gymnasium.spaces.Discrete(self.n_actions)
        self.core: AssemblyCore | None = None
        self._np_random, _ = seeding.np_random(None)
        self._scene = None

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self._act_space

    def _new_core(self, seed: int | None) -> None:
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        self._plan_seed = int(self._np_random.integers(0, 2**31 - 1))
        self.core = AssemblyCore.new(self.problem, self._plan_seed,
                                     step_budget=self.step_budget, method=self.method,
                                     steps_per_variable=self.steps_per_variable,
                                     n_robots=self.n_robots)
        self._charged = (0, 0)
        self._cycles = 0
        self._holder = None if self.core.done else self.core.holder()

    def _obs(self, agent: str) -> dict[str, np.ndarray]:
        k = self.possible_agents.index(agent)
        mask = self.core.action_mask(self.n_actions)
        if k != self._holder:
            mask = np.zeros_like(mask)
            mask[REGRASP] = 1
        return {"observation": self.core.observation(k), "action_mask": mask}

    def _info(self, terms: dict[str, float], result: dict[str, Any]) -> dict[str, Any]:
        return {**terms, **result, "plan_seed": self._plan_seed,
                "regrasps": self.core.regrasps(), "total_work": self.core.total.work}

    def _reset_info(self) -> dict[str, Any]:
        return self._info(dict.fromkeys(TERMS, 0.0), {"transfer": "", "choice": "none",
                                                      "status": "none", "honoured": True,
                                                      "work": 0})

    def _play(self, action: int) -> tuple[float, dict[str, Any]]:
        """The holder's checked action: mask, search, reward terms."""
        invalid = 0
        if not self.core.action_mask(self.n_actions)[action]:
            if self.masked_action == "raise":
                name = self.problem.csp.transfers[self.core.transfer].name
                n_alt = int(self.core.action_mask(self.n_actions).sum()) - 1
                raise InvalidActionError(
                    f"action {action} is masked: {name} has {n_alt} alternatives; choose 0 "
                    "(regrasp) or 1 + k for an existing alternative k")
            invalid, action = 1, REGRASP
        result = self.core.step(action)
        regrasps, work = self.core.regrasps(), self.core.total.work
        terms = cost_terms(regrasps - self._charged[0], work - self._charged[1], invalid,
                           self.regrasp_cost, self.planning_cost, self.invalid_penalty)
        self._charged = (regrasps, work)
        self._cycles += 1
        self._holder = None if self.core.done else self.core.holder()
        reward = terms["reward_regrasp"] + terms["reward_planning"] + terms["reward_invalid"]
        return float(reward), self._info(terms, result)

    def _truncated(self) -> bool:
        return not self.core.done and self._cycles >= self.max_cycles

    def render(self) -> Any:
        if self.render_mode is None or self.core is None:
            return None
        if self.render_mode == "human":
            print(self.core.ansi())
            return None
        if self.render_mode == "ansi":
            return self.core.ansi()
        from assemblyzoo.envs.chair.anytime_env import render_plan_rgb
        from assemblyzoo.envs.chair.scene import build_chair_scene

        if self._scene is None:
            self._scene = build_chair_scene(self.problem.task, self.n_robots)
        csp = self.problem.csp
        op = (len(self.problem.task.operations) - 1 if self.core.done else
              csp.groups[csp.transfers[self.core.transfer].alternatives[0][1]])
        return render_plan_rgb(self._scene, self.problem, self.core.plan, op, self.n_robots)

    def close(self) -> None:
        self._scene = None


class raw_env(_Base, AECEnv):  # noqa: N801  (PettingZoo naming)
    __doc__ = "Regrasp-or-transfer decisions of the chair cell, as an AEC game.\n" + DOC

    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        self._new_core(seed)
        self.agents = list(self.possible_agents)
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, self.core.done)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos = {a: self._reset_info() for a in self.agents}
        self.agent_selection = self.agents[0 if self._holder is None else self._holder]

    def observe(self, agent: str) -> dict[str, np.ndarray]:
        return self._obs(agent)

    def step(self, action: Any) -> None:
        if self.core is None or not self.agents:
            raise ended_error("chair_assembly_v0", self.core is not None)
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        checked = check_action(action, self.n_actions)
        self._cumulative_rewards[agent] = 0.0
        reward, info = self._play(checked)
        self.rewards = dict.fromkeys(self.agents, reward)
        self.infos = {a: dict(info) for a in self.agents}
        if self.core.done:
            self.terminations = dict.fromkeys(self.agents, True)
        elif self._truncated():
            self.truncations = dict.fromkeys(self.agents, True)
        else:
            self.agent_selection = self.possible_agents[self._holder]
        self._accumulate_rewards()
        if self.render_mode == "human":
            self.render()


class raw_parallel_env(_Base, ParallelEnv):  # noqa: N801
    __doc__ = ("Regrasp-or-transfer decisions of the chair cell, as a parallel game: every\n"
               "    agent submits an action each step and the holder's is played (the others\n"
               "    are validated against the space and otherwise ignored).\n" + DOC)

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        self._new_core(seed)
        self.agents = [] if self.core.done else list(self.possible_agents)
        return ({a: self._obs(a) for a in self.agents},
                {a: self._reset_info() for a in self.agents})

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self.core is None or not self.agents:
            raise ended_error("chair_assembly_v0", self.core is not None)
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        checked = {a: check_action(actions[a], self.n_actions) for a in self.agents}
        reward, info = self._play(checked[self.possible_agents[self._holder]])
        done, trunc = self.core.done, self._truncated()
        obs = {a: self._obs(a) for a in self.agents}
        out = (obs, dict.fromkeys(self.agents, reward), dict.fromkeys(self.agents, done),
               dict.fromkeys(self.agents, trunc), {a: dict(info) for a in self.agents})
        if done or trunc:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return out


def env(**kwargs: Any) -> AECEnv:
    """The AEC env with an order-enforcing wrapper that raises on a step after the end. (No
    AssertOutOfBoundsWrapper: the env itself rejects an out-of-space action with the
    documented ``ValueError``.)"""
    return StrictOrderEnforcingWrapper(raw_env(**kwargs))


def parallel_env(**kwargs: Any) -> ParallelEnv:
    """The parallel form (native: the holder's action is played)."""
    return raw_parallel_env(**kwargs)
