"""``assemblyzoo/ChairAnytime-v0``: seed A Alg. 1 with the choice of the next transfer
constraint (or STOP) left to the agent.

The env drives :class:`~assemblyzoo.envs.chair.anytime_core.AnytimeCore`, which steps the
planner's own Alg. 1 state (:class:`~assemblyzoo.planners.csp.anytime.AnytimeRegrasp`)."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.actions import check_action, ended_error
from assemblyzoo.envs.chair.anytime_core import AnytimeCore
from assemblyzoo.envs.chair.assembly_core import (
    STOP,
    check_options,
    cost_terms,
    holder_robots,
    load_problem,
)
from assemblyzoo.envs.chair.problem import GraspProblem
from assemblyzoo.errors import InvalidActionError
from assemblyzoo.planners.csp.anytime import STEPS_PER_VARIABLE

TERMS = ("reward_regrasp", "reward_planning", "reward_invalid")


def render_plan_rgb(scene: Any, problem: GraspProblem, plan: NDArray[np.int64], op: int,
                    n_robots: int, width: int = 640, height: int = 480) -> NDArray[np.uint8]:
    """uint8 (height, width, 3): the cell at operation ``op`` with the robots at ``plan``'s
    configurations (robots not in the operation at their home keyframe)."""
    from assemblyzoo.envs.chair.scene import set_parts
    from assemblyzoo.envs.rendering import mujoco, render_rgb

    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    robots = holder_robots(problem, plan, n_robots)
    for v in problem.csp.group_variables(op):
        data.qpos[scene.robot_qpos_indices(int(robots[v]))] = \
            problem.values[v].configs[int(plan[v])]
    set_parts(scene, data, op)
    mujoco.mj_forward(model, data)
    return render_rgb(model, data, "overview", width, height)


class ChairAnytimeEnv(gymnasium.Env):
    """Anytime regrasp minimisation of the chair (seed A §IV, Alg. 1) as a sequential decision.

    ## Description
    An episode starts from Alg. 1's all-regrasps plan (lines 1-3). Each step the agent picks
    one transfer constraint on a not-yet-satisfied transfer; the env imposes it together with
    every transfer the current plan keeps (Alg. 1's prioritised combination S + t, §IV-B) and
    runs the CSP local search (``impose_transfers``, min-conflicts by default) at the next
    neighbourhood size h of that constraint (h = 0, 1, ... per constraint and plan). Success
    replaces the plan (at least one regrasp fewer) and resets every constraint's h. Alg. 1's
    own order is published in the observation (``priority``); following it level by level
    (:func:`assemblyzoo.envs.chair.baseline_policies.alg1_policy`) reproduces
    ``anytime_regrasp`` with the same plan seed and budget for as long as Alg. 1 stays in
    its prioritised phase (its fallback over every other n-combination is not an action).

    ## Action Space
    ``Discrete(1 + choice_slots)``: 0 = STOP; 1 + i = impose transfer constraint i of
    ``csp.choices()`` (transfer, then alternative order). Slots past the problem's
    constraints pad the space to one size for the chair, Stairs-N and Grid-N; they are
    always masked.

    ## Observation Space
    ``Box(0, 1, (5 choice_slots + 4,), float32)``: per slot [satisfied by the plan, imposed
    (in the combination that produced the plan), h tried / (n_vars + 1), conflicts of the
    cheapest one-variable repair / n_vars, Alg. 1 priority (1 = first, 0 = not offered)],
    then [regrasps / T, work / budget, improvements / T, step / max_steps]. The action mask
    (STOP and every constraint whose neighbourhood still grows; int8, ``1 + choice_slots``)
    is ``info["action_mask"]`` and, as booleans for sb3-contrib, ``action_masks()``; with
    ``dict_observation=True`` the observation is the ``Dict(observation=...,
    action_mask=Box(0, 1, (1 + choice_slots,), int8))`` of docs/envs.md#observations-and-masks
    instead.

    ## Rewards
    ``reward_regrasp`` = -regrasp_weight x (change in the plan's regrasps),
    ``reward_planning`` = -planning_weight x (work units of this step's search),
    ``reward_invalid`` = -invalid_weight per masked action ("penalty" mode). The first step
    also carries the all-regrasps plan's regrasps and work, so an episode's return is
    -(regrasp_weight x final regrasps + planning_weight x all work units) (- penalties).
    ``info`` holds the terms; they add up to the reward exactly. Work units are counts
    (assignments + min-conflicts steps), so rewards are deterministic.

    ## Starting State
    ``reset(seed)`` draws the plan seed from ``self.np_random`` (``info["plan_seed"]``); the
    all-regrasps plan and every later search use ``np.random.default_rng(plan_seed)``.

    ## Episode End
    Terminated on STOP, when every transfer is kept, when no constraint is left to try
    (Alg. 1's prioritised phase is exhausted) or when ``budget`` work units are spent;
    truncated after ``max_steps`` steps. A step after either raises ``EpisodeEndedError``:
    call ``reset()``.

    ## Arguments
    ``problem`` ("chair" | "stairs-N" | "grid-N"), ``budget`` (work units for the episode,
    all-regrasps plan included), ``method`` ("min-conflicts" | "backtracking"),
    ``steps_per_variable``, ``regrasp_weight``, ``planning_weight`` (per work unit),
    ``choice_slots`` (default 31), ``max_steps``, ``masked_action`` ("penalty", the default,
    because Gymnasium's and SB3's checkers and plain samplers ignore masks: the step costs
    ``invalid_weight`` and changes nothing; or "raise": ``InvalidActionError``),
    ``invalid_weight``, ``dict_observation`` (default False: a flat Box, which Gymnasium's
    vector envs, SB3's MlpPolicy and array-comparing tools take as is), ``render_mode``
    (None | "ansi" | "rgb_array"). An action outside the
    space, of a non-integer type, NaN or None raises ``ValueError``.

    ## Version History
    * v0: initial version.
    * v0, revised (issue 15; kept as v0 since nothing was released): a step after the
      truncation raises ``EpisodeEndedError`` as one after the termination did
      (``RuntimeError``, of which it is a subclass).
    * v0, revised (issue 16): the core drives Alg. 1's own steppable state
      (``planners/csp/anytime.AnytimeRegrasp``); the weights are named ``<term>_weight``
      (``regrasp_weight``, ``planning_weight``, ``invalid_weight``: were ``regrasp_cost``,
      ``planning_cost``, ``invalid_penalty``).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 2}

    def __init__(self, problem: str = "chair", budget: int = 2000,
                 method: str = "min-conflicts", steps_per_variable: int = STEPS_PER_VARIABLE,
                 regrasp_weight: float = 1.0, planning_weight: float = 1e-3,
                 choice_slots: int = 31, max_steps: int = 128, masked_action: str = "penalty",
                 invalid_weight: float = 0.1, dict_observation: bool = False,
                 render_mode: str | None = None) -> None:
        check_options(method, masked_action, render_mode, regrasp_weight, planning_weight,
                      invalid_weight)
        if budget < 1 or max_steps < 1 or steps_per_variable < 1:
            raise ValueError("budget, max_steps and steps_per_variable must be >= 1")
        self.problem_name, self.budget, self.method = problem, int(budget), method
        self.steps_per_variable = int(steps_per_variable)
        self.regrasp_weight, self.planning_weight = float(regrasp_weight), float(planning_weight)
        self.max_steps, self.masked_action = int(max_steps), masked_action
        self.invalid_weight, self.render_mode = float(invalid_weight), render_mode
        self.problem = load_problem(problem)
        n_choices = len(self.problem.csp.choices())
        if choice_slots < n_choices:
            raise ValueError(f"{problem} has {n_choices} transfer constraints: choice_slots "
                             f"must be at least that, got {choice_slots}")
        self.choice_slots, self.dict_observation = int(choice_slots), bool(dict_observation)
        box = gymnasium.spaces.Box(0.0, 1.0, (5 * choice_slots + 4,), np.float32)
        self.observation_space = gymnasium.spaces.Dict({
            "observation": box,
            "action_mask": gymnasium.spaces.Box(0, 1, (1 + choice_slots,), np.int8)}) \
            if dict_observation else box
        self.action_space = gymnasium.spaces.Discrete(1 + choice_slots)
        self.core: AnytimeCore | None = None
        self._ended = False
        self._scene: Any = None

    @property
    def _c(self) -> AnytimeCore:
        if self.core is None:
            raise RuntimeError("call reset() before using the env")
        return self.core

    def _obs(self) -> np.ndarray | dict[str, np.ndarray]:
        obs = self._c.observation(self.choice_slots, self._steps / self.max_steps)
        if self.dict_observation:
            return {"observation": obs, "action_mask": self._c.action_mask(self.choice_slots)}
        return obs

    def _info(self, terms: dict[str, float], result: dict[str, Any]) -> dict[str, Any]:
        c = self._c
        return {**terms, **result, "action_mask": c.action_mask(self.choice_slots),
                "plan_seed": self._plan_seed, "regrasps": c.regrasps(), "work": c.total.work,
                "improvements": c.improvements, "end": c.end}

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray | dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._plan_seed = int(self.np_random.integers(0, 2**31 - 1))
        self.core = AnytimeCore.new(self.problem, self._plan_seed, budget=self.budget,
                                    method=self.method,
                                    steps_per_variable=self.steps_per_variable)
        self._steps, self._ended = 0, False
        self._charged = (0, 0)  # regrasps and work already in rewards
        info = self._info(dict.fromkeys(TERMS, 0.0), {"action": "reset", "status": "none",
                                                      "h": -1, "step_work": 0})
        return self._obs(), info

    def action_masks(self) -> np.ndarray:
        """(1 + choice_slots,) booleans for sb3-contrib's MaskablePPO."""
        if self.core is None:
            raise RuntimeError("call reset() before action_masks()")
        return self.core.action_mask(self.choice_slots).astype(bool)

    def baseline_action(self) -> int:
        """Seed A Alg. 1's own choice in the current state (:func:`alg1_policy`)."""
        from assemblyzoo.envs.chair.baseline_policies import alg1_policy

        if self.core is None:
            raise RuntimeError("call reset() before baseline_action()")
        return alg1_policy(self.core.observation(self.choice_slots, self._steps / self.max_steps),
                           self.core.action_mask(self.choice_slots))

    def step(self, action: Any) -> tuple[np.ndarray | dict[str, np.ndarray], float, bool, bool,
                                         dict[str, Any]]:
        if self.core is None:
            raise RuntimeError("call reset() before step()")
        if self._ended or self.core.done:
            raise ended_error("assemblyzoo/ChairAnytime-v0")
        a = check_action(action, 1 + self.choice_slots)
        invalid = 0
        result: dict[str, Any] = {"action": "stop", "status": "none", "h": -1, "step_work": 0}
        if not self.core.action_mask(self.choice_slots)[a]:
            if self.masked_action == "raise":
                raise InvalidActionError(
                    f"action {a} is masked: its transfer constraint is kept already, does not "
                    "exist in this problem, or has no larger neighbourhood to try; choose one "
                    "with action_mask 1 (STOP = 0 always is)")
            invalid, result["action"] = 1, "masked"
        elif a == STOP:
            self.core.end = "stop"
        else:
            e, k = self.problem.csp.choices()[a - 1]
            res = self.core.impose((e, k))
            result = {"action": f"impose {self.problem.csp.transfers[e].name}/{k}",
                      "status": res["status"], "h": res["h"], "step_work": res["work"]}
        self._steps += 1
        regrasps, work = self.core.regrasps(), self.core.total.work
        terms = cost_terms(regrasps - self._charged[0], work - self._charged[1], invalid,
                           self.regrasp_weight, self.planning_weight, self.invalid_weight)
        self._charged = (regrasps, work)
        reward = terms["reward_regrasp"] + terms["reward_planning"] + terms["reward_invalid"]
        terminated = self.core.done
        truncated = not terminated and self._steps >= self.max_steps
        self._ended = terminated or truncated
        obs = self._obs()
        if self.render_mode == "ansi":
            self.render()
        return obs, float(reward), terminated, truncated, self._info(terms, result)

    def render(self) -> Any:
        if self.render_mode is None or self.core is None:
            return None
        if self.render_mode == "ansi":
            return self.core.ansi()
        from assemblyzoo.envs.chair.scene import build_chair_scene

        if self._scene is None:
            self._scene = build_chair_scene(self.problem.task)
        op = len(self.problem.task.operations) - 1
        return render_plan_rgb(self._scene, self.problem, self.core.plan, op,
                               len(self._scene.robots))

    def close(self) -> None:
        self._scene = None
