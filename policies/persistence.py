"""Selector policies as JSON files (docs/formats.md#selector-policy: no pickle,
schema-validated).

A policy file holds the method, its constructor parameters, the training cases' feature
normalisation and the fitted state, validated against ``schemas/selector_policy.schema.json``.
Every error names the field at fault (``state.cluster_heuristic[2]``); unknown keys, NaN and
infinite numbers, out-of-range ids and inconsistent shapes are rejected, and so are (issue 15)
more heuristics than the envs have (``n_heuristics`` > ``N_HEURISTICS``, so every id is one
of the envs' 0..31), a parameter of the wrong type (``params.n_clusters: "4"``) and a
scaling whose ``high`` is below its ``low``. A loaded selector chooses exactly as the one
that was saved.

Version 2 (issue 26) adds where the selector came from: ``training`` names the cases
(``policies/origin.PolicyOrigin``: profile, rung, seed, first case, count, the SBS of those
cases) and ``assemblyzoo`` the package version and commit. Version 1 files still load; their
origin is what their ``training`` says (``origin_``, None without one).
"""

from __future__ import annotations

import inspect
import json
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np

from assemblyzoo.errors import CellSchemaError
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.policies.features import MinMaxScaling, feature_columns
from assemblyzoo.policies.learned import ForestSelector
from assemblyzoo.policies.origin import PolicyOrigin
from assemblyzoo.policies.selectors import (
    AxisAlignedSelector,
    BaseSelector,
    KMeansSelector,
    RandomSelector,
    SingleBestSelector,
)
from assemblyzoo.validation import json_path, load_schema, reject_nonfinite

FORMAT = "assemblyzoo-selector-policy"
VERSION = 2
#: method name in the file -> selector class
METHODS: dict[str, type[BaseSelector]] = {
    "sbs": SingleBestSelector, "random": RandomSelector, "kmeans": KMeansSelector,
    "axis_aligned": AxisAlignedSelector, "forest": ForestSelector,
}


class PolicySchemaError(CellSchemaError):
    """A policy file failed validation; ``field`` is the JSON path at fault."""


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_jsonable(u) for u in v]
    return v


def policy_to_dict(selector: BaseSelector, training: dict[str, Any] | None = None,
                   ) -> dict[str, Any]:
    """The JSON document of a fitted selector (round-trips through ``policy_from_dict``);
    ``training`` is its origin (``PolicyOrigin.training_dict()`` and the selector's
    ``lambda``), stamped with the package version and commit (``assemblyzoo``)."""
    from assemblyzoo.provenance import provenance

    method = next((m for m, cls in METHODS.items() if type(selector) is cls), None)
    if method is None:
        raise TypeError(f"{type(selector).__name__} cannot be saved; savable: {list(METHODS)}")
    if not hasattr(selector, "n_heuristics_"):
        raise RuntimeError("fit the selector before saving it")
    s: Any = selector
    state: dict[str, Any]
    if method == "sbs":
        state = {"heuristic": int(s.heuristic_)}
    elif method == "random":
        state = {}
    elif method == "kmeans":
        state = {"modes": [int(j) for j in s.modes_],
                 "cluster_centers": [[float(v) for v in row] for row in s.cluster_centers_],
                 "cluster_heuristic": [int(k) for k in s.cluster_heuristic_]}
    elif method == "axis_aligned":
        state = {"modes": [int(j) for j in s.modes_], "grid_step": float(s.grid_step),
                 "cut_index": [int(g) for g in s.cut_index_],
                 "region_heuristic": [[int(k) for k in row] for row in s.region_heuristic_]}
    else:
        state = {"portfolio": [int(k) for k in s.portfolio_], "trees": s.tree_arrays_}
    n_feat = int(s.n_features_in_)
    names = feature_columns() if n_feat == len(feature_columns()) else [
        f"x{j}" for j in range(n_feat)]
    doc = {"format": FORMAT, "version": VERSION, "method": method, "feature_names": names,
           "n_heuristics": int(s.n_heuristics_), "scaling": s.scaling_.to_dict(),
           "params": {k: _jsonable(v) for k, v in selector.get_params().items()},
           "state": state}
    if training is not None:
        doc["training"] = training
    origin = getattr(selector, "origin_", None)
    doc["assemblyzoo"] = (origin.package if origin is not None and origin.package
                          else provenance())
    return doc


