"""Characteristic variables and the SPIA selection dataset (seed B §5.4.2, Table 5.3).

One row per leftover case: the seven characteristic variables ``c1..c7`` of Table 5.3 and the
eq. 5.3 efficiency of every SPIA heuristic id ``k`` (docs/wing-cell.md#heuristic-ids: id ``k`` is
the thesis's ``M_{k+1}``). The SPIA dataset command writes this contract as Parquet;
``load_dataset`` reads and validates it.

Normalisation (§5.5.2, "we first normalize the characteristic variables"): DECISION, min-max
scaling to [0, 1] with the training cases' range, so that the axis-aligned partition grid of
0.01 spans the training data exactly; a constant column maps to 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.columns import FEATURES  # Table 5.3, c1..c7
from assemblyzoo.errors import ScenarioError
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS  # Table 5.2


def feature_columns() -> list[str]:
    """The seven Table 5.3 column names, c1 first."""
    return list(FEATURES)


def efficiency_columns(n_heuristics: int = N_HEURISTICS) -> list[str]:
    """``eff_00`` .. ``eff_31``: eq. 5.3 efficiency of heuristic id k, in (0, 1]."""
    return [f"eff_{k:02d}" for k in range(n_heuristics)]


def required_columns() -> list[str]:
    """Every column ``load_dataset`` insists on."""
    return (["case", "seed", "profile"] + feature_columns() + ["baseline_efficiency"]
            + efficiency_columns()
            + [f"tool_changes_{k:02d}" for k in range(N_HEURISTICS)]
            + [f"makespan_{k:02d}" for k in range(N_HEURISTICS)])


class DatasetError(ScenarioError):
    """A selection dataset is malformed; ``column`` names the column at fault."""

    def __init__(self, column: str, message: str) -> None:
        self.column = column
        super().__init__(f"{column}: {message}")


def validate_frame(frame: Any, source: str = "dataset") -> tuple[NDArray[np.float64],
                                                                 NDArray[np.float64]]:
    """Check ``frame`` against the dataset contract; return (features (n, 7), eff (n, 32))."""
    missing = [c for c in required_columns() if c not in frame.columns]
    if missing:
        raise DatasetError(missing[0], f"missing from {source} ({len(missing)} required "
                                       f"columns missing in all: {', '.join(missing[:5])}"
                                       f"{' ...' if len(missing) > 5 else ''})")
    if len(frame) == 0:
        raise DatasetError("case", f"{source} has no rows")
    out = []
    for cols in (feature_columns(), efficiency_columns()):
        block = np.empty((len(frame), len(cols)), dtype=np.float64)
        for j, c in enumerate(cols):
            try:
                block[:, j] = np.asarray(frame[c], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise DatasetError(c, f"must be numeric: {exc}") from exc
            if not np.all(np.isfinite(block[:, j])):
                raise DatasetError(c, "contains NaN or infinite values")
        out.append(block)
    features, eff = out
    bad = np.flatnonzero((eff <= 0.0) | (eff > 1.0 + 1e-9))
    if bad.size:
        r, c = np.unravel_index(bad[0], eff.shape)
        raise DatasetError(efficiency_columns()[c],
                           f"efficiency must lie in (0, 1], got {eff[r, c]} in row {r}")
    return features, eff


def load_dataset(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64], Any]:
    """Read a selection dataset (Parquet or CSV) -> (features (n, 7), efficiencies (n, 32),
    the pandas frame). Raises ``DatasetError`` naming the first missing or bad column."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no dataset at {p}; make one with "
                                f"`assemblyzoo dataset spia --out {p}`")
    frame = pd.read_csv(p) if p.suffix.lower() == ".csv" else pd.read_parquet(p)
    features, eff = validate_frame(frame, str(p))
    return features, eff, frame


@dataclass(frozen=True, slots=True)
class MinMaxScaling:
    """Per-feature affine map to [0, 1] on the training range (§5.5.2 normalisation)."""

    low: NDArray[np.float64]  # (n_features,)
    high: NDArray[np.float64]  # (n_features,)

    @classmethod
    def fit(cls, features: NDArray[np.float64]) -> MinMaxScaling:
        x = np.asarray(features, dtype=np.float64)
        return cls(low=x.min(axis=0), high=x.max(axis=0))

    def transform(self, features: NDArray[np.float64]) -> NDArray[np.float64]:
        x = np.asarray(features, dtype=np.float64)
        span = self.high - self.low
        safe = np.where(span > 0, span, 1.0)
        return np.where(span > 0, (x - self.low) / safe, 0.0)

    def to_dict(self) -> dict[str, list[float]]:
        return {"low": [float(v) for v in self.low], "high": [float(v) for v in self.high]}

    @classmethod
    def from_dict(cls, doc: dict[str, list[float]]) -> MinMaxScaling:
        return cls(low=np.asarray(doc["low"], dtype=np.float64),
                   high=np.asarray(doc["high"], dtype=np.float64))


def check_xy(features: Any, efficiencies: Any | None = None,
             n_features: int | None = None) -> tuple[NDArray[np.float64],
                                                     NDArray[np.float64] | None]:
    """Validate selector inputs: 2-D, finite, same number of rows."""
    x = np.asarray(features, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"features must be a non-empty (n_cases, n_features) array, "
                         f"got shape {x.shape}")
    if n_features is not None and x.shape[1] != n_features:
        raise ValueError(f"features have {x.shape[1]} columns, the selector was fitted "
                         f"on {n_features}")
    if not np.all(np.isfinite(x)):
        raise ValueError("features contain NaN or infinite values")
    if efficiencies is None:
        return x, None
    y = np.asarray(efficiencies, dtype=np.float64)
    if y.ndim != 2 or y.shape[0] != x.shape[0] or y.shape[1] < 1:
        raise ValueError(f"efficiencies must be (n_cases, n_heuristics) with "
                         f"n_cases = {x.shape[0]}, got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError("efficiencies contain NaN or infinite values")
    return x, y
