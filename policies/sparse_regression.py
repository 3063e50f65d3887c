"""Sparse linear models of heuristic efficiency (seed B §5.4.2 eqs. 5.4-5.6, Table 5.5).

One linear model per heuristic, ``eps_k ~ [1, C] alpha_k`` (eq. 5.6), fitted with pysindy's
sequentially thresholded least squares (``STLSQ``) with threshold ``lambda``: a bias column of
ones, not an intercept, so that the bias is part of the sparse coefficient vector exactly as in
SINDy. The dominant modes at ``lambda`` are the characteristic variables left with a non-zero
coefficient in at least one of the 32 models.

Units, DECISION (the thesis is silent; these make its lambda values 0, 3, 6, 8 meaningful):
features are min-max normalised to [0, 1] (``features.MinMaxScaling``) and efficiencies are
regressed in percent, so ``lambda`` is in percentage points of efficiency per unit of a
normalised characteristic variable. STLSQ's ridge term is off (``alpha=0``): plain least
squares, as the thesis describes.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sklearn
from numpy.typing import NDArray
from pysindy.optimizers import STLSQ

from assemblyzoo.policies.features import MinMaxScaling, check_xy

#: the lambda grid of the sweep (percent per unit normalised feature), thesis values included
DEFAULT_LAMBDAS: tuple[float, ...] = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0,
                                      12.0, 15.0)


def _library(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """[1, z]: the bias column then the normalised features, shape (n, 1 + n_features)."""
    return np.hstack([np.ones((z.shape[0], 1)), z])


def pooled_r2(y: NDArray[np.float64], pred: NDArray[np.float64]) -> float:
    """R^2 over every (case, heuristic) cell at once: 1 - SS_res / SS_tot with SS_tot about
    the grand mean, so the spread between heuristics' mean efficiencies counts as explained
    (each heuristic's model has its own bias)."""
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res <= 1e-12 else 0.0)


def _r2(y: NDArray[np.float64], pred: NDArray[np.float64]) -> NDArray[np.float64]:
    """R^2 per column; a constant target that is fitted exactly counts as 1."""
    ss_res = ((y - pred) ** 2).sum(axis=0)
    ss_tot = ((y - y.mean(axis=0)) ** 2).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = 1.0 - ss_res / ss_tot
    return np.where(ss_tot > 0, r2, np.where(ss_res <= 1e-12, 1.0, 0.0))


class SparseEfficiencyModel:
    """One STLSQ model per heuristic (seed B eq. 5.6) on normalised features.

    Parameters
    ----------
    threshold : float
        STLSQ's ``lambda`` (percent efficiency per unit normalised feature).
    max_iter : int
        STLSQ iterations.
    relative : bool
        Beyond the thesis: regress ``eps_ik - mean_k eps_ik`` instead of ``eps_ik``, so that
        the modes found are those that separate heuristics, not those that make a case hard
        for all of them (the latter dominate eq. 5.6 and are useless to eq. 5.5's argmax).

    Fitted attributes: ``scaling_`` (``MinMaxScaling``), ``coef_`` (n_heuristics,
    1 + n_features; column 0 is the bias), ``r2_`` (n_heuristics,), ``r2_pooled_`` (R^2 over
    all (case, heuristic) cells, ``pooled_r2``), ``modes_`` (sorted
    0-based feature indices with a non-zero coefficient in any model), ``n_features_in_``.
    """

    def __init__(self, threshold: float = 0.0, max_iter: int = 20,
                 relative: bool = False) -> None:
        self.threshold = threshold
        self.max_iter = max_iter
        self.relative = relative

    def fit(self, features: NDArray[np.float64],
            efficiencies: NDArray[np.float64]) -> SparseEfficiencyModel:
        x, y = check_xy(features, efficiencies)
        assert y is not None
        if self.threshold < 0:
            raise ValueError(f"threshold must be >= 0, got {self.threshold}")
        self.scaling_ = MinMaxScaling.fit(x)
        theta = _library(self.scaling_.transform(x))
        target = 100.0 * (y - y.mean(axis=1, keepdims=True) if self.relative else y)
        opt = STLSQ(threshold=float(self.threshold), alpha=0.0, max_iter=int(self.max_iter),
                    unbias=True)
        # theta and target are finite float64 arrays (check_xy): sklearn's per-call parameter
        # and finiteness checks inside STLSQ's thousands of ridge solves only cost time (they
        # were two thirds of the main job's selection stage) and change no number
        with warnings.catch_warnings(), sklearn.config_context(skip_parameter_validation=True,
                                                               assume_finite=True):
            # pysindy warns when lambda removes every term; an empty model is a valid answer
            warnings.simplefilter("ignore")
            opt.fit(theta, target)
        self.coef_ = np.asarray(opt.coef_, dtype=np.float64).reshape(y.shape[1], -1)
        self.r2_ = _r2(target, theta @ self.coef_.T)
        self.r2_pooled_ = pooled_r2(target, theta @ self.coef_.T)
        self.modes_ = [int(j) for j in np.flatnonzero(np.any(self.coef_[:, 1:] != 0, axis=0))]
        self.n_features_in_ = x.shape[1]
        return self

    def predict(self, features: NDArray[np.float64]) -> NDArray[np.float64]:
        """Predicted efficiency (fraction, not percent) of every heuristic, (n, n_heuristics)."""
        x, _ = check_xy(features, n_features=self.n_features_in_)
        return _library(self.scaling_.transform(x)) @ self.coef_.T / 100.0

    def mode_weights(self) -> NDArray[np.float64]:
        """Mean |coefficient| of every feature over the heuristics (n_features,)."""
        return np.abs(self.coef_[:, 1:]).mean(axis=0)


