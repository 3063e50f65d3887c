"""A learned per-decision heuristic policy for SPIA, trained by DAgger on rollout values.

Beyond seed B (which picks one heuristic per case, §5.4.2): at every decision of Alg. 2 (a
buyer's initial layer, then each bidding round) the policy picks the heuristic of that
decision. It looks one decision ahead without simulating further: the distinct outcomes of
the decision under the 32 heuristics (``rollout.distinct_outcomes``) are described by
``outcome_features`` (the acting robot's situation and what the outcome does: buy, wait or
jump, which task, which layer, the makespan spread it leaves), and an extra-trees regressor
predicts each outcome's regret — how much longer the finished schedule gets than with the
decision's best outcome, in hours, when the base heuristic finishes the auction (the one-step
rollout expert's values, cost-sensitive rather than its argmax, so the expert's many ties
carry no label noise). The outcome of least predicted regret is played; ties go to the base
heuristic.

``dagger`` is Ross et al.'s DAgger over any such decision process: iteration 0 rolls in with
the expert, later iterations with the current policy; every visited decision with more than
one outcome adds one row per outcome; the regressor is refitted on all rows.

Policy files are JSON (``FORMAT``; trees as plain arrays, no pickle): the feature names, the
candidate heuristics, the base heuristic and the trees, and (version 2, issue 26) where the
policy came from: ``training`` (``policies/origin.PolicyOrigin``: profile, rung, seed, cases,
SBS) and ``assemblyzoo`` (package version, commit). Version 1 files still load, with no origin
(docs/formats.md#per-decision-policy). ``from_dict`` checks every tree before any is walked:
children -1 or a later node, split features in range, one finite value per node.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.ensemble import ExtraTreesRegressor

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.rollout import (
    candidate_order,
    completion_cost,
    distinct_outcomes,
)
from assemblyzoo.planners.scheduling.spia import SpiaAuction, SpiaProblem, SpiaResult, result_of
from assemblyzoo.planners.scheduling.spia_decisions import (
    FEATURES,
    MODEL_FEATURES,
    H,
    decision_features,
    outcome_features,
    outcome_rows,
)
from assemblyzoo.policies.learned import export_trees
from assemblyzoo.policies.origin import PolicyOrigin
from assemblyzoo.policies.policy_checks import (
    check_features_and_ids,
    check_tree,
    flatten_trees,
    is_int,
)

FORMAT = "assemblyzoo-per-decision-policy"
VERSION = 2
#: versions ``from_dict`` reads (1: before provenance, issue 26)
READABLE_VERSIONS = (1, 2)
#: the keys of a file that describe where it came from, not what it plays
ORIGIN_KEYS = ("training", "assemblyzoo")

@dataclass(slots=True)
class DecisionRows:
    """Training rows: features, regret (h), and which decision each row belongs to."""

    x: list[NDArray[np.float64]] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    group: list[int] = field(default_factory=list)

    def add(self, feats: list[NDArray[np.float64]], regret: list[float]) -> None:
        g = (self.group[-1] + 1) if self.group else 0
        self.x += feats
        self.y += regret
        self.group += [g] * len(feats)

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.vstack(self.x), np.asarray(self.y, dtype=np.float64)


class OutcomeChooser:
    """What every per-decision learner plays (``PerDecisionPolicy``, the neural
    ``policies/neural_scorer.NeuralPerDecisionPolicy``): at each decision the distinct
    outcome of least ``predict``-ed regret; ``predict``'s first row is the base heuristic's
    outcome, so ties go to it. A subclass sets ``base``, ``candidates`` and ``predict``."""

    base: int
    candidates: tuple[int, ...]

    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    def choose(self, auction: SpiaAuction) -> tuple[SpiaAuction, int]:
        """The auction after the next decision, and the heuristic id played."""
        key = (self.base, self.candidates)
        if getattr(self, "_order", (None,))[0] != key:
            self._order = (key, candidate_order(self.base, self.candidates))
        outcomes = distinct_outcomes(auction, self._order[1])
        if len(outcomes) == 1:
            return outcomes[0]
        feats = decision_features(outcome_rows(auction, [nxt for nxt, _ in outcomes],
                                               auction.next_bidder()))
        return outcomes[int(np.argmin(self.predict(feats)))]

    def play(self, problem: SpiaProblem) -> tuple[SpiaResult, list[int]]:
        """A whole auction under the policy: the schedule and the heuristic of each decision."""
        auction, choices = SpiaAuction(problem), list[int]()
        limit = 200 * (len(problem.cities) + 1)
        while not auction.done and len(choices) < limit:
            auction, k = self.choose(auction)
            choices.append(k)
        return result_of(auction), choices


class PerDecisionPolicy(OutcomeChooser):
    """Extra-trees regressor of an outcome's regret; plays the outcome of least regret.

    Parameters: ``base`` (the heuristic finishing the expert's rollouts and winning ties),
    ``candidates`` (heuristic ids tried at each decision), ``n_estimators``,
    ``min_samples_leaf``, ``random_state``. Fitted: ``tree_arrays_``, ``n_rows_``. ``origin``:
    where it came from (``PolicyOrigin``; None: unknown, e.g. a version 1 file).
    """

    origin: PolicyOrigin | None = None

    def __init__(self, base: int = 5, candidates: Sequence[int] = tuple(range(N_HEURISTICS)),
                 n_estimators: int = 30, min_samples_leaf: int = 2,
                 random_state: int = 0) -> None:
        self.base = base
        self.candidates = tuple(int(k) for k in candidates)
        self.n_estimators = n_estimators
        self.min_samples_leaf = min_samples_leaf
        self.random_state = random_state

    def fit(self, x: NDArray[np.float64], y: NDArray[np.float64],
            group: NDArray[np.int64] | None = None) -> PerDecisionPolicy:
        """Fit the forest on rows ``x`` and regrets ``y`` (h); ``group`` (each row's decision,
        which the neural learner needs) is accepted and ignored: trees score rows alone."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != len(MODEL_FEATURES) or len(y) != len(x):
            raise ValueError(f"expected ({len(y)}, {len(MODEL_FEATURES)}) features, got "
                             f"{x.shape}")
        forest = ExtraTreesRegressor(n_estimators=int(self.n_estimators),
                                     min_samples_leaf=int(self.min_samples_leaf),
                                     random_state=int(self.random_state), n_jobs=1)
        forest.fit(x, np.asarray(y, dtype=np.float64))
        self.tree_arrays_ = export_trees(forest)
        self.n_rows_ = int(len(x))
        self._flat: Any = None
        return self

    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Predicted regret (h) of each row: every tree walked at once over flat arrays
        (equal to ``learned.predict_trees``; tests compare them)."""
        flat = getattr(self, "_flat", None)
        if flat is None or flat[0] is not self.tree_arrays_:
            flat = self._flat = (self.tree_arrays_, flatten_trees(self.tree_arrays_))
        left, right, feat, thr, value, roots = flat[1]
        z = np.atleast_2d(np.asarray(x, dtype=np.float32))
        node = np.broadcast_to(roots, (z.shape[0], len(roots))).copy()
        rows = np.arange(z.shape[0])[:, None]
        while True:
            inner = left[node] >= 0
            if not inner.any():
                break
            n = np.where(inner, node, roots)  # leaves stay put below
            go_left = z[rows, feat[n]] <= thr[n]
            node = np.where(inner, np.where(go_left, left[n], right[n]), node)
        return value[node].mean(axis=1)

    # -- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The file's document (version 2): the model, then ``training`` (the origin, null
        when unknown) and the ``assemblyzoo`` stamp of the code that wrote it."""
        from assemblyzoo.provenance import provenance

        if not hasattr(self, "tree_arrays_"):
            raise RuntimeError("fit the policy before saving it")
        origin = self.origin
        return {"format": FORMAT, "version": VERSION, "features": list(FEATURES),
                "base": self.base, "candidates": list(self.candidates),
                "params": {"n_estimators": self.n_estimators,
                           "min_samples_leaf": self.min_samples_leaf,
                           "random_state": self.random_state},
                "n_rows": self.n_rows_, "trees": self.tree_arrays_,
                "training": None if origin is None else origin.training_dict(),
                "assemblyzoo": (origin.package if origin is not None and origin.package
                                else provenance())}

    @staticmethod
    def model_part(doc: dict[str, Any]) -> dict[str, Any]:
        """``doc`` without its origin keys: what the policy plays (two runs on the same cases
        give equal model parts whatever the commit)."""
        return {k: v for k, v in doc.items() if k not in ORIGIN_KEYS}

    @staticmethod
    def from_dict(doc: dict[str, Any]) -> PerDecisionPolicy:
        """A policy from ``to_dict``'s document (version 1 or 2); every mismatch raises
        ``ValueError`` naming the key (``trees[3].left[5]``)."""
        _check_header(doc)
        trees = doc["trees"]
        for i, t in enumerate(trees):
            check_tree(t, f"trees[{i}]")
        params = doc.get("params", {})
        if not isinstance(params, dict) or not set(params) <= {
                "n_estimators", "min_samples_leaf", "random_state"} or not all(
                is_int(v) for v in params.values()):
            raise ValueError("params: integers n_estimators, min_samples_leaf, random_state")
        if not is_int(doc.get("n_rows", 0)):
            raise ValueError("n_rows: an integer")
        pol = PerDecisionPolicy(doc["base"], doc["candidates"], **params)
        pol.tree_arrays_ = trees
        pol.n_rows_ = int(doc.get("n_rows", 0))
        if doc["version"] >= 2 and doc.get("training") is not None:
            pol.origin = PolicyOrigin.from_training(doc["training"], doc.get("assemblyzoo"))
        return pol

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), allow_nan=False) + "\n")

    @staticmethod
    def load(path: str | Path) -> PerDecisionPolicy:
        return PerDecisionPolicy.from_dict(json.loads(Path(path).read_text()))


