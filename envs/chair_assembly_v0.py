"""``chair_assembly_v0``: the youBots of the chair cell decide, transfer by transfer, whether
to regrasp or hand the assembly over (seed A §II-IV). The core is envs/chair/assembly_core.py."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding

from assemblyzoo.envs.chair.assembly_core import (
    REGRASP,
    AssemblyCore,
    check_options,
    cost_terms,
    load_problem,
)
from assemblyzoo.envs.turn_based import TurnBasedEnv, pettingzoo_forms, pz_metadata
from assemblyzoo.planners.csp.anytime import STEPS_PER_VARIABLE

__all__ = ["env", "parallel_env", "raw_env", "raw_parallel_env"]
TERMS = ("reward_regrasp", "reward_planning", "reward_invalid")
DOC = """
    ## Description
    One episode plans the grasps of one task (the chair of seed A Fig. 4a by default; Stairs-N
    or Grid-N by argument). It starts from Alg. 1's all-regrasps plan (seed A §IV-A) and walks
    the potential transfers (Fig. 4a arrows) in execution order of their receiving operation.
    At each one the robot holding the assembly (the robot of the transfer's first alternative
    in the current plan, ``assign_robots``) acts (every agent has a turn in every cycle,
    ``envs/turn_based.py``: the others pass, and their mask offers only regrasp): regrasp,
    or transfer through alternative k (which of the earlier operation's grasps carries the
    assembly over, seed A §III). A transfer runs the CSP local search ``impose_transfers`` on
    every transfer honoured so far plus the new one (h = 0, 1, ... within ``step_budget`` work
    units); if it succeeds the plan is replaced and the transfer stays imposed, otherwise the
    robot regrasps.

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
    Shared. ``reward_regrasp`` = -regrasp_weight x (change in the decided transfers that the plan
    does not keep), ``reward_planning`` = -planning_weight x (work units of this step's search;
    the first step also carries the all-regrasps plan's), ``reward_invalid`` =
    -invalid_weight per masked action of any agent ("penalty" mode). The return is
    -(regrasp_weight x the final plan's regrasps + planning_weight x all work units). The
    terms are in ``info[agent]``; they add up to the reward exactly; work units are counts, so
    rewards are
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
    ``method`` ("min-conflicts" | "backtracking"), ``steps_per_variable``, ``regrasp_weight``,
    ``planning_weight`` (per work unit), ``masked_action`` ("penalty", the default, because
    PettingZoo's samplers (``parallel_seed_test``) and plain RL
    algorithms ignore masks: costs ``invalid_weight`` and the robot regrasps; or "raise":
    ``InvalidActionError``), ``invalid_weight``, ``max_cycles`` (int, default 10 000:
    cycles, one decision each, in both forms; PettingZoo's utilities set it),
    ``render_mode`` (None | "human": prints the text view at every step, ``render()``
    returns None | "ansi" | "rgb_array"). An action outside the
    space, of a non-integer type, NaN or None (for a live agent) raises ``ValueError``.

    ## Version History
    * v0: initial version.
    * v0, revised with the PettingZoo conventions (issue 15; kept as v0 since nothing was
      released): ``masked_action`` defaults to "penalty" (was "raise"), ``max_cycles``
      (truncation), the "human" render mode, and a step after the end raises
      ``EpisodeEndedError``.
    * v0, revised with the turn-based forms (issues 15-16): the AEC form is PettingZoo's conversion
      of the parallel form, so every agent steps once per cycle (it gave turns to the holder only),
      rewards arrive at the end of each cycle, a masked action of a non-holder also costs the
      penalty, and ``raw_env`` wraps ``raw_parallel_env``; the weights are named ``<term>_weight``
      (``regrasp_weight``, ``planning_weight``, ``invalid_weight``: were ``regrasp_cost``,
      ``planning_cost``, ``invalid_penalty``).
"""


class raw_parallel_env(TurnBasedEnv):  # noqa: N801  (PettingZoo naming)
    __doc__ = ("Regrasp-or-transfer decisions of the chair cell, as a parallel game: every\n"
               "    agent submits an action each step and the holder's is played (the others\n"
               "    pass: regrasp is their only unmasked action).\n" + DOC)

    metadata = pz_metadata("chair_assembly_v0", render_fps=2)

    def __init__(self, problem: str = "chair", step_budget: int = 300,
                 method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                 regrasp_weight: float = 1.0, planning_weight: float = 1e-3,
                 masked_action: str = "penalty", invalid_weight: float = 0.1,
                 render_mode: str | None = None, max_cycles: int = 10_000) -> None:
        check_options(method, masked_action, None, regrasp_weight, planning_weight,
                      invalid_weight)
        if step_budget < 1 or steps_per_variable < 1:
            raise ValueError("step_budget and steps_per_variable must be >= 1")
        self._setup(masked_action=masked_action, render_mode=render_mode,
                    max_cycles=max_cycles)
        self.problem_name, self.step_budget, self.method = problem, int(step_budget), method
        self.steps_per_variable = int(steps_per_variable)
        self.regrasp_weight, self.planning_weight = float(regrasp_weight), float(planning_weight)
        self.invalid_weight = float(invalid_weight)
        self.problem = load_problem(problem)
        csp = self.problem.csp
        sizes = [len(csp.group_variables(g)) for g in sorted(set(csp.groups))]
        self.n_robots = max(4, *sizes)
        self.possible_agents = [f"youbot_{k}" for k in range(self.n_robots)]
        n_t, n_c = len(csp.transfers), len(csp.choices())
        self._spaces(3 * n_t + 2 * n_c + 4, 1 + max(len(t.alternatives) for t in csp.transfers))
        self._np_random, _ = seeding.np_random(None)

    def _new_core(self, seed: int | None) -> AssemblyCore:
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        self._plan_seed = int(self._np_random.integers(0, 2**31 - 1))
        self._charged = (0, 0)
        return AssemblyCore.new(self.problem, self._plan_seed, step_budget=self.step_budget,
                                method=self.method, steps_per_variable=self.steps_per_variable,
                                n_robots=self.n_robots)

    def _actors(self) -> tuple[int, ...]:
        return (self.core.holder(),)

    def _observation(self, k: int) -> np.ndarray:
        return self.core.observation(k)

    def _mask(self, k: int) -> np.ndarray:
        mask = self.core.action_mask(self.n_actions)
        if self.core.done or k != self.core.holder():
            mask = np.zeros_like(mask)
            mask[REGRASP] = 1
        return mask

    def _masked_message(self, k: int, action: int) -> str:
        if k != self.core.holder():
            return (f"youbot_{k} does not hold the assembly at this transfer; its only "
                    "action is 0 (regrasp: a pass)")
        name = self.problem.csp.transfers[self.core.transfer].name
        n_alt = int(self.core.action_mask(self.n_actions).sum()) - 1
        return (f"{name} has {n_alt} alternatives; choose 0 (regrasp) or 1 + k for an "
                "existing alternative k")

    def _info(self, result: dict[str, Any]) -> dict[str, Any]:
        return {**result, "plan_seed": self._plan_seed, "regrasps": self.core.regrasps(),
                "total_work": self.core.total.work}

    def _reset_info(self) -> dict[str, Any]:
        return {**dict.fromkeys(TERMS, 0.0),
                **self._info({"transfer": "", "choice": "none", "status": "none",
                              "honoured": True, "work": 0})}

    def _play(self, actions: dict[int, int], masked: set[int]
              ) -> tuple[dict[str, float], dict[str, Any]]:
        """The holder's action (a masked one regrasps, "penalty" mode), the search and the
        cost terms charged since the last step."""
        holder = self.core.holder()
        action = REGRASP if holder in masked else actions[holder]
        result = self.core.step(action)
        regrasps, work = self.core.regrasps(), self.core.total.work
        terms = cost_terms(regrasps - self._charged[0], work - self._charged[1], len(masked),
                           self.regrasp_weight, self.planning_weight, self.invalid_weight)
        self._charged = (regrasps, work)
        return {t: float(terms[t]) for t in TERMS}, self._info(result)

    def _done(self) -> bool:
        return self.core.done

    def _ansi(self) -> str:
        return self.core.ansi()

    def _render_rgb(self) -> Any:
        from assemblyzoo.envs.chair.anytime_env import render_plan_rgb
        from assemblyzoo.envs.chair.scene import build_chair_scene

        if self._scene is None:
            self._scene = build_chair_scene(self.problem.task, self.n_robots)
        csp = self.problem.csp
        op = (len(self.problem.task.operations) - 1 if self.core.done else
              csp.groups[csp.transfers[self.core.transfer].alternatives[0][1]])
        return render_plan_rgb(self._scene, self.problem, self.core.plan, op, self.n_robots)


raw_env, env, parallel_env = pettingzoo_forms(
    raw_parallel_env, "Regrasp-or-transfer decisions of the chair cell, as an AEC game.\n" + DOC)
