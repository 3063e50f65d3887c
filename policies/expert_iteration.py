"""Expert iteration (approximate policy iteration) for the per-decision SPIA policy.

DAgger (``policies/per_decision.py``) imitates one fixed expert: the one-step rollout over the
SBS heuristic (docs/wing-cell.md#rollout). Its apprentice can at best match that expert. Expert
iteration (approximate policy iteration: Bertsekas' rollout as the policy-improvement step, a
regressor as the approximate policy) lifts the ceiling: the rollout whose base is the current
apprentice pi_i is a better expert than pi_i, and pi_{i+1} learns to imitate it.

- ``policy_completion_cost``: the cost of finishing an auction with any policy (an object with
  ``choose(auction) -> (next auction, heuristic id)``); ``HeuristicPolicy`` makes a fixed
  heuristic such a policy, so a heuristic and a learned policy are interchangeable bases.
- ``fortified_rollout``: Bertsekas' fortified one-step rollout with a policy as base. The base
  policy's whole run is the first incumbent; at every decision each distinct outcome
  (``rollout.outcome_classes``) is finished by the base policy, and the incumbent is replaced
  only by a strictly better finished schedule (the lexicographic cost of ``rollout.cost_of``);
  the incumbent's next choice is played. The result is never worse than the base policy's run.
- ``policy_process`` and ``expert_iteration``: the labels of iteration i >= 1 are completions
  by pi_i (fortified by the SBS heuristic), on the decisions pi_i visits.
- ``iteration_curve``: every apprentice and its fortified expert on held-out cases, in eq. 5.3
  efficiency (docs/wing-cell.md#efficiency).

Every step is deterministic: the only randomness is the learners' own seeds.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.rollout import (
    MAX_DECISIONS_PER_TASK,
    Cost,
    _finish,
    candidate_order,
    cost_of,
    outcome_classes,
)
from assemblyzoo.planners.scheduling.spia import SpiaAuction, SpiaProblem, SpiaResult, result_of
from assemblyzoo.planners.scheduling.spia_decisions import H
from assemblyzoo.policies.per_decision import (
    DecisionProcess,
    DecisionRows,
    Option,
    collect,
    spia_process,
)

ALL: tuple[int, ...] = tuple(range(N_HEURISTICS))


class Policy(Protocol):
    """Plays one decision: the auction after it (``auction`` itself unchanged) and the id."""

    def choose(self, auction: SpiaAuction) -> tuple[SpiaAuction, int]: ...


class HeuristicPolicy:
    """A fixed heuristic (id ``base``, docs/wing-cell.md#heuristic-ids) as a policy."""

    def __init__(self, base: int) -> None:
        self.base = int(base)
        self.heuristic = Heuristic.from_id(self.base)

    def choose(self, auction: SpiaAuction) -> tuple[SpiaAuction, int]:
        nxt = auction.copy()
        nxt.step(self.heuristic)
        return nxt, self.base

    def play(self, problem: SpiaProblem) -> tuple[SpiaResult, list[int]]:
        done, choices = policy_completion(SpiaAuction(problem), self)
        return result_of(done), choices


def _limit(problem: SpiaProblem) -> int:
    """The decision limit of ``PerDecisionPolicy.play`` and ``rollout.completion_cost``."""
    return MAX_DECISIONS_PER_TASK * (len(problem.cities) + 1)


def policy_completion(auction: SpiaAuction, policy: Policy) -> tuple[SpiaAuction, list[int]]:
    """The auction finished by ``policy`` (``auction`` is unchanged) and the ids it played.
    A ``HeuristicPolicy`` steps one copy in place (``rollout._finish``, as ``completion_cost``)."""
    limit = _limit(auction.problem)
    if isinstance(policy, HeuristicPolicy):
        done = auction.copy()
        return done, _finish(done, policy.heuristic, limit)
    state, played = auction, list[int]()
    while not state.done and len(played) < limit:
        state, k = policy.choose(state)
        played.append(int(k))
    return state, played


def policy_completion_cost(auction: SpiaAuction, policy: Policy) -> Cost:
    """``rollout.completion_cost`` with a policy as base: (makespan, tool changes, summed
    makespan) of finishing ``auction`` with ``policy``."""
    return cost_of(result_of(policy_completion(auction, policy)[0]))


def fold_hours(c: Cost) -> float:
    """A cost folded into hours, as ``per_decision.spia_process``'s expert values."""
    return c[0] / H + 1e-3 * c[1] + 1e-6 * c[2] / H


def _tie(policy: Any, candidates: Sequence[int]) -> int:
    """The heuristic placed first among the candidates (a policy's ``base``, else the first)."""
    return int(getattr(policy, "base", candidates[0]))


# -- fortified rollout -----------------------------------------------------------------------
@dataclass(slots=True)
class FortifiedStats:
    decisions: int = 0
    completions: int = 0  # auctions finished by the base policy (its first whole run included)
    reused: int = 0  # outcomes whose completion was the incumbent's own (not played again)
    distinct_outcomes: int = 0  # summed over decisions
    switches: int = 0  # times a strictly better outcome replaced the incumbent
    base_cost: Cost = (0.0, 0, 0.0)  # the base policy's own run


def fortified_rollout(problem: SpiaProblem, base_policy: Policy,
                      candidates: Sequence[int] = ALL, reuse: bool = True
                      ) -> tuple[SpiaResult, tuple[int, ...], FortifiedStats]:
    """Bertsekas' fortified one-step rollout of ``base_policy`` (module docstring): the
    schedule, the heuristic id of every decision (``rollout.replay`` reproduces it) and the
    statistics. Ties among strictly better outcomes go to the earliest candidate, the base's
    ``base`` heuristic first (docs/wing-cell.md#rollout); with a ``HeuristicPolicy`` base it
    plays what ``rollout.rollout`` plays.

    ``reuse``: the outcome the incumbent plays next is finished by the rest of the incumbent
    (the base policy is a function of the auction's state, so finishing that outcome replays
    it), so its cost is known and it is not played again. Either way the result is the
    incumbent's schedule, so it is never worse than the base's, whatever the base."""
    order = candidate_order(_tie(base_policy, candidates), candidates)
    stats = FortifiedStats()
    auction = SpiaAuction(problem)
    end, plan = policy_completion(auction, base_policy)
    stats.completions, cost = 1, cost_of(result_of(end))
    stats.base_cost = cost
    played: list[int] = []
    while not auction.done and len(played) < len(plan):
        outcomes, of = outcome_classes(auction, order)
        stats.decisions += 1
        stats.distinct_outcomes += len(outcomes)
        mine = of.get(plan[len(played)])  # the incumbent's next outcome (None: off the list)
        if len(outcomes) > 1:
            best = _best_outcome(outcomes, mine if reuse else None, base_policy, stats)
            if best is not None and best[0] < cost:
                cost, mine = best[0], best[1]
                plan = played + [outcomes[mine][1]] + best[2]
                stats.switches += 1
        k = plan[len(played)]
        auction = outcomes[mine][0] if mine is not None else _stepped(auction, k)
        played.append(k)
    result = result_of(auction)
    if cost_of(result) != cost:
        raise RuntimeError("fortified rollout: the incumbent did not replay to its cost")
    return result, tuple(played), stats


def _best_outcome(outcomes: list[tuple[SpiaAuction, int]], skip: int | None,
                  base_policy: Policy, stats: FortifiedStats
                  ) -> tuple[Cost, int, list[int]] | None:
    """(cost, index, completion ids) of the best outcome finished by the base policy, the
    earliest on ties; outcome ``skip`` (the incumbent's, its cost known) is not finished."""
    best: tuple[Cost, int, list[int]] | None = None
    for i, (nxt, _) in enumerate(outcomes):
        if i == skip:
            stats.reused += 1
            continue
        done, tail = policy_completion(nxt, base_policy)
        stats.completions += 1
        c = cost_of(result_of(done))
        if best is None or c < best[0]:
            best = (c, i, tail)
    return best


def _stepped(auction: SpiaAuction, k: int) -> SpiaAuction:
    nxt = auction.copy()
    nxt.step(Heuristic.from_id(int(k)))
    return nxt


# -- expert iteration ------------------------------------------------------------------------
def policy_process(problems: Sequence[SpiaProblem], base_policy: Policy,
                   candidates: Sequence[int] = ALL, fortify: Sequence[Policy] = (),
                   tie: int | None = None) -> DecisionProcess:
    """``spia_process`` whose expert value of an outcome is its completion by ``base_policy``
    (with ``fortify``: the lexicographically least completion by it and each of those), folded
    into hours (``fold_hours``). ``tie``: the heuristic first among the candidates (default:
    the policy's ``base``), as ``spia_process``'s base."""
    bases = (base_policy, *fortify)

    def value(a: SpiaAuction) -> float:
        return fold_hours(min(policy_completion_cost(a, b) for b in bases))

    plain = spia_process(problems, _tie(base_policy, candidates) if tie is None else tie,
                         candidates)
    return dataclasses.replace(plain, value=value)


@dataclass(slots=True)
class ExpertIterationResult:
    """Every apprentice pi_1..pi_K, the aggregated rows, and per iteration the rows added and
    the seconds (labels and fit)."""

    apprentices: list[Any] = field(default_factory=list)
    rows: DecisionRows = field(default_factory=DecisionRows)
    rows_added: list[int] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    sbs: int = 5
    candidates: tuple[int, ...] = ALL

    @property
    def final(self) -> Any:
        return self.apprentices[-1]


def _chooser(policy: Any) -> Callable[[Any, list[Option], NDArray[np.float64]], int]:
    """``collect``'s roll-in with ``policy``: its least predicted regret (``dagger``'s)."""
    return lambda state, opts, feats: int(np.argmin(policy.predict(feats)))


def expert_iteration(problems: Sequence[SpiaProblem], make_policy: Callable[[], Any], sbs: int,
                     iterations: int = 3, candidates: Sequence[int] = ALL,
                     progress: Callable[[int, int], None] | None = None
                     ) -> ExpertIterationResult:
    """Approximate policy iteration on ``problems`` (module docstring), ``iterations`` fits.

    Iteration 0 is DAgger's first: the one-step rollout over the SBS heuristic ``sbs`` rolls in
    and labels (``spia_process``), and pi_1 = ``make_policy()`` is fitted. Iteration i >= 1
    rolls in with pi_i and labels every visited decision with more than one outcome by the
    fortified expert's values: an outcome's completion by pi_i or by the SBS heuristic,
    whichever is better; the rows join all earlier ones and pi_{i+1} = ``make_policy()`` is
    fitted on them all (``fit(x, y, group)``, group: the decision of each row).

    Why roll in with the apprentice: the expert's policy-improvement step only has to be right
    on the states the improved policy will visit, which are near pi_i's, not the SBS rollout's
    (DAgger's argument, Ross et al. 2011); the earlier rows keep the states of earlier
    iterates. ``progress(iteration, rows so far)`` after each fit."""
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    cands = tuple(int(k) for k in candidates)
    out = ExpertIterationResult(sbs=int(sbs), candidates=cands)
    episodes = range(len(problems))
    for it in range(iterations):
        t0 = time.perf_counter()
        if it == 0:
            process, chooser = spia_process(problems, sbs, cands), None
        else:
            pi = out.final
            process = policy_process(problems, pi, cands, (HeuristicPolicy(sbs),), tie=sbs)
            chooser = _chooser(pi)
        out.rows_added.append(collect(process, episodes, out.rows, chooser))
        x, y = out.rows.arrays()
        policy = make_policy()
        policy.fit(x, y, np.asarray(out.rows.group))
        out.apprentices.append(policy)
        out.seconds.append(time.perf_counter() - t0)
        if progress is not None:
            progress(it, len(out.rows.y))
    return out


def iteration_curve(result: ExpertIterationResult, held_out: Sequence[Any], sbs: int,
                    candidates: Sequence[int] = ALL) -> list[dict[str, float | int]]:
    """Per iteration k = 0..K: the apprentice (k = 0: the SBS heuristic; k >= 1: pi_k) and
    its fortified expert (``fortified_rollout`` with it as base; k = 0: the ordinary rollout
    over the SBS heuristic) on ``held_out``: mean eq. 5.3 efficiency and ms per case of each,
    the expert's base completions per case, and the rows pi_k was fitted on.

    ``held_out`` are leftover cases (``envs/wing/spia_case.LeftoverCase``, any rung), not bare
    problems: eq. 5.3 (``efficiency_eq_5_3``) needs the case, as in ``bench per-decision`` and
    ``training/leftover_methods`` (docs/wing-cell.md#efficiency)."""
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    def eff(case: Any, r: SpiaResult) -> float:
        return float(efficiency_eq_5_3(case, r.makespan, r.tool_changes))

    bases: list[Any] = [HeuristicPolicy(sbs), *result.apprentices]
    rows = np.cumsum([0, *result.rows_added]).tolist()
    curve: list[dict[str, float | int]] = []
    for k, base in enumerate(bases):
        a_eff, a_ms, e_eff, e_ms, done = [], [], [], [], 0
        for case in held_out:
            t0 = time.perf_counter()
            own = result_of(policy_completion(SpiaAuction(case.problem), base)[0])
            t1 = time.perf_counter()
            expert, _, stats = fortified_rollout(case.problem, base, candidates)
            t2 = time.perf_counter()
            a_eff.append(eff(case, own))
            e_eff.append(eff(case, expert))
            a_ms.append(1e3 * (t1 - t0))
            e_ms.append(1e3 * (t2 - t1))
            done += stats.completions
        n = max(len(held_out), 1)
        curve.append({"iteration": k, "rows": int(rows[k]),
                      "apprentice_efficiency_mean": float(np.mean(a_eff)),
                      "apprentice_ms_per_case": float(np.mean(a_ms)),
                      "expert_efficiency_mean": float(np.mean(e_eff)),
                      "expert_ms_per_case": float(np.mean(e_ms)),
                      "expert_completions_per_case": done / n})
    return curve
