"""Size-agnostic candidate features and the numpy forward pass of the neural scorer.

The neural per-decision learner (``policies/neural_scorer.py``) is meant to carry over from the
4-robot mock wing to the size ladder's larger cells (docs/formats.md#per-decision-policy). Its
input must therefore mean the same at every cell size: ``size_agnostic`` turns a decision's
``MODEL_FEATURES`` rows (``planners/scheduling/spia_decisions.py``) into dimensionless numbers
by per-decision scales, so a candidate is judged relative to its own decision.

The scorer's weights travel as plain float32 arrays (no pickle, no ``torch.save``):
``forward`` replays the torch module's arithmetic in numpy from those arrays, and
``encode_array`` / ``decode_array`` are the file's base64 little-endian form, checked entry by
entry (``ValueError`` naming the key).
"""

from __future__ import annotations

import base64
import binascii
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.spia_decisions import FEATURES, MODEL_FEATURES

#: the version of ``size_agnostic``'s rules, written into every neural policy file
NORMALISATION = 1
#: the least time scale of a decision (h): an auction that has almost no work left
HOUR_FLOOR = 1e-3
#: the fixed length scale of ``task_nearest_other_ft`` (ft)
FEET_SCALE = 10.0
#: counts of robots or layers, divided by the decision's largest value (at least 1)
COUNT_FEATURES: tuple[str, ...] = (
    "task_overlap", "layer_overlap_after", "actor_layers_after", "same_layer_robots_after")

_N = len(FEATURES)
_HOURS = np.flatnonzero([f.endswith("_h") for f in FEATURES])
_COUNTS = np.array([FEATURES.index(f) for f in COUNT_FEATURES])
_FEET = FEATURES.index("task_nearest_other_ft")
_LOAD = FEATURES.index("mean_load_after_h")


def size_agnostic(feats: NDArray[np.float64], group: NDArray[Any] | None = None
                  ) -> NDArray[np.float64]:
    """(k, len(MODEL_FEATURES)) decision rows -> the same columns, dimensionless.

    Rows of one decision share a ``group`` value (None: all rows are one decision). Each raw
    column and its ``_vs_mean`` copy are divided by the same per-decision scale, so the copy
    stays the normalised row minus the decision's normalised mean:

    - hours (every name ending in ``_h``): by the decision's mean of ``mean_load_after_h``
      (the average robot's final load once the outcome is taken, floor ``HOUR_FLOOR``). A time
      then reads as a share of a robot's load, whatever the cell's size or the case's length;
      scaling every time by one constant leaves the output unchanged. ``remaining_work_h``
      becomes "robots' worth of work left": it grows with the cell, but it is equal across a
      decision's candidates (its ``_vs_mean`` is 0) and ``remaining_tasks_share`` says the
      same as a share;
    - counts of robots or layers (``COUNT_FEATURES``: how many robots reach the task, the
      layer's mean reach, the actor's non-empty layers, the other robots on its layer): by the
      decision's largest value of that column (floor 1), a share in [0, 1] of the decision's
      most crowded candidate; a larger cell's larger crowds read the same;
    - ``task_nearest_other_ft``: by ``FEET_SCALE`` (10 ft, about a robot's reach); lengths do
      not grow with the number of robots, so a fixed scale keeps their meaning;
    - flags (``bought``, ``waited``, ``jumped``, ``initialising``, ``task_exclusive``,
      ``task_on_own_tool``), shares (``remaining_tasks_share``) and the 0/1 increment
      ``tool_change_added``: unchanged, already dimensionless.

    Vectorised over all rows and groups at once (``fit`` normalises every decision in one
    call)."""
    x = np.atleast_2d(np.asarray(feats, dtype=np.float64))
    if x.ndim != 2 or x.shape[1] != len(MODEL_FEATURES):
        raise ValueError(f"expected (k, {len(MODEL_FEATURES)}) features, got {x.shape}")
    if group is None:  # one decision: the scales of its rows directly (predict's path)
        scale = np.ones(_N)
        scale[_HOURS] = max(float(x[:, _LOAD].mean()), HOUR_FLOOR) if len(x) else 1.0
        scale[_COUNTS] = np.maximum(x[:, _COUNTS].max(axis=0), 1.0) if len(x) else 1.0
        scale[_FEET] = FEET_SCALE
        return x / np.concatenate([scale, scale])
    _, inv = np.unique(np.asarray(group), return_inverse=True)
    inv, n = inv.reshape(-1), int(inv.max()) + 1 if len(x) else 0
    size = np.bincount(inv, minlength=n)
    load = np.bincount(inv, weights=x[:, _LOAD], minlength=n) / np.maximum(size, 1)
    crowd = np.zeros((n, len(_COUNTS)))
    np.maximum.at(crowd, inv, x[:, _COUNTS])
    scale = np.ones((len(x), _N))
    scale[:, _HOURS] = np.maximum(load, HOUR_FLOOR)[inv, None]
    scale[:, _COUNTS] = np.maximum(crowd, 1.0)[inv]
    scale[:, _FEET] = FEET_SCALE
    return x / np.hstack([scale, scale])


