"""Rollout over SPIA's per-round heuristic choices (Bertsekas' rollout on seed B Alg. 2).

SPIA (``spia.SpiaAuction``) is a sequence of decisions — each buyer's initial layer, then
one bidding round after another — and every decision may use another of the 32 heuristics of
Table 5.2. The base policy plays one heuristic throughout (the SBS by default). One-step
rollout: at every decision, each candidate heuristic is applied to a copy of the auction for
that decision only, the base policy finishes the auction, and the candidate with the best
finished schedule is played. Iterated rollout (``depth = 2``) uses the one-step rollout
itself as the policy that finishes the auction.

Cost of a finished schedule, compared lexicographically (smaller is better): the makespan of
eq. 5.1 (which eq. 5.3's efficiency is a decreasing function of, for a given case), the tool
changes, then the sum of robot makespans. DECISIONS where a choice is needed:

- Candidates whose decision leaves the auction in the same state are one candidate (most
  heuristics agree on most rounds: b3 matters only when the bid fails, b4 only on a jump, b1
  only at the initial layer), so only distinct outcomes are rolled out. The state is
  compared exactly (the acting robot's items, layer, tool and counters, the remaining tasks,
  the buyers).
- Ties go to the earliest candidate in ``candidates`` order, with the base heuristic placed
  first: deterministic, and the base's own choice is kept unless another is strictly better.
- Fortified rollout: the best finished schedule seen in any rollout is kept; if the
  rollout's own trajectory ends worse, that schedule is returned. Since the first decision's
  rollouts include the base policy's whole run, the result is never worse than the base.
- ``budget`` bounds the number of base-policy completions; once it is spent, the base
  heuristic plays every remaining decision.

No completion is played twice. Finishing the base heuristic's outcome of a decision with the
base policy plays the remaining steps of the completion that brought the rollout to that
decision (the chosen outcome's completion, whose next step is the base's; carried over
decisions with one outcome, which is the base's), so where that completion ended the auction
its cost is reused. It still counts as a completion (``RolloutStats.completions``,
``budget``) and is not recorded again (the fortification record holds it, and an equal cost
never replaces a record): choices, schedule and statistics are those of playing it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.spia import SpiaAuction, SpiaProblem, SpiaResult, result_of

Cost = tuple[float, int, float]
MAX_DECISIONS_PER_TASK = 200  # the round limit of ``spia.spia``, per task


@dataclass(frozen=True, slots=True)
class RolloutParams:
    """How the rollout searches (seed B heuristic ids, docs/wing-cell.md#heuristic-ids)."""

    base: int = 5
    """the base heuristic, played by every completion (default: id 5, the SBS of ch5-1 on
    the default case model, ``bench spia``)"""
    candidates: tuple[int, ...] = tuple(range(N_HEURISTICS))
    """heuristics tried at each decision"""
    depth: int = 1
    """1: one-step rollout; 2: rollout of the one-step rollout"""
    budget: int | None = None
    """at most this many completions by the base policy (None: no limit)"""


@dataclass(slots=True)
class RolloutStats:
    decisions: int = 0
    completions: int = 0  # auctions finished by the base policy
    distinct_outcomes: int = 0  # summed over decisions
    improved_by_fortification: bool = False


@dataclass(frozen=True, slots=True)
class RolloutResult:
    result: SpiaResult
    choices: tuple[int, ...]  # the heuristic played at every decision of ``result``
    stats: RolloutStats


def cost_of(result: SpiaResult) -> Cost:
    """Lexicographic cost of a finished schedule: (makespan, tool changes, summed makespan)."""
    ms = result.makespan
    return (float(ms.max()) if len(ms) else 0.0, int(result.tool_changes.sum()),
            float(ms.sum()))


def candidate_order(base: int, candidates: Sequence[int]) -> list[Heuristic]:
    """The candidates with the base heuristic first (ties go to it)."""
    return [Heuristic.from_id(int(k)) for k in [base] + [k for k in candidates if k != base]]


def completion_cost(auction: SpiaAuction, base: Heuristic) -> Cost:
    """The cost of finishing a copy of ``auction`` with ``base`` (the auction is unchanged)."""
    done = auction.copy()
    _finish(done, base, _limit(done.problem))
    return cost_of(result_of(done))


def _limit(problem: SpiaProblem) -> int:
    return MAX_DECISIONS_PER_TASK * (len(problem.cities) + 1)


def _finish(auction: SpiaAuction, heuristic: Heuristic, limit: int) -> list[int]:
    """Play ``heuristic`` to the end in place; returns the decisions played (ids)."""
    played: list[int] = []
    while not auction.done and len(played) < limit:
        auction.step(heuristic)
        played.append(heuristic.id)
    return played


def _state_key(auction: SpiaAuction, robot: int) -> tuple:
    r = auction.robots[robot]
    return (tuple(r.kind), tuple(r.task), tuple(r.dur), r.layer, r.tool,
            r.waits_since_purchase, r.wait_time, tuple(sorted(r.tried)), r.tried_at, r.bid,
            auction.remaining.tobytes(), tuple(auction.buyers), tuple(auction.uninitialised),
            tuple(auction._conflicting))


def distinct_outcomes(auction: SpiaAuction, candidates: Sequence[Heuristic]
                      ) -> list[tuple[SpiaAuction, int]]:
    """(auction after the decision, heuristic id) for every distinct outcome of the next
    decision under ``candidates``, in candidates order (the first heuristic of each class).

    Only one heuristic per class of equal outcomes is stepped: an initial layer reads b1 and
    b4 only (Alg. 2 line 7); a bidding round buys or not whatever b2 is (bids are beta_k * w
    with beta_k > 0), what it buys reads b2 only, and a failed bid's wait-or-jump reads b3
    and b4 only. ``brute_force_outcomes`` steps every candidate; tests compare the two."""
    return outcome_classes(auction, candidates)[0]


def outcome_classes(auction: SpiaAuction, candidates: Sequence[Heuristic]
                    ) -> tuple[list[tuple[SpiaAuction, int]], dict[int, int]]:
    """``distinct_outcomes`` and, for every candidate heuristic id, the index of its outcome
    in that list (heuristics of one class share their representative's outcome)."""
    if not candidates:
        return [], {}
    actor = auction.next_bidder()
    first = auction.copy()
    first.step(candidates[0])
    if auction.uninitialised:
        cls: Callable[[Heuristic], tuple] = lambda h: (h.b1, h.b4)  # noqa: E731
    elif first.remaining.sum() < auction.remaining.sum():
        cls = lambda h: (h.b2,)  # noqa: E731
    else:
        cls = lambda h: (h.b3, h.b4)  # noqa: E731
    index: dict[tuple, int] = {_state_key(first, actor): 0}
    outcomes: list[tuple[SpiaAuction, int]] = [(first, candidates[0].id)]
    class_outcome = {cls(candidates[0]): 0}
    of: dict[int, int] = {candidates[0].id: 0}
    for h in candidates[1:]:
        c = cls(h)
        if c not in class_outcome:
            nxt = auction.copy()
            nxt.step(h)
            key = _state_key(nxt, actor)
            if key not in index:
                index[key] = len(outcomes)
                outcomes.append((nxt, h.id))
            class_outcome[c] = index[key]
        of[h.id] = class_outcome[c]
    return outcomes, of


def brute_force_outcomes(auction: SpiaAuction, candidates: Sequence[Heuristic]
                         ) -> list[tuple[SpiaAuction, int]]:
    """``distinct_outcomes`` by stepping every candidate (the reference)."""
    actor = auction.next_bidder()
    outcomes: dict[tuple, tuple[SpiaAuction, int]] = {}
    for h in candidates:
        nxt = auction.copy()
        nxt.step(h)
        outcomes.setdefault(_state_key(nxt, actor), (nxt, h.id))
    return list(outcomes.values())


class _Search:
    """One rollout run: the fortification record and the completion budget."""

    def __init__(self, problem: SpiaProblem, params: RolloutParams) -> None:
        if params.depth not in (1, 2):
            raise ValueError(f"depth must be 1 or 2, got {params.depth}")
        if params.budget is not None and params.budget < 1:
            raise ValueError(f"budget must be >= 1 or None, got {params.budget}")
        self.candidates = candidate_order(params.base, params.candidates)
        self.base = Heuristic.from_id(params.base)
        self.params = params
        self.limit = _limit(problem)
        self.stats = RolloutStats()
        self.best: tuple[Cost, SpiaResult, list[int]] | None = None

    def _record(self, auction: SpiaAuction, choices: list[int]) -> Cost:
        res = result_of(auction)
        cost = cost_of(res)
        if self.best is None or cost < self.best[0]:
            self.best = (cost, res, choices)
        return cost

    def _budget_left(self) -> bool:
        return self.params.budget is None or self.stats.completions < self.params.budget

    def complete(self, auction: SpiaAuction, prefix: list[int], depth: int) -> Cost:
        """Finish ``auction`` (in place) with the depth-``depth`` policy; the cost."""
        if depth == 0:
            self.stats.completions += 1
            return self._record(auction, prefix + _finish(auction, self.base, self.limit))
        return self.run(auction, prefix, depth)

    def run(self, auction: SpiaAuction, prefix: list[int], depth: int) -> Cost:
        """The depth-``depth`` rollout policy from ``auction`` (in place)."""
        choices = list(prefix)
        #: the cost of finishing ``auction`` with the base policy, where a completion that
        #: ended the auction already did (depth 1 only: module docstring)
        known: Cost | None = None
        while not auction.done and len(choices) < self.limit:
            if not self._budget_left():
                choices += _finish(auction, self.base, self.limit - len(choices))
                break
            outcomes = distinct_outcomes(auction, self.candidates)
            if depth == self.params.depth:
                self.stats.decisions += 1
                self.stats.distinct_outcomes += len(outcomes)
            chosen = outcomes[0]  # the base heuristic's outcome (``known`` holds for it)
            if len(outcomes) > 1:
                best_cost: Cost | None = None
                for i, (nxt, k) in enumerate(outcomes):
                    if i == 0 and known is not None:
                        self.stats.completions += 1  # played already (module docstring)
                        cost, ended = known, True
                    else:
                        done = nxt.copy()
                        cost = self.complete(done, choices + [k], depth - 1)
                        ended = done.done
                    if best_cost is None or cost < best_cost:
                        best_cost, chosen = cost, (nxt, k)
                        known = cost if ended and depth == 1 else None
            auction.__dict__.update(chosen[0].__dict__)
            choices.append(chosen[1])
        return self._record(auction, choices)


def rollout(problem: SpiaProblem, params: RolloutParams | None = None) -> RolloutResult:
    """Fortified rollout of SPIA's per-decision heuristic choice (module docstring): the
    best finished schedule seen, never worse than the base heuristic's."""
    params = params or RolloutParams()
    search = _Search(problem, params)
    own = search.run(SpiaAuction(problem), [], params.depth)
    assert search.best is not None
    cost, best, choices = search.best
    search.stats.improved_by_fortification = cost < own
    return RolloutResult(best, tuple(choices), search.stats)


def replay(problem: SpiaProblem, choices: Sequence[int]) -> SpiaResult:
    """The schedule of playing ``choices`` decision by decision."""
    auction = SpiaAuction(problem)
    for k in choices:
        if auction.done:
            break
        auction.step(Heuristic.from_id(int(k)))
    return result_of(auction)
