"""Held-out evaluation of heuristic selectors (seed B §5.5.2-5.5.3, Table 5.6;
docs/wing-cell.md#heuristic-selection).

Seed B trains on 800 randomly chosen cases of a profile and tests on the remaining 200. Every
selector is reported against the single best heuristic (SBS, chosen on the training cases) and
the per-case oracle (VBS): closed gap = (selector - SBS) / (VBS - SBS) on the test cases, and
pick rate = how often the chosen heuristic is a per-case best.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.policies.features import check_xy
from assemblyzoo.policies.selectors import (
    BaseSelector,
    SingleBestSelector,
    VirtualBestSelector,
)

SelectorFactory = Callable[[], BaseSelector]


def train_test_split_indices(n_cases: int, n_test: int | None = None,
                             random_state: int = 0) -> tuple[NDArray[np.int64],
                                                             NDArray[np.int64]]:
    """Seeded random split: (train ids, test ids), each sorted. ``n_test`` defaults to 20 %
    of the cases (200 of 1000, as in seed B §5.5.2)."""
    if n_cases < 2:
        raise ValueError(f"need at least two cases to split, got {n_cases}")
    n_test = int(round(0.2 * n_cases)) if n_test is None else int(n_test)
    if not 1 <= n_test < n_cases:
        raise ValueError(f"n_test must be in 1..{n_cases - 1}, got {n_test}")
    perm = np.random.default_rng(random_state).permutation(n_cases)
    return np.sort(perm[n_test:]), np.sort(perm[:n_test])


def kfold_indices(n_cases: int, n_folds: int = 5, random_state: int = 0,
                  ) -> list[tuple[NDArray[np.int64], NDArray[np.int64]]]:
    """Seeded k-fold split: every case is in exactly one test fold."""
    if not 2 <= n_folds <= n_cases:
        raise ValueError(f"n_folds must be in 2..{n_cases}, got {n_folds}")
    perm = np.random.default_rng(random_state).permutation(n_cases)
    folds = np.array_split(perm, n_folds)
    return [(np.sort(np.concatenate([f for j, f in enumerate(folds) if j != i])),
             np.sort(folds[i])) for i in range(n_folds)]


def chosen_efficiency(efficiencies: NDArray[np.float64],
                      heuristic_ids: NDArray[np.int64]) -> NDArray[np.float64]:
    """Efficiency each case gets from its chosen heuristic, (n,)."""
    ids = np.asarray(heuristic_ids, dtype=np.int64)
    return efficiencies[np.arange(efficiencies.shape[0]), ids]


def closed_gap(selector_mean: float, sbs_mean: float, vbs_mean: float) -> float:
    """(selector - SBS) / (VBS - SBS); NaN when VBS = SBS (nothing to close)."""
    gap = vbs_mean - sbs_mean
    return float((selector_mean - sbs_mean) / gap) if gap > 1e-12 else float("nan")


@dataclass(frozen=True, slots=True)
class SelectorScore:
    """One selector on one test set: mean efficiency, closed gap, pick rate."""

    mean_efficiency: float
    closed_gap: float
    pick_rate: float


def score_choices(efficiencies: NDArray[np.float64], heuristic_ids: NDArray[np.int64],
                  sbs_id: int, atol: float = 1e-12) -> SelectorScore:
    """Score the chosen ids on test efficiencies against the (training) SBS and the VBS."""
    got = chosen_efficiency(efficiencies, heuristic_ids)
    best = efficiencies.max(axis=1)
    mean = float(got.mean())
    return SelectorScore(mean, closed_gap(mean, float(efficiencies[:, sbs_id].mean()),
                                          float(best.mean())),
                         float(np.mean(got >= best - atol)))


def evaluate_split(factories: Mapping[str, SelectorFactory], features: NDArray[np.float64],
                   efficiencies: NDArray[np.float64], train: NDArray[np.int64],
                   test: NDArray[np.int64]) -> tuple[dict[str, SelectorScore],
                                                     dict[str, BaseSelector]]:
    """Fit every selector on ``train`` and score it on ``test``; ``sbs`` and ``vbs`` are
    always included. Returns (scores, fitted selectors), in the order sbs, vbs, then given."""
    x, y = check_xy(features, efficiencies)
    assert y is not None
    fitted: dict[str, BaseSelector] = {"sbs": SingleBestSelector().fit(x[train], y[train])}
    sbs_id = fitted["sbs"].heuristic_  # type: ignore[attr-defined]
    vbs = VirtualBestSelector()
    vbs.fit(x[train], y[train])
    fitted["vbs"] = vbs
    choices = {"sbs": fitted["sbs"].select(x[test]), "vbs": vbs.select(x[test], y[test])}
    for name, make in factories.items():
        if name in ("sbs", "vbs"):
            continue
        fitted[name] = make().fit(x[train], y[train])
        if getattr(fitted[name], "needs_runs", False):  # runs heuristics: reads their results
            choices[name] = fitted[name].select(x[test], y[test])  # type: ignore[call-arg]
        else:
            choices[name] = fitted[name].select(x[test])
    scores = {name: score_choices(y[test], ids, sbs_id) for name, ids in choices.items()}
    return scores, fitted


def cross_validate(factories: Mapping[str, SelectorFactory], features: NDArray[np.float64],
                   efficiencies: NDArray[np.float64], n_folds: int = 5,
                   random_state: int = 0) -> dict[str, dict[str, float]]:
    """k-fold CV: per selector, the mean and std over folds of mean efficiency and closed gap,
    and the pooled closed gap (gap sums over all folds, less noisy than the fold mean)."""
    per: dict[str, list[SelectorScore]] = {}
    for train, test in kfold_indices(features.shape[0], n_folds, random_state):
        scores, _ = evaluate_split(factories, features, efficiencies, train, test)
        for name, s in scores.items():
            per.setdefault(name, []).append(s)
    sbs = np.array([s.mean_efficiency for s in per["sbs"]])
    vbs = np.array([s.mean_efficiency for s in per["vbs"]])
    out: dict[str, dict[str, float]] = {}
    for name, rows in per.items():
        eff = np.array([s.mean_efficiency for s in rows])
        gaps = np.array([s.closed_gap for s in rows])
        out[name] = {"mean_efficiency": float(eff.mean()), "mean_efficiency_std": float(eff.std()),
                     "closed_gap": float(np.nanmean(gaps)) if np.any(np.isfinite(gaps))
                     else float("nan"),
                     "closed_gap_std": float(np.nanstd(gaps)) if np.any(np.isfinite(gaps))
                     else float("nan"),
                     "closed_gap_pooled": closed_gap(float(eff.sum()), float(sbs.sum()),
                                                     float(vbs.sum())),
                     "pick_rate": float(np.mean([s.pick_rate for s in rows]))}
    return out


def make_selector(method: str, random_state: int = 0, **params: object) -> BaseSelector:
    """A fresh selector by CLI name: ``sbs``, ``random``, ``kmeans``, ``axis`` (or
    ``axis_aligned``), ``kmeans_relative``, ``axis_relative``, ``forest``; ``best_of_<k>`` is
    the run-k portfolio (``learned.BestOfPortfolioSelector``), not a feature-based selector."""
    from assemblyzoo.policies.learned import BestOfPortfolioSelector, ForestSelector
    from assemblyzoo.policies.selectors import (
        AxisAlignedSelector,
        KMeansSelector,
        RandomSelector,
    )

    p: dict = dict(params)
    if method == "sbs":
        return SingleBestSelector()
    if method == "random":
        return RandomSelector(random_state=random_state)
    if method in ("kmeans", "kmeans_relative"):
        p.setdefault("relative_modes", method == "kmeans_relative")
        return KMeansSelector(random_state=random_state, **p)
    if method in ("axis", "axis_aligned", "axis_relative"):
        p.setdefault("relative_modes", method == "axis_relative")
        return AxisAlignedSelector(**p)
    if method == "forest":
        return ForestSelector(random_state=random_state, **p)
    if method.startswith("best_of_"):
        return BestOfPortfolioSelector(portfolio_size=int(method.removeprefix("best_of_")))
    raise ValueError(f"unknown selector method {method!r}; choose from {SELECTOR_METHODS}")


SELECTOR_METHODS = ("kmeans", "axis", "forest", "kmeans_relative", "axis_relative", "sbs",
                    "random")
