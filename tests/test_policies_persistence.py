"""Selector policies as JSON: round trip, and malformed files rejected naming the field."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from assemblyzoo.policies.evaluation import make_selector
from assemblyzoo.policies.features import (
    DatasetError,
    efficiency_columns,
    feature_columns,
    load_dataset,
)
from assemblyzoo.policies.persistence import (
    PolicySchemaError,
    load_policy,
    policy_from_dict,
    policy_to_dict,
    save_policy,
)
from assemblyzoo.policies.synthetic import synthetic_frame, synthetic_selection_data

METHODS = {"sbs": {}, "random": {}, "kmeans": {"lam": 3.0}, "axis": {"lam": 3.0},
           "forest": {"n_estimators": 8, "min_samples_leaf": 5}}


@pytest.fixture(scope="module")
def data() -> tuple[np.ndarray, np.ndarray]:
    return synthetic_selection_data(300, np.random.default_rng(11))


@pytest.fixture(scope="module")
def docs(data) -> dict[str, dict]:
    x, y = data
    return {m: policy_to_dict(make_selector(m, 2, **p).fit(x[:240], y[:240]),
                              {**_origin(y[:240]).training_dict(), "lambda": 3.0})
            for m, p in METHODS.items()}


def _origin(y: np.ndarray):
    from assemblyzoo.policies.origin import PolicyOrigin
    from assemblyzoo.policies.single_best import SingleBest

    return PolicyOrigin("ch5-2", "S", 4, 100, len(y), SingleBest.of(y, "ch5-2", 4, 100))


@pytest.mark.parametrize("method", list(METHODS))
def test_policy__json_round_trip_chooses_the_same(method, data, tmp_path: Path) -> None:
    x, y = data
    sel = make_selector(method, 2, **METHODS[method]).fit(x[:240], y[:240])
    path = save_policy(sel, tmp_path / "p.json", {"n_cases": 240})
    text = path.read_text()
    assert text.lstrip().startswith("{") and json.loads(text)["format"]
    loaded = load_policy(path)
    assert type(loaded) is type(sel)
    shifted = x[240:] * 1.3  # also outside the training range
    np.testing.assert_array_equal(loaded.select(x[240:]), sel.select(x[240:]))
    np.testing.assert_array_equal(loaded.select(shifted), sel.select(shifted))
    assert policy_to_dict(loaded, {"n_cases": 240}) == json.loads(text)


def _set(doc: dict, path: list, value) -> dict:
    out = copy.deepcopy(doc)
    node = out
    for p in path[:-1]:
        node = node[p]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


BAD = [
    ("kmeans", ["method"], KeyError, "(root)"),
    ("kmeans", ["method"], "svm", "method"),
    ("kmeans", ["surprise"], 1, "(root)"),
    ("kmeans", ["version"], 3, "version"),
    ("kmeans", ["n_heuristics"], "32", "n_heuristics"),
    ("kmeans", ["state", "cluster_heuristic", 1], 40, "state.cluster_heuristic[1]"),
    ("kmeans", ["state", "cluster_heuristic", 0], -1, "state.cluster_heuristic[0]"),
    ("kmeans", ["state", "cluster_centers", 2], [0.5], "state.cluster_centers[2]"),
    ("kmeans", ["state", "cluster_centers", 0, 0], float("nan"), "state.cluster_centers[0][0]"),
    ("kmeans", ["state", "modes", 0], 7, "state.modes[0]"),
    ("kmeans", ["state", "extra"], [], "state"),
    ("kmeans", ["scaling", "low"], [0.0], "scaling.low"),
    ("kmeans", ["params", "n_neighbours"], 3, "params"),
    ("axis", ["state", "region_heuristic", 1, 0], 99, "state.region_heuristic[1][0]"),
    ("axis", ["state", "cut_index"], [3], "state.cut_index"),
    ("axis", ["state", "grid_step"], 0, "state.grid_step"),
    ("sbs", ["state", "heuristic"], 1.5, "state.heuristic"),
    ("forest", ["state", "portfolio", 0], 32, "state.portfolio[0]"),
    ("forest", ["state", "trees", 0, "left", 0], 0, "state.trees[0].left[0]"),
    ("forest", ["state", "trees", 1, "value", 0], [0.1], "state.trees[1].value[0]"),
    ("forest", ["state", "trees", 0, "feature", 0], 9, "state.trees[0].feature[0]"),
    ("forest", ["state", "trees", 0, "threshold"], [0.5], "state.trees[0].threshold"),
    # issue 15: string parameters, high below low, more heuristics than the envs have
    ("kmeans", ["params", "n_clusters"], "4", "params.n_clusters"),
    ("kmeans", ["params", "lam"], "3.0", "params.lam"),
    ("kmeans", ["params", "modes"], "01", "params.modes"),
    ("kmeans", ["params", "relative_modes"], 1, "params.relative_modes"),
    ("forest", ["params", "max_features"], "1.0", "params.max_features"),
    ("forest", ["params", "n_estimators"], True, "params.n_estimators"),
    ("random", ["params", "random_state"], 2.5, "params.random_state"),
    ("axis", ["params", "grid_step"], None, "params.grid_step"),
    ("kmeans", ["scaling", "high", 2], -1e9, "scaling.high[2]"),
    ("sbs", ["n_heuristics"], 64, "n_heuristics"),
    # issue 26: the origin (training cases, SBS, package)
    ("kmeans", ["training", "seed"], -1, "training.seed"),
    ("kmeans", ["training", "rung"], 5, "training.rung"),
    ("kmeans", ["training", "sbs", "heuristic"], 40, "training.sbs.heuristic"),
    ("kmeans", ["training", "sbs", "mean_efficiencies"], [], "training.sbs.mean_efficiencies"),
    ("kmeans", ["training", "sbs", "n_cases"], KeyError, "training.sbs"),
    ("kmeans", ["assemblyzoo", "commit"], 7, "assemblyzoo.commit"),
]


@pytest.mark.parametrize(("method", "path", "value", "field"), BAD)
def test_policy__malformed_file_is_rejected_naming_the_field(docs, method, path, value,
                                                             field) -> None:
    doc = _set(docs[method], path, value)
    with pytest.raises(PolicySchemaError) as err:
        policy_from_dict(doc)
    assert err.value.field == field
    assert str(err.value).startswith(field)


def test_policy__version_2_names_its_origin_and_a_version_1_file_still_loads(docs, data):
    """Issue 26: the file says which cases it was fitted on, their SBS and the code; a
    version 1 file (no ``assemblyzoo``, older ``training``) loads with what it says."""
    from assemblyzoo.provenance import provenance

    x, y = data
    doc = docs["sbs"]
    assert doc["version"] == 2 and doc["assemblyzoo"] == provenance()
    sel = policy_from_dict(doc)
    origin = sel.origin_
    assert origin.profile == "ch5-2" and origin.rung == "S" and origin.seed == 4
    assert (origin.first_case, origin.n_cases) == (100, 240)
    assert origin.sbs.heuristic == sel.heuristic_ == int(np.argmax(y[:240].mean(axis=0)))
    assert origin.mismatch("ch5-1") and origin.mismatch("ch5-2") is None
    old = {k: v for k, v in doc.items() if k != "assemblyzoo"}
    old.update(version=1, training={"n_cases": 240, "profile": "ch5-1", "lambda": None})
    back = policy_from_dict(old)
    assert back.heuristic_ == sel.heuristic_ and back.origin_.profile == "ch5-1"
    assert back.origin_.sbs is None and back.origin_.rung is None
    del old["training"]
    assert policy_from_dict(old).origin_ is None


def test_policy__heuristic_ids_the_envs_do_not_have_are_rejected(docs) -> None:
    """Issue 15: with n_heuristics raised to 64, ids 32..63 passed the id check."""
    doc = _set(_set(docs["kmeans"], ["n_heuristics"], 64),
               ["state", "cluster_heuristic", 1], 40)
    with pytest.raises(PolicySchemaError, match="32 heuristics") as err:
        policy_from_dict(doc)
    assert err.value.field == "n_heuristics"
    ok = _set(docs["kmeans"], ["n_heuristics"], 8)  # a smaller portfolio stays loadable
    ok = _set(ok, ["state", "cluster_heuristic"], [0, 7, 3, 1])
    assert list(policy_from_dict(ok).cluster_heuristic_) == [0, 7, 3, 1]


def test_policy__not_json_is_rejected(tmp_path: Path) -> None:
    p = tmp_path / "p.json"
    p.write_text("method: kmeans\n")
    with pytest.raises(PolicySchemaError, match="not valid JSON"):
        load_policy(p)


def test_policy__unfitted_selector_cannot_be_saved(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="fit"):
        save_policy(make_selector("kmeans"), tmp_path / "p.json")


def test_load_dataset__reads_the_contract_and_names_a_missing_column(tmp_path: Path) -> None:
    frame = synthetic_frame(30, seed=1)
    p = tmp_path / "d.parquet"
    frame.to_parquet(p)
    x, y, back = load_dataset(p)
    assert x.shape == (30, 7) and y.shape == (30, 32) and len(back) == 30
    np.testing.assert_array_equal(x[:, 6], frame[feature_columns()[6]].to_numpy())
    np.testing.assert_array_equal(y[:, 31], frame[efficiency_columns()[31]].to_numpy())
    frame.drop(columns=["c5_mean_failure_overlap"]).to_parquet(p)
    with pytest.raises(DatasetError, match="c5_mean_failure_overlap") as err:
        load_dataset(p)
    assert err.value.column == "c5_mean_failure_overlap"
    bad = frame.copy()
    bad.loc[3, "eff_07"] = 1.5
    bad.to_parquet(p)
    with pytest.raises(DatasetError, match="eff_07"):
        load_dataset(p)
    bad = frame.copy()
    bad.loc[0, "c1_total_failure_duration"] = np.nan
    bad.to_parquet(p)
    with pytest.raises(DatasetError, match="c1_total_failure_duration"):
        load_dataset(p)
    with pytest.raises(FileNotFoundError, match="dataset spia"):
        load_dataset(tmp_path / "none.parquet")