def _check_header(doc: Any) -> None:
    """Format, version, features, heuristic ids and the list of trees (docs/formats.md)."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"not a per-decision policy file (format must be {FORMAT!r})")
    if doc.get("version") not in READABLE_VERSIONS:
        raise ValueError(f"per-decision policy version {doc.get('version')!r} is not one this "
                         f"assemblyzoo reads ({', '.join(map(str, READABLE_VERSIONS))}); "
                         f"retrain it with this version's `train per-decision`")
    check_features_and_ids(doc)
    trees = doc.get("trees")
    if not isinstance(trees, list) or not trees:
        raise ValueError("trees: a non-empty list of trees is required")



# -- DAgger ------------------------------------------------------------------------------------
Option = tuple[Any, int]  # (state after the decision, action id)


@dataclass(frozen=True, slots=True)
class DecisionProcess:
    """What DAgger needs of a decision process (the SPIA one: ``spia_process``)."""

    start: Callable[[int], Any]  # episode index -> initial state
    done: Callable[[Any], bool]
    options: Callable[[Any], list[Option]]  # the distinct outcomes of the next decision
    features: Callable[[Any, Any], NDArray[np.float64]]  # (state, option state) -> features
    value: Callable[[Any], float]  # the expert's cost of an option state (lower is better)


def spia_process(problems: Sequence[SpiaProblem], base: int = 5,
                 candidates: Sequence[int] = tuple(range(N_HEURISTICS))) -> DecisionProcess:
    """SPIA as a decision process; the expert's value of an outcome is its completion by the
    base heuristic: (makespan, tool changes, summed makespan) folded into hours."""
    order = candidate_order(base, candidates)
    h = Heuristic.from_id(base)

    def value(a: SpiaAuction) -> float:
        c = completion_cost(a, h)
        return c[0] / H + 1e-3 * c[1] + 1e-6 * c[2] / H

    return DecisionProcess(
        start=lambda i: SpiaAuction(problems[i]),
        done=lambda a: a.done,
        options=lambda a: distinct_outcomes(a, order),
        features=lambda a, b: outcome_features(a, b, a.next_bidder()),
        value=value,
    )


def collect(process: DecisionProcess, episodes: Sequence[int], rows: DecisionRows,
            chooser: Callable[[Any, list[Option], NDArray[np.float64]], int] | None = None,
            max_decisions: int = 100_000) -> int:
    """Roll in on ``episodes`` (with the expert when ``chooser`` is None, else with
    ``chooser(state, options, features) -> index``); label every decision with more than one
    option by the expert's values (regret to the decision's best). Returns rows added."""
    added = 0
    for i in episodes:
        state = process.start(i)
        for _ in range(max_decisions):
            if process.done(state):
                break
            opts = process.options(state)
            if len(opts) == 1:
                state = opts[0][0]
                continue
            feats = decision_features(np.vstack([process.features(state, s) for s, _ in opts]))
            vals = np.array([process.value(s) for s, _ in opts])
            rows.add(list(feats), list(vals - vals.min()))
            added += len(opts)
            pick = int(np.argmin(vals)) if chooser is None else chooser(state, opts, feats)
            state = opts[pick][0]
    return added


def dagger(process: DecisionProcess, episodes: Sequence[int], policy: Any,
           iterations: int = 3, progress: Callable[[int, int], None] | None = None
           ) -> tuple[Any, DecisionRows, list[int]]:
    """DAgger: expert roll-in first, then ``iterations - 1`` roll-ins with the policy fitted
    on every row so far. ``policy`` has ``predict(x)`` and ``fit(x, y, group)`` (``group``:
    each row's decision, ``DecisionRows.group``; a ``fit(x, y)`` of two parameters is called
    without it). Returns the policy, the rows and the rows added per iteration."""
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    rows, added = DecisionRows(), []

    def chooser(state: Any, opts: list[Option], feats: NDArray[np.float64]) -> int:
        return int(np.argmin(policy.predict(feats)))

    for it in range(iterations):
        added.append(collect(process, episodes, rows, None if it == 0 else chooser))
        if _takes_group(policy.fit):
            policy.fit(*rows.arrays(), np.asarray(rows.group))
        else:
            policy.fit(*rows.arrays())
        if progress:
            progress(it, len(rows.y))
    return policy, rows, added


def _takes_group(fit: Callable[..., Any]) -> bool:
    """Whether ``fit`` takes a third positional argument (the rows' decisions)."""
    try:
        params = list(inspect.signature(fit).parameters.values())
    except (TypeError, ValueError):
        return False
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(p.kind in positional for p in params) >= 3 or any(
        p.kind == inspect.Parameter.VAR_POSITIONAL for p in params)
