"""``wing_auction_v0``: the four IRB-120s of the wing cell bid for leftover tasks with SPIA
(seed B Ch. 5), each choosing the heuristic of its own bidding rounds."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding

from assemblyzoo.envs.turn_based import TurnBasedEnv, pettingzoo_forms, pz_metadata
from assemblyzoo.envs.wing.auction_core import OBS_HIGH, OBS_SIZE, AuctionCore
from assemblyzoo.envs.wing.failures import CH5_PROFILE_NAMES
from assemblyzoo.envs.wing.heuristic_env import named_case_seed
from assemblyzoo.envs.wing.ladder import parse_rung
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS

__all__ = ["env", "parallel_env", "raw_env", "raw_parallel_env"]
def agents(n_robots: int) -> list[str]:
    """The agents of a cell of ``n_robots`` arms, one per arm."""
    return [f"irb120_{k}" for k in range(n_robots)]


AGENTS = tuple(agents(4))  # the mock wing's (rung S)
DOC = """
    ## Description
    One episode schedules one tool-typed leftover case (seed B §5.5.1: the nominal stage of
    Ch. 3 under failures of Table 5.1) with soft-precedence iterated auctions (Alg. 2). The
    acting agent is always SPIA's next bidder; its action is a heuristic id 0..31 whose
    categories [b1, b2, b3, b4] (Table 5.2) drive that robot's decision. The first steps, one
    per robot that reaches a task, in index order, initialise that robot's current layer T_c
    (Alg. 2 lines 6-7: d1, with d4 when b1 = 2; no tool change); every later step is one
    bidding round. Every agent always choosing id k reproduces ``spia(case, k)`` exactly.

    ## Action Space
    ``Discrete(32)``: the heuristic id, lexicographic in [b1, b2, b3, b4]
    (docs/wing-cell.md#heuristic-ids).

    ## Observation Space
    ``Dict(observation=Box(0, 1000, (OBS_SIZE,), float32), action_mask=Box(0, 1, (32,),
    int8))`` with ``OBS_SIZE = 23 + 8 + 32 * 39`` (``envs/wing/auction_core.py``);
    observation = [is the next bidder, own makespan (h), current tool one-hot (4), own local
    layer sizes per tool / tasks (4), mean reach overlap per own layer / robots (4), robots
    blocking its last failed bid / robots, fraction of tasks left, the seven characteristic
    variables of Table 5.3, scaled; then, for the next bidder only (zeros for the others and
    with ``observe_outcomes=False``), its decision: rounds done / tasks, its situation
    (``spia_decisions.SITUATION_FEATURES``: makespan behind the longest, remaining work it
    reaches and that only it reaches, the largest exclusive backlog, work and tasks left),
    and for each heuristic id 0..31 one block of 39: whether the id represents its outcome,
    the outcome's ``spia_decisions.OUTCOME_FEATURES`` (buy / wait / jump, tool change, makespan
    gain, the task's overlap, service, exclusivity and tool, the layer's work and crowding,
    the makespans and load bound left, the distance to the nearest other robot) and those
    minus their minimum over the decision's outcomes], clipped to the box.
    ``action_mask``: for the bidder, one id per distinct outcome of its decision (the lowest
    id of each class: most heuristics agree on most rounds, ``rollout.distinct_outcomes``);
    all ones for the others and with ``observe_outcomes=False``. Every id stays a legal
    action: a masked id has its class representative's outcome.

    ## Rewards
    Shared: ``efficiency`` = eq. 5.3 efficiency of the finished schedule, on the last step;
    with ``makespan_weight`` > 0 also ``makespan`` = -makespan_weight * (growth of the longest robot
    schedule in this step, h). ``info[agent]["reward_<term>"]`` holds the terms; they add up to
    the step's reward exactly. With ``shaping_weight`` > 0 also ``shaping`` = Ng et al.'s
    potential-based term, -shaping_weight * (change of the makespan, h, that heuristic
    ``shaping_base`` reaches when it finishes the auction from the state): it telescopes to
    the weight times what the episode gains over that heuristic, so it leaves the optimal
    policy unchanged and credits each decision (one base completion per step).

    ## Starting State
    A case drawn with the env's RNG on ``reset(seed)`` (its failure-instance seed is one draw);
    ``reset(options={"case_seed": S})`` plays failure instance S instead, whatever
    ``case_seeds`` (case c of dataset seed s is ``spia_dataset.case_seed(s, c)``: ``evaluate
    --dataset-seed s --cases LO:HI``).

    ## Episode End
    Terminates when every leftover task is scheduled (or no robot can bid); truncates after
    ``max_rounds`` bidding rounds or ``max_cycles`` steps, whichever comes first. A step after
    the end (once every agent took its final ``step(None)`` in the AEC form; once ``agents``
    is empty in the parallel form) raises ``EpisodeEndedError``.

    ## Arguments
    ``profile`` ("ch5-1" | "ch5-2"), ``coa`` (1..5, rung S only), ``rung`` (the size-ladder
    rung of the cases, docs/wing-cell.md#size-ladder: "S" (default, the mock wing), "M", "L",
    "XL" or a generated wing "pairs=P[,density=D]"; one agent per arm), ``makespan_weight``
    (float >= 0),
    ``max_rounds`` (int, bidding rounds: Alg. 2's count, initialisation steps excluded),
    ``max_cycles`` (int, default 10 000: cycles, one step of the auction each, in both forms;
    PettingZoo's utilities set it), ``shaping_weight`` (float >= 0),
    ``shaping_base`` (id, default 5), ``observe_outcomes`` (bool, default True: the
    per-heuristic outcome blocks and the distinct-outcome mask; False keeps only the first 23
    entries non-zero and is about 9x faster per step), ``case_seeds`` (None: a fresh case per
    episode; a sequence of failure-instance seeds: each episode draws one of them, for training
    on a fixed set of cases), ``masked_action`` ("equivalent": a masked id plays its class's
    outcome, so every id is legal and a constant id reproduces ``spia``, and PettingZoo's
    samplers, which ignore masks, never fail; "raise": ``InvalidActionError``), ``render_mode``
    (None | "human": prints the text view at every step, ``render()`` returns None | "ansi" |
    "rgb_array"). An action outside ``Discrete(32)``, of a non-integer type, NaN or None (for a
    live agent) raises ``ValueError``.

    ## Version History
    * v0: initial version.
    * v0, revised with seed B fidelity (issue 13; kept as v0 since nothing was released and
      the open issues name it): initialisation steps before the bidding rounds (free first
      layer), no wasted jumps, the cell's default tool layout (``geometry.TOOL_LAYOUTS``).
    * v0, revised with per-decision selection (issue 14): the bidder's decision in the
      observation (situation and per-heuristic outcome blocks), the distinct-outcome mask,
      ``observe_outcomes``, ``case_seeds``, ``masked_action`` and the shaping term.
    * v0, revised with the PettingZoo conventions (issue 15): ``max_cycles`` (truncation), the
      "human" render mode, and a step after the end raises ``EpisodeEndedError``.
    * v0, revised (issue 26): ``reset(options={"case_seed": S})`` names the case.
    * v0, revised with the size ladder (issue 22): ``rung``.
    * v0, revised with the turn-based forms (issues 15-16): the AEC form is PettingZoo's conversion
      of the parallel form, so every agent steps once per cycle (it gave turns to the bidder only),
      rewards arrive at the end of each cycle, and ``raw_env`` wraps ``raw_parallel_env``;
      ``dense_weight`` is named ``makespan_weight`` (``<term>_weight``).
"""


class raw_parallel_env(TurnBasedEnv):  # noqa: N801  (PettingZoo naming)
    __doc__ = ("SPIA bidding rounds of the wing cell, as a parallel game: every agent submits\n"
               "    a heuristic each step and the round uses the next bidder's (the others are\n"
               "    validated and otherwise ignored; ``observation[0]`` says who bids).\n" + DOC)

    metadata = pz_metadata("wing_auction_v0", render_fps=2)
    masked_modes = ("equivalent", "raise")

    def __init__(self, profile: str = "ch5-1", coa: int = 1, makespan_weight: float = 0.0,
                 max_rounds: int = 2000, render_mode: str | None = None,
                 observe_outcomes: bool = True, case_seeds: Any = None,
                 masked_action: str = "equivalent", shaping_weight: float = 0.0,
                 shaping_base: int = 5, max_cycles: int = 10_000, rung: str = "S") -> None:
        if profile not in CH5_PROFILE_NAMES:
            raise ValueError(f"profile must be 'ch5-1' or 'ch5-2', got {profile!r}")
        self.rung = parse_rung(rung).name  # ValueError names a bad rung
        if coa != 1 and self.rung != "S":
            raise ValueError(f"coa applies to rung S (the mock wing), not {self.rung}")
        if not makespan_weight >= 0 or max_rounds < 1:
            raise ValueError("makespan_weight must be >= 0 and max_rounds >= 1")
        self._setup(masked_action=masked_action, render_mode=render_mode,
                    max_cycles=max_cycles)
        self.profile, self.coa, self.makespan_weight = profile, coa, float(makespan_weight)
        self.max_rounds = max_rounds
        self.observe_outcomes = bool(observe_outcomes)
        if not shaping_weight >= 0 or not 0 <= int(shaping_base) < N_HEURISTICS:
            raise ValueError("shaping_weight must be >= 0 and shaping_base a heuristic id")
        self.shaping = (float(shaping_weight), int(shaping_base))
        self.case_seeds = None if case_seeds is None else tuple(int(v) for v in case_seeds)
        if self.case_seeds is not None and not self.case_seeds:
            raise ValueError("case_seeds must be None or a non-empty sequence of seeds")
        self.possible_agents = agents(parse_rung(self.rung).robots)
        self._spaces(OBS_SIZE, N_HEURISTICS, high=OBS_HIGH)
        self._np_random, _ = seeding.np_random(None)
        self._named_case: int | None = None

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        """A new episode (``options={"case_seed": S}``: on failure instance S)."""
        self._named_case = named_case_seed(options)
        return super().reset(seed, options)

    @property
    def _c(self) -> AuctionCore:
        if self.core is None:
            raise RuntimeError("call reset() before using the env")
        return self.core

    def _new_core(self, seed: int | None) -> AuctionCore:
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        seeds = self.case_seeds if self._named_case is None else (self._named_case,)
        return AuctionCore.new(self.profile, self.coa, self._np_random, self.makespan_weight,
                               seeds, self.observe_outcomes, self.shaping, self.rung)

    def _reset_info(self) -> dict[str, float]:
        terms = {"reward_efficiency": 0.0, "reward_makespan": 0.0}
        if self.shaping[0] > 0:
            terms["reward_shaping"] = 0.0
        return terms

    def _actors(self) -> tuple[int, ...]:
        return (self._c.bidder(),)

    def _observation(self, k: int) -> np.ndarray:
        return self._c.observation(k)

    def _mask(self, k: int) -> np.ndarray:
        return self._c.action_mask(k)

    def _masked_message(self, k: int, action: int) -> str:
        reps = np.flatnonzero(self._c.action_mask(k)).tolist()
        return f"this decision's distinct outcomes are those of heuristics {reps}"

    def _play(self, actions: dict[int, int], masked: set[int]
              ) -> tuple[dict[str, float], dict[str, Any]]:
        """The bidder's round ("equivalent": a masked id has its class's outcome)."""
        terms = self._c.step(actions[self._c.bidder()])
        return {f"reward_{k}": float(v) for k, v in terms.items()}, {}

    def _done(self) -> bool:
        return self._c.done

    def _core_truncated(self) -> bool:
        return self._c.auction.stats.rounds >= self.max_rounds

    def _ansi(self) -> str:
        return self._c.ansi()

    def _render_rgb(self) -> Any:
        from assemblyzoo.envs.wing.viewer import render_targets

        image, self._scene = render_targets(self._c.case_cell(), self._c.current_targets(),
                                            self._scene)
        return image


raw_env, env, parallel_env = pettingzoo_forms(
    raw_parallel_env, "SPIA bidding rounds of the wing cell, as an AEC game.\n" + DOC)