# -- weights -----------------------------------------------------------------------------------
def weight_shapes(n_inputs: int, hidden: int) -> dict[str, tuple[int, ...]]:
    """Every array of the scorer by its ``state_dict`` name (``neural_scorer.CandidateScorer``)
    and its shape: the input standardisation, the encoder's two layers, the attention block's
    packed q/k/v and output projections, the LayerNorm and the head."""
    return {
        "shift": (n_inputs,), "scale": (n_inputs,),
        "encoder.0.weight": (hidden, n_inputs), "encoder.0.bias": (hidden,),
        "encoder.2.weight": (hidden, hidden), "encoder.2.bias": (hidden,),
        "attention.in_proj_weight": (3 * hidden, hidden), "attention.in_proj_bias": (3 * hidden,),
        "attention.out_proj.weight": (hidden, hidden), "attention.out_proj.bias": (hidden,),
        "norm.weight": (hidden,), "norm.bias": (hidden,),
        "head.weight": (1, hidden), "head.bias": (1,),
    }


def encode_array(a: NDArray[Any]) -> dict[str, Any]:
    """One array as the file writes it: shape, dtype and base64 of little-endian float32."""
    a32 = np.ascontiguousarray(a, dtype="<f4")
    return {"shape": list(a32.shape), "dtype": "float32",
            "data": base64.b64encode(a32.tobytes()).decode("ascii")}


def decode_array(entry: Any, shape: tuple[int, ...], where: str) -> NDArray[np.float32]:
    """``encode_array``'s object back as float32 of ``shape``; ``ValueError`` naming ``where``
    for another shape or dtype, bad base64, a wrong byte count or a non-finite value."""
    if not isinstance(entry, dict) or set(entry) != {"shape", "dtype", "data"}:
        raise ValueError(f"{where}: an object with exactly shape, dtype, data")
    if entry["shape"] != list(shape):
        raise ValueError(f"{where}.shape: expected {list(shape)} for this architecture, got "
                         f"{entry['shape']!r}")
    if entry["dtype"] != "float32":
        raise ValueError(f"{where}.dtype: must be 'float32', got {entry['dtype']!r}")
    try:
        raw = base64.b64decode(entry["data"], validate=True)
    except (binascii.Error, TypeError, ValueError):
        raise ValueError(f"{where}.data: not base64") from None
    if len(raw) != 4 * math.prod(shape):
        raise ValueError(f"{where}.data: {len(raw)} bytes, expected {4 * math.prod(shape)}")
    out = np.frombuffer(raw, dtype="<f4").astype(np.float32).reshape(shape)
    if not np.isfinite(out).all():
        raise ValueError(f"{where}.data[{int(np.flatnonzero(~np.isfinite(out))[0])}]: "
                         f"a finite number")
    return out


# -- numpy forward -----------------------------------------------------------------------------
def numpy_weights(weights: dict[str, NDArray[Any]]) -> dict[str, NDArray[np.float64]]:
    """``weight_shapes``' arrays in the form ``forward`` reads: float64, matrices transposed,
    the input standardisation folded into the first layer (``w0 (z - s) / c = (w0 / c) z -
    w0 (s / c)``)."""
    w = {k: np.asarray(v, dtype=np.float64) for k, v in weights.items()}
    w0 = w["encoder.0.weight"] / w["scale"]
    return {"w0": np.ascontiguousarray(w0.T),
            "b0": w["encoder.0.bias"] - w0 @ w["shift"],
            "w1": np.ascontiguousarray(w["encoder.2.weight"].T), "b1": w["encoder.2.bias"],
            "wqkv": np.ascontiguousarray(w["attention.in_proj_weight"].T),
            "bqkv": w["attention.in_proj_bias"],
            "wo": np.ascontiguousarray(w["attention.out_proj.weight"].T),
            "bo": w["attention.out_proj.bias"], "g": w["norm.weight"], "beta": w["norm.bias"],
            "wh": w["head.weight"][0], "bh": w["head.bias"]}


def forward(w: dict[str, NDArray[np.float64]], z: NDArray[np.float64], heads: int
            ) -> NDArray[np.float64]:
    """(k,) scores of one decision's ``size_agnostic`` rows ``z`` (k, m): the torch module's
    forward (``neural_scorer.CandidateScorer``) over ``numpy_weights``, in float64."""
    h = np.maximum(z @ w["w0"] + w["b0"], 0.0)
    h = np.maximum(h @ w["w1"] + w["b1"], 0.0)
    k, hidden = h.shape
    d = hidden // heads
    qkv = (h @ w["wqkv"] + w["bqkv"]).reshape(k, 3, heads, d).transpose(1, 2, 0, 3)
    att = qkv[0] @ qkv[1].transpose(0, 2, 1) * (1.0 / math.sqrt(d))  # (heads, k, k)
    att = np.exp(att - att.max(axis=2, keepdims=True))
    att /= att.sum(axis=2, keepdims=True)
    h = h + (att @ qkv[2]).transpose(1, 0, 2).reshape(k, hidden) @ w["wo"] + w["bo"]
    h -= h.mean(axis=1, keepdims=True)
    h *= 1.0 / np.sqrt((h * h).mean(axis=1, keepdims=True) + 1e-5)
    return (h * w["g"] + w["beta"]) @ w["wh"] + w["bh"][0]
