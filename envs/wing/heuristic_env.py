"""``assemblyzoo/WingHeuristic-v0``: pick one SPIA heuristic for a whole leftover case."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from assemblyzoo.envs.actions import check_action, ended_error
from assemblyzoo.envs.wing.auction_core import FEATURE_SCALE, OBS_HIGH
from assemblyzoo.envs.wing.failures import CH5_PROFILE_NAMES
from assemblyzoo.envs.wing.features import characteristic_variables
from assemblyzoo.envs.wing.ladder import case_wing_cell, parse_rung, rung_case
from assemblyzoo.envs.wing.spia_case import LeftoverCase, efficiency_eq_5_3
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.spia import spia


def named_case_seed(options: dict | None) -> int | None:
    """The failure-instance seed ``options["case_seed"]`` of a wing env's ``reset`` (None:
    draw one); ``ValueError`` unless it is an integer >= 0 (docs/envs.md#wing-auction)."""
    if not options or options.get("case_seed") is None:
        return None
    value = options["case_seed"]
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ValueError(f"options['case_seed'] must be an integer >= 0, got {value!r}")
    return int(value)


class WingHeuristicEnv(gymnasium.Env):
    """One-step contextual bandit over the 32 SPIA heuristics (seed B §5.4.2).

    ## Description
    Each episode is one tool-typed leftover case of seed B §5.5.1; the agent sees the case's
    seven characteristic variables (Table 5.3) and picks the heuristic SPIA schedules it with.

    ## Action Space
    ``Discrete(32)``: the heuristic id (docs/wing-cell.md#heuristic-ids).

    ## Observation Space
    ``Box(0, 1000, (7,), float32)``: the characteristic variables scaled by (3600 s, 28 ft,
    3600 s, 1, 4 robots, 28 ft, 1 per robot-hour), clipped to the box.

    ## Rewards
    ``efficiency`` = efficiency_weight * the eq. 5.3 efficiency of ``spia(case, action)``;
    ``info["reward_efficiency"]`` equals the reward.

    ## Starting State
    A case drawn with ``self.np_random`` on ``reset(seed)``; ``reset(options={"case_seed":
    S})`` plays failure instance S instead (case c of dataset seed s is
    ``spia_dataset.case_seed(s, c)``: ``evaluate --dataset-seed s --cases LO:HI``).

    ## Episode End
    After one step (terminated). A second step raises ``EpisodeEndedError``: call ``reset()``.

    ## Arguments
    ``profile`` ("ch5-1" | "ch5-2"), ``coa`` (rung S only), ``rung`` (the size-ladder rung
    of the cases, docs/wing-cell.md#size-ladder: "S" (default), "M", "L", "XL" or
    "pairs=P[,density=D]"), ``efficiency_weight``, ``all_efficiencies``
    (``info["efficiencies"]`` then holds all 32 efficiencies of the case, computed once per
    case), ``render_mode`` (None | "ansi" | "rgb_array": the MuJoCo cell with each arm at its
    last leftover task of the chosen heuristic's schedule, parked before the step). An action
    outside ``Discrete(32)`` raises
    ``ValueError``.

    ## Version History
    * v0: initial version.
    * v0, revised (issue 15; kept as v0 since nothing was released): a step after the
      episode's one step raises ``EpisodeEndedError`` (it paid every further heuristic's
      reward on the same case).
    * v0, revised (issue 26): ``reset(options={"case_seed": S})`` names the case.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 1}

    def __init__(self, profile: str = "ch5-1", coa: int = 1, efficiency_weight: float = 1.0,
                 all_efficiencies: bool = False, render_mode: str | None = None,
                 rung: str = "S") -> None:
        if profile not in CH5_PROFILE_NAMES:
            raise ValueError(f"profile must be 'ch5-1' or 'ch5-2', got {profile!r}")
        self.rung = parse_rung(rung).name  # ValueError names a bad rung
        if coa != 1 and self.rung != "S":
            raise ValueError(f"coa applies to rung S (the mock wing), not {self.rung}")
        if render_mode not in (None, "ansi", "rgb_array"):
            raise ValueError(f"render_mode must be None, 'ansi' or 'rgb_array', "
                             f"got {render_mode!r}")
        self.profile, self.coa = profile, coa
        self.efficiency_weight, self.all_efficiencies = efficiency_weight, all_efficiencies
        self.render_mode = render_mode
        self.observation_space = gymnasium.spaces.Box(0.0, OBS_HIGH, (7,), np.float32)
        self.action_space = gymnasium.spaces.Discrete(N_HEURISTICS)
        self._case: LeftoverCase | None = None
        self._targets: list[tuple[float, float] | None] = [None] * 4
        self._scene: Any = None
        self._all: np.ndarray | None = None
        self._last: dict[str, Any] = {}
        self._ended = False

    @property
    def case(self) -> LeftoverCase:
        """The current leftover case (after ``reset``)."""
        if self._case is None:
            raise RuntimeError("call reset() before step()")
        return self._case

    def _obs(self) -> np.ndarray:
        obs = characteristic_variables(self.case) / FEATURE_SCALE
        return np.clip(obs, 0.0, OBS_HIGH).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        case_seed = named_case_seed(options)
        if case_seed is None:
            case_seed = int(self.np_random.integers(0, 2**31 - 1))
        self._case = rung_case(self.rung, self.profile, case_seed, self.coa)
        self._all = None
        self._targets = [None] * self.case.problem.n_robots
        self._last = {"case_seed": case_seed}
        self._ended = False
        return self._obs(), dict(self._last)

    def efficiencies(self) -> np.ndarray:
        """(32,) eq. 5.3 efficiency of every heuristic on the current case (cached)."""
        if self._all is None:
            self._all = np.array([self._efficiency(k) for k in range(N_HEURISTICS)])
        return self._all

    def _efficiency(self, k: int) -> float:
        r = spia(self.case.problem, k)
        return efficiency_eq_5_3(self.case, r.makespan, r.tool_changes)

    def _last_tasks(self, k: int) -> list[tuple[float, float] | None]:
        p = self.case.problem
        c = p.cities
        out: list[tuple[float, float] | None] = []
        for tl in spia(p, k).timelines:
            tasks = tl.task[tl.kind == 0]
            out.append((float(c.x[tasks[-1]]), float(c.y[tasks[-1]])) if len(tasks) else None)
        return out

    def action_masks(self) -> np.ndarray:
        """For sb3-contrib's MaskablePPO: every heuristic is valid."""
        return np.ones(N_HEURISTICS, dtype=bool)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._case is None:
            raise RuntimeError("call reset() before step()")
        if self._ended:
            raise ended_error("assemblyzoo/WingHeuristic-v0")
        k = check_action(action, N_HEURISTICS)
        eff = float(self.efficiencies()[k]) if self.all_efficiencies else self._efficiency(k)
        reward = self.efficiency_weight * eff
        info: dict[str, Any] = {**self._last, "heuristic_id": k, "efficiency": eff,
                                "reward_efficiency": reward}
        if self.all_efficiencies:
            info["efficiencies"] = self.efficiencies().copy()
        self._last, self._ended = info, True
        if self.render_mode == "rgb_array":
            self._targets = self._last_tasks(k)
        return self._obs(), reward, True, False, info

    def render(self) -> Any:
        if self.render_mode is None or self._case is None:
            return None
        if self.render_mode == "rgb_array":
            from assemblyzoo.envs.wing.viewer import render_targets

            image, self._scene = render_targets(case_wing_cell(self.case), self._targets,
                                                self._scene)
            return image
        p = self._case.problem
        return (f"wing heuristic bandit: {len(p.cities)} tasks, tools "
                f"{sorted(set(p.cities.tool.tolist()))}, last {self._last}")
