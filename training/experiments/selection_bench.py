"""``assemblyzoo bench selection``: seed B Ch. 5 heuristic selection (Tables 5.5-5.6, Fig. 5.6).

One profile's SPIA dataset (``--data FILE`` or generated with ``spia_dataset.generate``) is
split 80 / 20 (800 / 200 of 1000 cases, seed B §5.5.2). On the training cases: the STLSQ
sparsity sweep (Table 5.5), the dominant modes, and every selector; on the test cases: mean
efficiency, closed gap (selector - SBS) / (VBS - SBS) and pick rate (Table 5.6). The forest's
hyper-parameters are chosen by k-fold CV inside the training cases only. A k-fold CV over all
cases is reported too (``cv``), since 200 test cases give a noisy closed gap. ``best_of_k``
runs the k heuristics of a greedy training portfolio and keeps the best: not a feature-based
selector (k SPIA runs per case), reported to show what a few runs buy.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: seed B Table 5.5 (lambda, mean R^2, modes) and Table 5.6 (test efficiency, %)
THESIS: dict[str, dict[str, Any]] = {
    "ch5-1": {"sparsity": [(0, 0.541, [1, 2, 3, 4, 5, 6, 7]), (3, 0.538, [1, 2, 5, 6, 7]),
                           (6, 0.528, [2, 5, 6]), (8, 0.501, [2, 6])],
              "test": {"sbs": 74.95, "axis_aligned": 74.95, "kmeans": 75.00, "vbs": 78.69}},
    "ch5-2": {"sparsity": [(0, 0.720, [1, 2, 3, 4, 5, 6, 7]), (3, 0.718, [1, 2, 5, 6, 7]),
                           (6, 0.713, [1, 2, 5]), (8, 0.708, [2, 5])],
              "test": {"sbs": 73.94, "axis_aligned": 74.08, "kmeans": 73.96, "vbs": 77.90}},
}
ORDER = ("sbs", "vbs", "random", "kmeans", "axis_aligned", "kmeans_relative", "axis_relative",
         "forest", "best_of_2", "best_of_3")
FOREST_GRID = ({"portfolio_size": 4, "min_samples_leaf": 10},
               {"portfolio_size": 8, "min_samples_leaf": 10},
               {"portfolio_size": 8, "min_samples_leaf": 30},
               {"portfolio_size": 32, "min_samples_leaf": 10},
               {"portfolio_size": 32, "min_samples_leaf": 30})


def tune_forest(x: np.ndarray, y: np.ndarray, n_folds: int, seed: int,
                grid: tuple[dict[str, Any], ...] = FOREST_GRID) -> dict[str, Any]:
    """The ``grid`` entry with the best pooled CV closed gap on (x, y) (training cases)."""
    from assemblyzoo.policies.evaluation import cross_validate, make_selector

    best: tuple[float, dict[str, Any]] | None = None
    for params in grid:
        make = functools.partial(make_selector, "forest", seed, **params)
        cv = cross_validate({"forest": make}, x, y, n_folds, seed + 1)
        gap = cv["forest"]["closed_gap_pooled"]
        if best is None or gap > best[0]:
            best = (gap, dict(params))
    assert best is not None
    return best[1]


@dataclass(frozen=True, slots=True)
class SelectionBenchArgs:
    """The parameters of ``bench selection`` (its CLI options of the same names); the data
    (features, efficiencies) are passed to :func:`run_benchmark` beside them."""

    profile: str = "ch5-1"
    seed: int = 0
    folds: int = 5
    plot: str | None = None
    forest_grid: tuple[dict[str, Any], ...] = FOREST_GRID


@dataclass(frozen=True, slots=True)
class SelectionRun:
    """What :func:`select_and_score` computed: the JSON-ready ``result`` (module docstring)
    and every selector as fitted on the training split (``fitted``, by name; ``train`` and
    ``test``: the split's row indices), so that a caller uses them without fitting again."""

    result: dict[str, Any]
    fitted: dict[str, Any]
    train: np.ndarray
    test: np.ndarray


def run_benchmark(x: np.ndarray, y: np.ndarray, args: SelectionBenchArgs,
                  extended: np.ndarray | None = None) -> dict[str, Any]:
    """The JSON-ready result of :func:`select_and_score`."""
    return select_and_score(x, y, args, extended).result


def select_and_score(x: np.ndarray, y: np.ndarray, args: SelectionBenchArgs,
                     extended: np.ndarray | None = None) -> SelectionRun:
    """Every selector fitted and scored on features ``x`` (n, 7) and efficiencies ``y``
    (n, 32); ``extended`` (n, m) adds a ``forest_extended`` row trained on ``[x, extended]``."""
    profile, seed, n_folds, plot = args.profile, args.seed, args.folds, args.plot
    forest_grid = args.forest_grid
    from assemblyzoo.policies.evaluation import (
        SelectorFactory,
        cross_validate,
        evaluate_split,
        make_selector,
        train_test_split_indices,
    )
    from assemblyzoo.policies.single_best import SingleBest
    from assemblyzoo.policies.sparse_regression import choose_lambda, sparsity_sweep

    train, test = train_test_split_indices(x.shape[0], random_state=seed)
    sweep = sparsity_sweep(x[train], y[train])
    chosen = choose_lambda(sweep)
    sweep_rel = sparsity_sweep(x[train], y[train], relative=True)
    forest_params = tune_forest(x[train], y[train], n_folds, seed, forest_grid)
    factories: dict[str, SelectorFactory] = {
        name: functools.partial(make_selector, name, seed) for name in ORDER
        if name not in ("sbs", "vbs", "forest")}
    factories["forest"] = functools.partial(make_selector, "forest", seed, **forest_params)
    scores, fitted = evaluate_split(factories, x, y, train, test)
    cv = cross_validate(factories, x, y, n_folds, seed)
    order = list(ORDER)
    if extended is not None:
        xe = np.hstack([x, extended])
        ext_params = tune_forest(xe[train], y[train], n_folds, seed, forest_grid)
        ext: dict[str, SelectorFactory] = {
            "forest_extended": functools.partial(make_selector, "forest", seed, **ext_params)}
        s_ext, _ = evaluate_split(ext, xe, y, train, test)
        scores["forest_extended"] = s_ext["forest_extended"]
        cv["forest_extended"] = cross_validate(ext, xe, y, n_folds, seed)["forest_extended"]
        order.append("forest_extended")
    plots: dict[str, str] = {}
    if plot:
        from assemblyzoo.policies.plots import selector_map

        base = Path(plot)
        for name in ("kmeans", "axis_aligned", "forest"):
            sel: Any = fitted[name]
            # the forest looks at every feature: map its two most important ones
            modes = sel.modes_ if hasattr(sel, "modes_") else [
                int(j) for j in np.argsort(-sel.feature_importances_, kind="stable")[:2]]
            p = base if name == "kmeans" else base.with_name(f"{base.stem}_{name}{base.suffix}")
            sc = scores[name]
            selector_map(sel, x[train], x[test], modes, p,
                         title=f"{profile}: {name}, test {sc.mean_efficiency:.2%}, closed gap "
                               f"{sc.closed_gap:.1%}")
            plots[name] = str(p)
    result = {
        "benchmark": "selection",
        "profile": profile,
        "cases": int(x.shape[0]), "n_train": int(train.size), "n_test": int(test.size),
        "seed": seed,
        "sparsity": [r.to_dict() for r in sweep],
        "lambda": chosen.lam,
        "modes": list(chosen.modes),
        "selector_modes": {n: [int(j) + 1 for j in fitted[n].modes_]  # type: ignore[attr-defined]
                           for n in ("kmeans", "axis_aligned", "kmeans_relative",
                                     "axis_relative")},
        "sparsity_relative": [r.to_dict() for r in sweep_rel],
        "sbs_heuristic": int(fitted["sbs"].heuristic_),  # type: ignore[attr-defined]
        # the record of the one SBS rule (docs/formats.md#single-best-heuristic): the training
        # split's cases are drawn by the split seed, so no first case or dataset seed
        "sbs": SingleBest.of(y[train], profile, None, None).to_dict(),
        "forest_params": forest_params,
        "test": {n: scores[n].mean_efficiency for n in order},
        "closed_gap": {n: scores[n].closed_gap for n in order},
        "pick_rate": {n: scores[n].pick_rate for n in order},
        "cv": {n: cv[n] for n in order},
        "plots": plots,
        "thesis": THESIS.get(profile),
    }
    return SelectionRun(result, dict(fitted), train, test)


def format_tables(result: dict[str, Any]) -> str:
    """Tables 5.5 and 5.6 beside the thesis's values, as text."""
    th = THESIS.get(result["profile"])
    lines = [f"Seed B Table 5.5 ({result['profile']}, {result['n_train']} training cases): "
             f"STLSQ sparsity sweep", f"{'lambda':>7}{'R2 mean':>9}  {'modes':<22}{'thesis':>20}"]
    th_rows = {float(r[0]): r for r in th["sparsity"]} if th else {}
    for row in result["sparsity"]:
        t = th_rows.get(float(row["lambda"]))
        lines.append(f"{row['lambda']:>7.1f}{row['r2_mean']:>9.3f}  {str(row['modes']):<22}"
                     + (f"{t[1]:>7.3f} {str(t[2]):<13}" if t else ""))
    lines.append(f"chosen lambda {result['lambda']:g}, dominant modes {result['modes']}; "
                 f"selector modes {result['selector_modes']}")
    lines.append(f"Seed B Table 5.6 ({result['n_test']} test cases; SBS = id "
                 f"{result['sbs_heuristic']}, chosen on the {result['n_train']} training cases; "
                 f"forest {result['forest_params']})")
    lines.append(f"{'selector':<17}{'test eff':>9}{'closed gap':>11}{'pick':>7}"
                 f"{'cv eff':>9}{'cv gap':>8}{'thesis':>8}")
    for n in result["test"]:
        t = th["test"].get(n) if th else None
        cv = result["cv"][n]
        lines.append(f"{n:<17}{result['test'][n]:>9.2%}{result['closed_gap'][n]:>11.1%}"
                     f"{result['pick_rate'][n]:>7.1%}{cv['mean_efficiency']:>9.2%}"
                     f"{cv['closed_gap_pooled']:>8.1%}" + (f"{t:>7.2f}%" if t else ""))
    if result["plots"]:
        lines.append("plots: " + ", ".join(result["plots"].values()))
    return "\n".join(lines)