def policy_origin(doc: dict[str, Any]) -> PolicyOrigin | None:
    """Where a validated policy document came from (None: a file without ``training``)."""
    if doc.get("training") is None:
        return None
    try:
        return PolicyOrigin.from_training(doc["training"], doc.get("assemblyzoo"))
    except ValueError as exc:
        field, _, why = str(exc).partition(": ")
        raise PolicySchemaError(field, why) from None


def _check_ids(ids: list[int], n: int, field: str) -> None:
    for i, k in enumerate(ids):
        if k >= n:
            raise PolicySchemaError(f"{field}[{i}]", f"heuristic id {k} >= n_heuristics {n}")


#: annotation (as written in a selector's ``__init__``) -> (what it accepts, the test)
_PARAM_KINDS: dict[str, tuple[str, Any]] = {
    "int": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "float": ("a number", lambda v: isinstance(v, int | float) and not isinstance(v, bool)),
    "bool": ("true or false", lambda v: isinstance(v, bool)),
    "None": ("null", lambda v: v is None),
    "Sequence[int]": ("a list of integers", lambda v: isinstance(v, list) and all(
        isinstance(u, int) and not isinstance(u, bool) for u in v)),
}


def _check_params(cls: type[BaseSelector], params: dict[str, Any]) -> None:
    """Each parameter's type, as the selector's ``__init__`` annotates it (an annotation this
    table does not know is left to the constructor)."""
    signature = inspect.signature(cls.__init__)
    for name, value in params.items():
        p = signature.parameters.get(name)
        if p is None or not isinstance(p.annotation, str):
            continue  # unknown names: the constructor's TypeError names them
        parts = [part.strip() for part in p.annotation.split("|")]
        if not all(part in _PARAM_KINDS for part in parts):
            continue
        if not any(_PARAM_KINDS[part][1](value) for part in parts):
            wanted = " or ".join(_PARAM_KINDS[part][0] for part in parts)
            raise PolicySchemaError(f"params.{name}", f"must be {wanted}, got {value!r}")


def _check_scaling(scaling: dict[str, list[float]], n_feat: int) -> None:
    for key in ("low", "high"):
        if len(scaling[key]) != n_feat:
            raise PolicySchemaError(f"scaling.{key}", f"needs {n_feat} values (one per feature)")
    for j, (lo, hi) in enumerate(zip(scaling["low"], scaling["high"], strict=True)):
        if hi < lo:
            raise PolicySchemaError(f"scaling.high[{j}]",
                                    f"{hi} is below scaling.low[{j}] = {lo}")


def _check_state(method: str, st: dict[str, Any], n_feat: int, n_heur: int) -> None:
    """Consistency the schema cannot express: index ranges and matching lengths."""
    if "modes" in st:
        for i, j in enumerate(st["modes"]):
            if j >= n_feat:
                raise PolicySchemaError(f"state.modes[{i}]", f"feature index {j} >= {n_feat}")
    if method == "sbs":
        _check_ids([st["heuristic"]], n_heur, "state.heuristic")
    elif method == "kmeans":
        if len(st["cluster_centers"]) != len(st["cluster_heuristic"]):
            raise PolicySchemaError("state.cluster_heuristic", "needs one heuristic per centre")
        for i, row in enumerate(st["cluster_centers"]):
            if len(row) != len(st["modes"]):
                raise PolicySchemaError(f"state.cluster_centers[{i}]",
                                        f"needs {len(st['modes'])} coordinates (one per mode)")
        _check_ids(st["cluster_heuristic"], n_heur, "state.cluster_heuristic")
    elif method == "axis_aligned":
        for i, row in enumerate(st["region_heuristic"]):
            _check_ids(row, n_heur, f"state.region_heuristic[{i}]")
    elif method == "forest":
        _check_ids(st["portfolio"], n_heur, "state.portfolio")
        width = len(st["portfolio"])
        for t, tree in enumerate(st["trees"]):
            n = len(tree["left"])
            for key in ("right", "feature", "threshold", "value"):
                if len(tree[key]) != n:
                    raise PolicySchemaError(f"state.trees[{t}].{key}", f"needs {n} entries")
            for key in ("left", "right"):
                for i, c in enumerate(tree[key]):
                    if c >= n or (c >= 0 and c <= i):
                        raise PolicySchemaError(f"state.trees[{t}].{key}[{i}]",
                                                f"child {c} must be -1 or in {i + 1}..{n - 1}")
            for i, f in enumerate(tree["feature"]):
                if tree["left"][i] >= 0 and not 0 <= f < n_feat:
                    raise PolicySchemaError(f"state.trees[{t}].feature[{i}]",
                                            f"split feature must be in 0..{n_feat - 1}")
            for i, row in enumerate(tree["value"]):
                if len(row) != width:
                    raise PolicySchemaError(f"state.trees[{t}].value[{i}]",
                                            f"needs {width} values (one per portfolio id)")