@dataclass(frozen=True, slots=True)
class SparsityRow:
    """One row of Table 5.5: lambda, mean R^2 over the heuristics, R^2 pooled over every
    (case, heuristic) cell, dominant modes (1-based)."""

    lam: float
    r2_mean: float
    modes: tuple[int, ...]
    r2_pooled: float | None = None

    def to_dict(self) -> dict[str, object]:
        return {"lambda": self.lam, "r2_mean": self.r2_mean, "modes": list(self.modes),
                "r2_pooled": self.r2_pooled}


def sparsity_sweep(features: NDArray[np.float64], efficiencies: NDArray[np.float64],
                   lambdas: Sequence[float] = DEFAULT_LAMBDAS,
                   relative: bool = False) -> list[SparsityRow]:
    """Table 5.5: an independent STLSQ fit at every lambda (ascending); modes are 1-based
    (c1..c7) as in the thesis."""
    rows = []
    for lam in sorted(float(v) for v in lambdas):
        model = SparseEfficiencyModel(threshold=lam, relative=relative).fit(features,
                                                                            efficiencies)
        rows.append(SparsityRow(lam, float(model.r2_.mean()),
                                tuple(j + 1 for j in model.modes_), model.r2_pooled_))
    return rows


def choose_lambda(rows: Sequence[SparsityRow], max_relative_drop: float = 0.10,
                  min_modes: int = 2) -> SparsityRow:
    """The largest lambda before fit quality "starts to markedly decrease" (§5.4.2).

    DECISION: markedly = mean R^2 below ``(1 - max_relative_drop)`` times its lambda = 0 value
    (Table 5.5's chosen lambda = 8 loses 7 % of R^2 on profile 1 and 2 % on profile 2); at least
    ``min_modes`` modes are kept, since the clustering works in a two-mode space (Fig. 5.6). If
    no row keeps ``min_modes`` modes, the smallest lambda is returned.
    """
    if not rows:
        raise ValueError("empty sparsity sweep")
    ordered = sorted(rows, key=lambda r: r.lam)
    ref = ordered[0].r2_mean
    best = ordered[0]
    for row in ordered[1:]:
        if len(row.modes) < min_modes or row.r2_mean < (1.0 - max_relative_drop) * ref:
            break
        best = row
    return best


def dominant_modes(features: NDArray[np.float64], efficiencies: NDArray[np.float64],
                   lam: float, n_modes: int | None = None, relative: bool = False) -> list[int]:
    """0-based dominant modes at ``lam``, strongest first (mean |coefficient|); at most
    ``n_modes`` when given."""
    model = SparseEfficiencyModel(threshold=lam, relative=relative).fit(features,
                                                                        efficiencies)
    weights = model.mode_weights()
    order = sorted(model.modes_, key=lambda j: (-weights[j], j))
    return order if n_modes is None else order[:n_modes]
