"""Heuristic selectors of seed B §5.4.2 / §5.5.2 and the SBS / VBS / random yardsticks.

Every selector follows the scikit-learn conventions: ``__init__`` only stores parameters,
``fit(features, efficiencies)`` validates its input and returns ``self``, fitted attributes end
in ``_``, ``select(features) -> heuristic ids`` (int64, shape (n,)). ``features`` are the raw
Table 5.3 variables (n, 7); each selector normalises them with the training range itself.
``efficiencies`` are eq. 5.3 efficiencies (n, 32) of the heuristic ids 0..31.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator
from sklearn.cluster import KMeans

from assemblyzoo.policies.features import MinMaxScaling, check_xy
from assemblyzoo.policies.single_best import best_heuristic
from assemblyzoo.policies.sparse_regression import (
    DEFAULT_LAMBDAS,
    SparseEfficiencyModel,
    choose_lambda,
    sparsity_sweep,
)

IntArray = NDArray[np.int64]


class BaseSelector(BaseEstimator):
    """Common validation; subclasses implement ``_fit`` and ``_select``. Parameters follow
    scikit-learn's estimator contract (``BaseEstimator``: each ``__init__`` argument is stored
    under its own name, so ``get_params`` / ``set_params`` / ``clone`` work and the JSON
    policy files store ``get_params()``)."""

    def fit(self, features: NDArray[np.float64],
            efficiencies: NDArray[np.float64]) -> BaseSelector:
        x, y = check_xy(features, efficiencies)
        assert y is not None
        self.n_features_in_ = x.shape[1]
        self.n_heuristics_ = y.shape[1]
        self.scaling_ = MinMaxScaling.fit(x)
        self._fit(self.scaling_.transform(x), y)
        return self

    def select(self, features: NDArray[np.float64]) -> IntArray:
        """Heuristic id chosen for every case, shape (n,)."""
        if not hasattr(self, "n_heuristics_"):
            raise RuntimeError(f"{type(self).__name__} is not fitted; call fit() first")
        x, _ = check_xy(features, n_features=self.n_features_in_)
        return np.asarray(self._select(self.scaling_.transform(x)), dtype=np.int64)

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        raise NotImplementedError

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        raise NotImplementedError


class SingleBestSelector(BaseSelector):
    """SBS: the heuristic with the highest mean training efficiency, for every case
    (seed B Table 5.6 "Single Top Heuristic"; the thesis finds M28 = id 27), chosen by
    ``single_best.best_heuristic``, the one SBS rule of every command."""

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        self.heuristic_ = best_heuristic(y)

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        return np.full(z.shape[0], self.heuristic_, dtype=np.int64)


class VirtualBestSelector(BaseSelector):
    """VBS: the per-case oracle (Table 5.6 "Max Possible Efficiency"). It needs the cases'
    efficiencies, so it is called as ``select(features, efficiencies)``."""

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        pass

    def select(self, features: NDArray[np.float64],  # type: ignore[override]
               efficiencies: NDArray[np.float64] | None = None) -> IntArray:
        if efficiencies is None:
            raise ValueError("the virtual best selector is an oracle: pass the cases' "
                             "efficiencies, select(features, efficiencies)")
        _, y = check_xy(features, efficiencies)
        assert y is not None
        return np.argmax(y, axis=1).astype(np.int64)


class RandomSelector(BaseSelector):
    """Uniformly random heuristic per case; the same ``random_state`` gives the same ids."""

    def __init__(self, random_state: int = 0) -> None:
        self.random_state = random_state

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        pass

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        rng = np.random.default_rng(self.random_state)
        return np.asarray(rng.integers(0, self.n_heuristics_, size=z.shape[0],
                                       dtype=np.int64))


def resolve_modes(z: NDArray[np.float64], y: NDArray[np.float64], modes: Sequence[int] | None,
                  n_modes: int, lam: float | None, relative: bool = False,
                  lambdas: Sequence[float] = DEFAULT_LAMBDAS) -> tuple[list[int], float]:
    """Dominant modes (0-based, strongest first) for clustering, and the lambda used.

    ``modes`` given: used as they are. Otherwise lambda is ``lam`` or, when None, chosen by the
    sweep of Table 5.5 (``choose_lambda``); the ``n_modes`` strongest dominant modes are kept,
    topped up with the strongest remaining lambda = 0 modes if too few survive. ``relative``
    fits the models on efficiencies relative to the case mean (``SparseEfficiencyModel``).
    """
    if modes is not None:
        out = [int(j) for j in modes]
        if not out or len(set(out)) != len(out) or min(out) < 0 or max(out) >= z.shape[1]:
            raise ValueError(f"modes must be distinct feature indices in 0..{z.shape[1] - 1}, "
                             f"got {list(modes)}")
        return out, float("nan") if lam is None else float(lam)
    if lam is None:
        lam = choose_lambda(sparsity_sweep(z, y, lambdas, relative=relative)).lam
    model = SparseEfficiencyModel(threshold=lam, relative=relative).fit(z, y)
    w = model.mode_weights()
    picked = sorted(model.modes_, key=lambda j: (-w[j], j))[:n_modes]
    if len(picked) < n_modes:
        w0 = SparseEfficiencyModel(threshold=0.0, relative=relative).fit(z, y).mode_weights()
        rest = sorted((j for j in range(z.shape[1]) if j not in picked), key=lambda j: -w0[j])
        picked += rest[: n_modes - len(picked)]
    return picked, float(lam)


def top_heuristic(y: NDArray[np.float64], fallback: int) -> int:
    """Eq. 5.7: the heuristic of highest mean efficiency over the cases ``y``; ``fallback``
    for an empty group."""
    return int(np.argmax(y.mean(axis=0))) if y.shape[0] else int(fallback)


class KMeansSelector(BaseSelector):
    """Seed B §5.5.2 (II): k-means in the dominant modes, top heuristic per cluster (eq. 5.7).

    Parameters: ``n_clusters`` (DECISION: 4, the region count of policy (I); the thesis does
    not give k), ``modes`` (0-based feature indices; None = from the lambda sweep), ``n_modes``,
    ``lam`` (None = ``choose_lambda``), ``relative_modes`` (find the modes on efficiencies
    relative to the case mean; False = the thesis), ``n_init``, ``random_state``.
    Fitted: ``modes_``, ``lambda_``, ``cluster_centers_`` (normalised units),
    ``cluster_heuristic_``, ``sbs_``.
    """

    def __init__(self, n_clusters: int = 4, modes: Sequence[int] | None = None, n_modes: int = 2,
                 lam: float | None = None, relative_modes: bool = False, n_init: int = 10,
                 random_state: int = 0) -> None:
        self.n_clusters = n_clusters
        self.modes = modes
        self.n_modes = n_modes
        self.lam = lam
        self.relative_modes = relative_modes
        self.n_init = n_init
        self.random_state = random_state

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        self.modes_, self.lambda_ = resolve_modes(z, y, self.modes, self.n_modes, self.lam,
                                                  self.relative_modes)
        self.sbs_ = int(np.argmax(y.mean(axis=0)))
        k = min(int(self.n_clusters), z.shape[0])
        km = KMeans(n_clusters=k, n_init=self.n_init, random_state=self.random_state)
        labels = km.fit_predict(z[:, self.modes_])
        self.cluster_centers_ = np.asarray(km.cluster_centers_, dtype=np.float64)
        self.cluster_heuristic_ = np.array([top_heuristic(y[labels == c], self.sbs_)
                                            for c in range(k)], dtype=np.int64)

    def predict_cluster(self, z: NDArray[np.float64]) -> IntArray:
        """Nearest centre (Euclidean, normalised units) of normalised cases ``z``."""
        d = ((z[:, self.modes_][:, None, :] - self.cluster_centers_[None]) ** 2).sum(axis=2)
        return np.argmin(d, axis=1).astype(np.int64)

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        return self.cluster_heuristic_[self.predict_cluster(z)]


def grid_bin(z: NDArray[np.float64], step: float) -> IntArray:
    """Grid cell index of normalised coordinates: a case is right of cut g*step iff its
    bin >= g. Rounding first keeps 0.29 in bin 29 despite binary floating point."""
    return np.floor(np.round(z / step, 9)).astype(np.int64)


def _best_cuts(bins: IntArray, y: NDArray[np.float64], n_cells: int) -> tuple[float, int, int]:
    """Exhaustive 2 x 2 cut search: maximise the summed efficiency of each quadrant's top
    heuristic (= minimise the deviation from the per-case best). Returns (total, ga, gb)."""
    k = y.shape[1]
    hist = np.zeros((n_cells, n_cells, k))
    np.add.at(hist, (bins[:, 0], bins[:, 1]), y)
    p = np.zeros((n_cells + 1, n_cells + 1, k))
    p[1:, 1:] = hist.cumsum(axis=0).cumsum(axis=1)
    g = np.arange(n_cells)  # cut candidates 0 .. n_cells - 1
    full = p[-1, -1]
    ll = p[g][:, g]
    lr = p[g, -1][:, None, :] - ll
    rl = p[-1, g][None, :, :] - ll
    rr = full - p[g, -1][:, None, :] - p[-1, g][None, :, :] + ll
    total = ll.max(axis=2) + lr.max(axis=2) + rl.max(axis=2) + rr.max(axis=2)
    flat = int(np.argmax(total))  # first maximum: smallest cuts win ties
    ga, gb = divmod(flat, n_cells)
    return float(total[ga, gb]), int(ga), int(gb)


class AxisAlignedSelector(BaseSelector):
    """Seed B §5.5.2 (I): four axis-aligned regions in two dominant modes.

    DECISION: the four regions are the quadrants of one cut per mode axis; every pair of
    cuts on the ``grid_step`` (0.01) grid of the normalised axes is checked and the pair whose
    regions' top heuristics give the least total deviation from the per-case best efficiency
    wins. With more than two candidate modes (``modes`` longer than 2) every pair is searched.
    ``relative_modes`` as in ``KMeansSelector``.
    Fitted: ``modes_`` (2), ``lambda_``, ``cuts_`` (2, normalised units),
    ``region_heuristic_`` (2, 2) indexed [right of cut 0, right of cut 1], ``deviation_``
    (mean training deviation from the per-case best), ``sbs_``.
    """

    def __init__(self, modes: Sequence[int] | None = None, lam: float | None = None,
                 relative_modes: bool = False, grid_step: float = 0.01) -> None:
        self.modes = modes
        self.lam = lam
        self.relative_modes = relative_modes
        self.grid_step = grid_step

    def _fit(self, z: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        if not 0 < self.grid_step <= 0.5:
            raise ValueError(f"grid_step must be in (0, 0.5], got {self.grid_step}")
        cand, self.lambda_ = resolve_modes(z, y, self.modes, 2, self.lam, self.relative_modes)
        if len(cand) < 2:
            raise ValueError("the axis-aligned partition needs at least two modes")
        self.sbs_ = int(np.argmax(y.mean(axis=0)))
        n_cells = int(round(1.0 / self.grid_step)) + 1
        best: tuple[float, int, int, tuple[int, int]] | None = None
        for pair in itertools.combinations(cand, 2):
            bins = np.clip(grid_bin(z[:, list(pair)], self.grid_step), 0, n_cells - 1)
            total, ga, gb = _best_cuts(bins, y, n_cells)
            if best is None or total > best[0] + 1e-12:
                best = (total, ga, gb, pair)
        assert best is not None
        total, ga, gb, pair = best
        self.modes_ = [int(pair[0]), int(pair[1])]
        self.cut_index_ = np.array([ga, gb], dtype=np.int64)
        self.cuts_ = self.cut_index_ * float(self.grid_step)
        side = self._sides(z)
        self.region_heuristic_ = np.array(
            [[top_heuristic(y[(side[:, 0] == a) & (side[:, 1] == b)], self.sbs_)
              for b in (0, 1)] for a in (0, 1)], dtype=np.int64)
        self.deviation_ = float(y.max(axis=1).mean() - total / y.shape[0])

    def _sides(self, z: NDArray[np.float64]) -> IntArray:
        bins = grid_bin(z[:, self.modes_], self.grid_step)
        return (bins >= self.cut_index_[None, :]).astype(np.int64)

    def _select(self, z: NDArray[np.float64]) -> IntArray:
        side = self._sides(z)
        return self.region_heuristic_[side[:, 0], side[:, 1]]
