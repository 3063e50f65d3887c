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
)
from assemblyzoo.policies.learned import export_trees
from assemblyzoo.policies.origin import PolicyOrigin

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


class PerDecisionPolicy:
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

    def fit(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> PerDecisionPolicy:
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
            flat = self._flat = (self.tree_arrays_, _flatten(self.tree_arrays_))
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

    def choose(self, auction: SpiaAuction) -> tuple[SpiaAuction, int]:
        """The auction after the next decision, and the heuristic id played."""
        key = (self.base, self.candidates)
        if getattr(self, "_order", (None,))[0] != key:
            self._order = (key, candidate_order(self.base, self.candidates))
        outcomes = distinct_outcomes(auction, self._order[1])
        if len(outcomes) == 1:
            return outcomes[0]
        actor = auction.next_bidder()
        feats = decision_features(np.vstack([outcome_features(auction, nxt, actor)
                                             for nxt, _ in outcomes]))
        return outcomes[int(np.argmin(self.predict(feats)))]

    def play(self, problem: SpiaProblem) -> tuple[SpiaResult, list[int]]:
        """A whole auction under the policy: the schedule and the heuristic of each decision."""
        auction, choices = SpiaAuction(problem), list[int]()
        limit = 200 * (len(problem.cities) + 1)
        while not auction.done and len(choices) < limit:
            auction, k = self.choose(auction)
            choices.append(k)
        return result_of(auction), choices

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
            _check_tree(t, f"trees[{i}]")
        params = doc.get("params", {})
        if not isinstance(params, dict) or not set(params) <= {
                "n_estimators", "min_samples_leaf", "random_state"} or not all(
                _is_int(v) for v in params.values()):
            raise ValueError("params: integers n_estimators, min_samples_leaf, random_state")
        if not _is_int(doc.get("n_rows", 0)):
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


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _check_header(doc: Any) -> None:
    """Format, version, features, heuristic ids and the list of trees (docs/formats.md)."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"not a per-decision policy file (format must be {FORMAT!r})")
    if doc.get("version") not in READABLE_VERSIONS:
        raise ValueError(f"per-decision policy version {doc.get('version')!r} is not one this "
                         f"assemblyzoo reads ({', '.join(map(str, READABLE_VERSIONS))}); "
                         f"retrain it with this version's `train per-decision`")
    if doc.get("features") != list(FEATURES):
        raise ValueError("features: the file's feature names differ from this version's")
    candidates = doc.get("candidates")
    ids = [doc.get("base"), *(candidates if isinstance(candidates, list) else [])]
    if not isinstance(candidates, list) or not candidates or not all(
            _is_int(k) and 0 <= k < N_HEURISTICS for k in ids):
        raise ValueError(f"base/candidates: heuristic ids must be ints in "
                         f"0..{N_HEURISTICS - 1}")
    trees = doc.get("trees")
    if not isinstance(trees, list) or not trees:
        raise ValueError("trees: a non-empty list of trees is required")


def _check_tree(t: Any, where: str) -> None:
    """One exported tree (``learned.export_trees``): five arrays of one length n; children
    -1 (a leaf, both) or a later node; an inner node's split feature in range; one finite
    value per node (a regressor's one output). Vectorised: a policy of many deep trees is
    checked in milliseconds; the message names the first bad entry."""
    keys = ("left", "right", "feature", "threshold", "value")
    if not isinstance(t, dict) or set(t) != set(keys):
        raise ValueError(f"{where}: an object with exactly {', '.join(keys)}")
    n = len(t["left"]) if isinstance(t["left"], list) else 0
    for key in keys:
        if not isinstance(t[key], list) or len(t[key]) != n or n == 0:
            raise ValueError(f"{where}.{key}: needs {n or 'one or more'} entries, like left")
    arrays = {k: _integers(t[k], f"{where}.{k}") for k in ("left", "right", "feature")}
    idx = np.arange(n)
    for key in ("left", "right"):
        c = arrays[key]
        _first_bad(~((c == -1) | ((c > idx) & (c < n))), f"{where}.{key}",
                   f"a child must be -1 or a later node in 0..{n - 1}")
    leaf = arrays["left"] == -1
    _first_bad(leaf != (arrays["right"] == -1), f"{where}.right", "a node has both children "
               "or neither")
    n_feat = len(MODEL_FEATURES)
    f = arrays["feature"]
    _first_bad(~leaf & ((f < 0) | (f >= n_feat)), f"{where}.feature",
               f"a split feature must be in 0..{n_feat - 1}")
    thr = _numbers(t["threshold"], f"{where}.threshold", (n,))
    _first_bad(~np.isfinite(thr), f"{where}.threshold", "a finite number")
    value = _numbers(t["value"], f"{where}.value", (n, 1))
    _first_bad(~np.isfinite(value[:, 0]), f"{where}.value", "one finite number per node")


def _integers(values: list[Any], where: str) -> NDArray[np.int64]:
    """``values`` as int64, or ``ValueError`` when any is not an integer (bools included)."""
    if not all(_is_int(v) for v in values):
        bad = next(i for i, v in enumerate(values) if not _is_int(v))
        raise ValueError(f"{where}[{bad}]: an integer, got {values[bad]!r}")
    return np.asarray(values, dtype=np.int64)


def _numbers(values: list[Any], where: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``values`` as float64 of ``shape`` (``ValueError`` naming ``where`` otherwise)."""
    try:
        out = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        out = np.empty(0)
    if out.shape != shape or any(isinstance(v, bool) for v in values):
        what = "numbers" if len(shape) == 1 else "one-number lists [v]"
        raise ValueError(f"{where}: {shape[0]} {what}")
    return out


def _first_bad(bad: NDArray[np.bool_], where: str, why: str) -> None:
    if bad.any():
        raise ValueError(f"{where}[{int(np.flatnonzero(bad)[0])}]: {why}")


def _flatten(trees: list[dict[str, list[Any]]]) -> tuple[NDArray, ...]:
    """The trees as one node array each (children offset to global indices) and the roots."""
    sizes = [len(t["left"]) for t in trees]
    off = np.cumsum([0] + sizes[:-1])
    left = np.concatenate([np.where(np.asarray(t["left"]) >= 0, np.asarray(t["left"]) + o, -1)
                           for t, o in zip(trees, off, strict=True)])
    right = np.concatenate([np.where(np.asarray(t["right"]) >= 0,
                                     np.asarray(t["right"]) + o, -1)
                            for t, o in zip(trees, off, strict=True)])
    feat = np.concatenate([np.maximum(np.asarray(t["feature"]), 0) for t in trees])
    thr = np.concatenate([np.asarray(t["threshold"], dtype=np.float64) for t in trees])
    value = np.concatenate([np.asarray(t["value"], dtype=np.float64)[:, 0] for t in trees])
    return (left.astype(np.int64), right.astype(np.int64), feat.astype(np.int64), thr, value,
            off.astype(np.int64))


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
    on every row so far. ``policy`` has ``fit(x, y)`` and ``predict(x)``. Returns the policy,
    the rows and the rows added per iteration."""
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    rows, added = DecisionRows(), []

    def chooser(state: Any, opts: list[Option], feats: NDArray[np.float64]) -> int:
        return int(np.argmin(policy.predict(feats)))

    for it in range(iterations):
        added.append(collect(process, episodes, rows, None if it == 0 else chooser))
        policy.fit(*rows.arrays())
        if progress:
            progress(it, len(rows.y))
    return policy, rows, added