def policy_from_dict(doc: Any) -> BaseSelector:
    """Validate ``doc`` and rebuild the fitted selector it describes."""
    reject_nonfinite(doc, PolicySchemaError)
    validator = jsonschema.Draft202012Validator(load_schema("selector_policy.schema.json"))
    errors = sorted(validator.iter_errors(doc), key=lambda e: (len(list(e.absolute_path)),
                                                               list(map(str, e.absolute_path))))
    if errors:
        e = max(errors, key=lambda e: len(list(e.absolute_path)))
        raise PolicySchemaError(json_path(e.absolute_path), e.message)
    n_feat, n_heur = len(doc["feature_names"]), int(doc["n_heuristics"])
    _check_scaling(doc["scaling"], n_feat)
    if n_heur > N_HEURISTICS:
        raise PolicySchemaError("n_heuristics", f"{n_heur} is more than the envs' "
                                                f"{N_HEURISTICS} heuristics (ids 0..31)")
    method, st = doc["method"], doc["state"]
    _check_state(method, st, n_feat, n_heur)
    cls = METHODS[method]
    _check_params(cls, doc["params"])
    try:
        sel: Any = cls(**doc["params"])
    except TypeError as exc:
        raise PolicySchemaError("params", f"not parameters of {cls.__name__}: {exc}") from exc
    sel.n_features_in_, sel.n_heuristics_ = n_feat, n_heur
    sel.scaling_ = MinMaxScaling.from_dict(doc["scaling"])
    lam = (doc.get("training") or {}).get("lambda")
    if method == "sbs":
        sel.heuristic_ = int(st["heuristic"])
    elif method == "kmeans":
        sel.modes_ = [int(j) for j in st["modes"]]
        sel.lambda_ = float("nan") if lam is None else float(lam)
        sel.cluster_centers_ = np.asarray(st["cluster_centers"], dtype=np.float64)
        sel.cluster_heuristic_ = np.asarray(st["cluster_heuristic"], dtype=np.int64)
    elif method == "axis_aligned":
        sel.grid_step = float(st["grid_step"])
        sel.modes_ = [int(j) for j in st["modes"]]
        sel.lambda_ = float("nan") if lam is None else float(lam)
        sel.cut_index_ = np.asarray(st["cut_index"], dtype=np.int64)
        sel.cuts_ = sel.cut_index_ * sel.grid_step
        sel.region_heuristic_ = np.asarray(st["region_heuristic"], dtype=np.int64)
    elif method == "forest":
        sel.portfolio_ = np.asarray(st["portfolio"], dtype=np.int64)
        sel.tree_arrays_ = st["trees"]
    sel.origin_ = policy_origin(doc)
    return sel


def save_policy(selector: BaseSelector, path: str | Path,
                training: dict[str, Any] | None = None) -> Path:
    """Write the fitted ``selector`` to ``path`` as JSON; returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(policy_to_dict(selector, training), separators=(",", ":")) + "\n")
    return p


def load_policy(path: str | Path) -> BaseSelector:
    """Read and validate a policy file (JSON only; no pickle, no YAML)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(), parse_constant=lambda c: float(c))
    except json.JSONDecodeError as exc:
        raise PolicySchemaError("(file)", f"{p} is not valid JSON: {exc}") from exc
    return policy_from_dict(doc)
