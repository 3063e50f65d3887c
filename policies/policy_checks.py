"""Checks of a per-decision policy file's pieces (docs/formats.md#per-decision-policy).

Shared by both learners' readers (``policies/per_decision.py``, ``policies/neural_scorer.py``):
every check raises a one-line ``ValueError`` naming the first bad key or entry
(``trees[3].left[5]``), so a damaged or hand-edited file never reaches the walker or the model.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.spia_decisions import FEATURES, MODEL_FEATURES


def check_features_and_ids(doc: dict[str, Any]) -> None:
    """The file's feature names are this version's; ``base`` and ``candidates`` heuristic
    ids in range (docs/wing-cell.md#heuristic-ids)."""
    if doc.get("features") != list(FEATURES):
        raise ValueError("features: the file's feature names differ from this version's")
    candidates = doc.get("candidates")
    ids = [doc.get("base"), *(candidates if isinstance(candidates, list) else [])]
    if not isinstance(candidates, list) or not candidates or not all(
            is_int(k) and 0 <= k < N_HEURISTICS for k in ids):
        raise ValueError(f"base/candidates: heuristic ids must be ints in "
                         f"0..{N_HEURISTICS - 1}")


def is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_tree(t: Any, where: str) -> None:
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
    arrays = {k: integers(t[k], f"{where}.{k}") for k in ("left", "right", "feature")}
    idx = np.arange(n)
    for key in ("left", "right"):
        c = arrays[key]
        first_bad(~((c == -1) | ((c > idx) & (c < n))), f"{where}.{key}",
                   f"a child must be -1 or a later node in 0..{n - 1}")
    leaf = arrays["left"] == -1
    first_bad(leaf != (arrays["right"] == -1), f"{where}.right", "a node has both children "
               "or neither")
    n_feat = len(MODEL_FEATURES)
    f = arrays["feature"]
    first_bad(~leaf & ((f < 0) | (f >= n_feat)), f"{where}.feature",
               f"a split feature must be in 0..{n_feat - 1}")
    thr = numbers(t["threshold"], f"{where}.threshold", (n,))
    first_bad(~np.isfinite(thr), f"{where}.threshold", "a finite number")
    value = numbers(t["value"], f"{where}.value", (n, 1))
    first_bad(~np.isfinite(value[:, 0]), f"{where}.value", "one finite number per node")


def integers(values: list[Any], where: str) -> NDArray[np.int64]:
    """``values`` as int64, or ``ValueError`` when any is not an integer (bools included)."""
    if not all(is_int(v) for v in values):
        bad = next(i for i, v in enumerate(values) if not is_int(v))
        raise ValueError(f"{where}[{bad}]: an integer, got {values[bad]!r}")
    return np.asarray(values, dtype=np.int64)


def numbers(values: list[Any], where: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``values`` as float64 of ``shape`` (``ValueError`` naming ``where`` otherwise)."""
    try:
        out = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        out = np.empty(0)
    if out.shape != shape or any(isinstance(v, bool) for v in values):
        what = "numbers" if len(shape) == 1 else "one-number lists [v]"
        raise ValueError(f"{where}: {shape[0]} {what}")
    return out


def first_bad(bad: NDArray[np.bool_], where: str, why: str) -> None:
    if bad.any():
        raise ValueError(f"{where}[{int(np.flatnonzero(bad)[0])}]: {why}")


def flatten_trees(trees: list[dict[str, list[Any]]]) -> tuple[NDArray, ...]:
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
