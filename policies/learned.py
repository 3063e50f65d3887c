"""Learned selectors beyond seed B: per-case efficiency regression on all features.

The thesis's clustering policies closed about 1 % of the SBS -> VBS gap (Table 5.6). Two
choices make a scikit-learn regressor do better here:

- **Relative targets.** A case's efficiency under every heuristic shares a large common part
  (how hard the leftovers are); only the differences between heuristics matter for eq. 5.5's
  argmax. The forest therefore regresses ``eps_ik - mean_k eps_ik`` (one multi-output
  extremely-randomised-trees model), so its splits are spent on what separates heuristics.
- **A small portfolio.** Greedy forward selection keeps the ``portfolio_size`` heuristics that
  best cover the training VBS (starting from the SBS); fewer outputs means less noise in the
  argmax.

The fitted trees are exported as plain arrays (``tree_arrays_``) and ``select`` runs its own
traversal on them, so a policy reloaded from JSON (``persistence``) chooses exactly as the
fitted one, without pickle.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.ensemble import ExtraTreesRegressor

from assemblyzoo.policies.selectors import BaseSelector, IntArray
from assemblyzoo.policies.single_best import best_heuristic


def greedy_portfolio(y: NDArray[np.float64], size: int) -> list[int]:
    """Heuristic ids chosen one by one to maximise the mean per-case best efficiency over the
    portfolio; the first is the single best heuristic. Ties go to the lower id."""
    size = max(1, min(int(size), y.shape[1]))
    chosen = [best_heuristic(y)]
    best = y[:, chosen[0]].copy()
    while len(chosen) < size:
        gain = np.maximum(y, best[:, None]).mean(axis=0)
        gain[chosen] = -np.inf
        k = int(np.argmax(gain))
        chosen.append(k)
        best = np.maximum(best, y[:, k])
    return chosen


def export_trees(forest: ExtraTreesRegressor) -> list[dict[str, list[Any]]]:
    """Every tree as plain lists: children, split feature and threshold, leaf values."""
    out: list[dict[str, list[Any]]] = []
    for est in forest.estimators_:
        t = est.tree_
        out.append({
            "left": [int(v) for v in t.children_left],
            "right": [int(v) for v in t.children_right],
            "feature": [int(v) for v in t.feature],
            "threshold": [float(v) for v in t.threshold],
            "value": [[float(v) for v in row] for row in t.value[:, :, 0]],
        })
    return out


def predict_trees(trees: list[dict[str, list[Any]]], z: NDArray[np.float64]) -> NDArray[
        np.float64]:
    """Mean leaf value over the trees, (n, n_outputs). Inputs are compared in float32 as in
    scikit-learn's own trees, so the result matches ``forest.predict``."""
    x = np.asarray(z, dtype=np.float32)
    total: NDArray[np.float64] | None = None
    rows = np.arange(x.shape[0])
    for tree in trees:
        left = np.asarray(tree["left"], dtype=np.int64)
        right = np.asarray(tree["right"], dtype=np.int64)
        feat = np.asarray(tree["feature"], dtype=np.int64)
        thr = np.asarray(tree["threshold"], dtype=np.float64)
        value = np.asarray(tree["value"], dtype=np.float64)
        node = np.zeros(x.shape[0], dtype=np.int64)
        active = left[node] >= 0
        while np.any(active):
            n = node[active]
            go_left = x[rows[active], feat[n]] <= thr[n]
            node[active] = np.where(go_left, left[n], right[n])
            active = left[node] >= 0
        leaf = value[node]
        total = leaf if total is None else total + leaf
    assert total is not None
    return total / len(trees)


class ForestSelector(BaseSelector):
    """Extremely randomised trees on all normalised features predicting each portfolio
    heuristic's efficiency relative to the case mean; the argmax is chosen (eq. 5.5).

    Parameters: ``n_estimators``, ``min_samples_leaf`` (large leaves average out the noise
    of individual SPIA runs), ``max_features``, ``portfolio_size`` (None = all heuristics),
    ``random_state``.
    Fitted: ``portfolio_`` (heuristic ids, output order), ``tree_arrays_``,
    ``feature_importances_``.
    """

    def __init__(self, n_estimators: int = 100, min_samples_leaf: int = 20,
                 max_features: float = 1.0, portfolio_size: int | None = 8,
                 random_state: int = 0) -> None:
        self.n_estimators = n_estimators
        self.min_samples_leaf = min_samples_leaf
        self.max_features = max_features
        self.portfolio_size = portfolio_size
        self.random_state = random_state

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        size = y.shape[1] if self.portfolio_size is None else int(self.portfolio_size)
        if size < 1:
            raise ValueError(f"portfolio_size must be >= 1, got {self.portfolio_size}")
        self.portfolio_ = np.asarray(greedy_portfolio(y, size), dtype=np.int64)
        rel = y[:, self.portfolio_] - y.mean(axis=1, keepdims=True)
        forest = ExtraTreesRegressor(n_estimators=int(self.n_estimators),
                                     min_samples_leaf=int(self.min_samples_leaf),
                                     max_features=self.max_features,
                                     random_state=self.random_state, n_jobs=1)
        forest.fit(z, rel)
        self.tree_arrays_ = export_trees(forest)
        self.feature_importances_ = np.asarray(forest.feature_importances_, dtype=np.float64)

    def predict_relative(self, features: NDArray[np.float64]) -> NDArray[np.float64]:
        """Predicted efficiency minus the case mean for each portfolio heuristic, (n, P)."""
        z = self.scaling_.transform(np.asarray(features, dtype=np.float64))
        return predict_trees(self.tree_arrays_, z)

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        pred = predict_trees(self.tree_arrays_, z)
        return self.portfolio_[np.argmax(pred, axis=1)]


class BestOfPortfolioSelector(BaseSelector):
    """Not a feature-based selector: run the ``portfolio_size`` heuristics of the greedy
    portfolio (``greedy_portfolio`` on the training cases) and keep the best schedule.

    It costs ``portfolio_size`` SPIA runs per case instead of one, so it is reported apart from
    the selectors; it shows how much of the SBS -> VBS gap a few runs buy when the case
    features do not predict the per-case best. ``select(features, efficiencies)`` reads only
    the portfolio's columns of ``efficiencies`` (the runs it would make).
    """

    needs_runs = True

    def __init__(self, portfolio_size: int = 2) -> None:
        self.portfolio_size = portfolio_size

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        if int(self.portfolio_size) < 1:
            raise ValueError(f"portfolio_size must be >= 1, got {self.portfolio_size}")
        self.portfolio_ = np.asarray(greedy_portfolio(y, int(self.portfolio_size)),
                                     dtype=np.int64)

    def select(self, features: NDArray[np.float64],  # type: ignore[override]
               efficiencies: NDArray[np.float64] | None = None) -> IntArray:
        if not hasattr(self, "portfolio_"):
            raise RuntimeError("BestOfPortfolioSelector is not fitted; call fit() first")
        if efficiencies is None:
            raise ValueError("best-of-portfolio runs its heuristics: pass their efficiencies, "
                             "select(features, efficiencies)")
        y = np.asarray(efficiencies, dtype=np.float64)
        if y.ndim != 2 or y.shape[1] != self.n_heuristics_ or y.shape[0] != len(features):
            raise ValueError(f"efficiencies must be (n_cases, {self.n_heuristics_}), "
                             f"got shape {y.shape}")
        runs = y[:, self.portfolio_]
        if not np.all(np.isfinite(runs)):
            raise ValueError("the portfolio's efficiencies contain NaN or infinite values")
        return self.portfolio_[np.argmax(runs, axis=1)]
