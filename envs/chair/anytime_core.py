"""Pure core of ``ChairAnytime-v0`` (seed A §IV, Alg. 1); no gymnasium.

:class:`AnytimeCore` drives the planner's own state,
:class:`~assemblyzoo.planners.csp.anytime.AnytimeRegrasp`, with its choice of combination
handed to a caller: each step imposes the kept transfers S plus one chosen transfer constraint
t at the next neighbourhood size h of S + t (Alg. 1 line 9); Alg. 1's own prioritised order
(lines 5-6, §IV-B) is published as ``priority``. The epoch (S, the order, tries, levels) and
the RNG stream are the state's, so there is nothing to mirror: following ``priority`` level by
level is :meth:`AnytimeRegrasp.next_choice` and reproduces
:func:`~assemblyzoo.planners.csp.anytime.anytime_regrasp` until Alg. 1 would fall back to the
other n-combinations (its phases j >= 1, :meth:`AnytimeRegrasp.fallback`, not an action here).

Costs: ``regrasps`` and ``work`` (assignments + min-conflicts steps, docs/chair-cell.md#work-counts)
only; the adapter turns them into rewards with
:func:`~assemblyzoo.envs.chair.assembly_core.cost_terms`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair.assembly_core import STOP, choice_conflicts
from assemblyzoo.envs.chair.problem import GraspProblem
from assemblyzoo.planners.csp.anytime import AnytimeRegrasp, UnsatisfiableError
from assemblyzoo.planners.csp.model import BitIndex, SearchStats, TransferChoice, regrasp_count


class AnytimeCore:
    """One episode of ChairAnytime-v0: seed A Alg. 1 with its combination choice handed over.

    ``state`` is Alg. 1's (:class:`AnytimeRegrasp`): each plan (an "epoch") has ``kept``
    (satisfied transfers) and ``priority`` (the transfer constraints on unsatisfied transfers
    in Alg. 1's prioritised order, §IV-B; ``state.prioritised``). Imposing choice c is
    ``state.impose(c)``: ``impose_transfers(kept + c, h=tries[c])``; c is available while its
    neighbourhood still grows at that h (``levels[c]``, the step-limit doublings past the whole
    component included). The core adds what only the env needs: ``conflicts`` per offered choice
    (:func:`choice_conflicts`), the mask, the observation and the ``end`` strings
    "", "stop" (set by the env), "all kept", "exhausted", "budget".
    """

    __slots__ = ("problem", "state", "priority", "tries", "conflicts", "end")

    def __init__(self, problem: GraspProblem, state: AnytimeRegrasp) -> None:
        self.problem, self.state = problem, state
        self.priority: tuple[TransferChoice, ...] = ()
        self.tries: dict[TransferChoice, int] = {}
        self.conflicts: dict[TransferChoice, int] = {}
        self.end = ""
        self._sync(new_epoch=True)

    @staticmethod
    def new(problem: GraspProblem, plan_seed: int, *, budget: int, method: str,
            steps_per_variable: int) -> AnytimeCore:
        """Alg. 1 lines 1-3 and the first epoch from ``default_rng(plan_seed)``."""
        try:
            state = AnytimeRegrasp(problem.csp, np.random.default_rng(plan_seed),
                                   budget=budget, method=method,
                                   steps_per_variable=steps_per_variable)
        except UnsatisfiableError as err:
            raise UnsatisfiableError(f"{problem.task.name}: an operation has no collision-free "
                                     "assignment at this sampling resolution") from err
        if state.plan is None:
            raise ValueError(f"budget {budget} is too small for the all-regrasps plan of "
                             f"{problem.task.name}; raise it")
        return AnytimeCore(problem, state)

    # -- the state's data, read-only ------------------------------------------------------------
    @property
    def index(self) -> BitIndex:
        return self.state.index

    @property
    def budget(self) -> int:
        return self.state.budget

    @property
    def plan(self) -> NDArray[np.int64]:
        assert self.state.plan is not None  # the core starts only with a plan
        return self.state.plan

    @property
    def total(self) -> SearchStats:
        return self.state.total

    @property
    def kept(self) -> tuple[TransferChoice, ...]:
        return self.state.kept

    @property
    def imposed(self) -> tuple[TransferChoice, ...]:
        return self.state.imposed

    @property
    def improvements(self) -> int:
        return self.state.improvements

    @property
    def done(self) -> bool:
        return bool(self.end)

    def regrasps(self) -> int:
        return regrasp_count(self.problem.csp, self.plan)

    def combo(self, choice: TransferChoice) -> tuple[TransferChoice, ...]:
        return self.state.combo(choice)

    def available(self) -> list[TransferChoice]:
        """Choices that can be imposed now, in priority order."""
        return self.state.available()

    def _sync(self, new_epoch: bool) -> None:
        """The env's view after a step: the state's end; a new epoch's priority, tries (the
        state's dict) and conflicts. When every transfer is kept the state opens no epoch and
        the observation keeps the last one's (as ChairAnytime-v0 v0 always did)."""
        self.end = self.state.end
        if new_epoch and self.state.end != "all kept":
            csp = self.problem.csp
            self.priority, self.tries = self.state.prioritised, self.state.tries
            self.conflicts = {c: choice_conflicts(self.index, self.plan,
                                                  *csp.transfers[c[0]].alternatives[c[1]])
                              for c in self.priority}

    def impose(self, choice: TransferChoice) -> dict[str, Any]:
        """Alg. 1 line 9 for kept + ``choice`` at h = tries[choice] (must be available)."""
        h = self.tries[choice]
        res = self.state.impose(choice)
        self._sync(new_epoch=res.solved)
        return {"status": res.status, "h": h, "work": res.stats.work}

    def action_mask(self, slots: int) -> NDArray[np.int8]:
        """(1 + slots,) STOP, then one entry per transfer constraint (csp.choices() order)."""
        mask = np.zeros(1 + slots, dtype=np.int8)
        mask[STOP] = 1
        if not self.done:
            slot = {c: i for i, c in enumerate(self.problem.csp.choices())}
            for c in self.available():
                mask[1 + slot[c]] = 1
        return mask

    def observation(self, slots: int, step_fraction: float) -> NDArray[np.float32]:
        """(5 slots + 4,) in [0, 1]: per slot satisfied, imposed, tries / (n_vars + 1),
        conflicts / n_vars, priority (1 = Alg. 1's first); then regrasps / T, work / budget,
        improvements / T, ``step_fraction``."""
        csp = self.problem.csp
        feats = np.zeros((5, slots))
        rank = {c: r for r, c in enumerate(self.priority)}
        n_p = max(1, len(self.priority))
        plan, tries = self.plan, self.tries
        for i, c in enumerate(csp.choices()):
            x, y = csp.transfers[c[0]].alternatives[c[1]]
            feats[0, i] = float(csp.labels[x][plan[x]] == csp.labels[y][plan[y]])
            feats[1, i] = float(c in self.imposed)
            if c in rank:
                feats[2, i] = tries[c] / (csp.n_vars + 1)
                feats[3, i] = self.conflicts[c] / csp.n_vars
                feats[4, i] = (n_p - rank[c]) / n_p
        n_t = len(csp.transfers)
        obs = np.concatenate([feats.ravel(), [self.regrasps() / n_t,
                                              self.total.work / self.budget,
                                              self.improvements / n_t, step_fraction]])
        return np.clip(obs, 0.0, 1.0).astype(np.float32)

    def ansi(self) -> str:
        csp = self.problem.csp
        kept = dict(self.kept)
        lines = [f"{self.problem.task.name} anytime regrasp: regrasps {self.regrasps()}, work "
                 f"{self.total.work}/{self.budget}, improvements {self.improvements}"
                 + (f", ended: {self.end}" if self.end else "")]
        for e, t in enumerate(csp.transfers):
            lines.append(f"  {t.name:32s} {'kept' if e in kept else 'regrasp'}")
        return "\n".join(lines)
