"""``assemblyzoo train selector`` and ``assemblyzoo bench selection`` on synthetic data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.policies.evaluation import make_selector
from assemblyzoo.policies.features import load_dataset
from assemblyzoo.policies.persistence import load_policy
from assemblyzoo.policies.synthetic import synthetic_frame


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("sel") / "spia.parquet"
    synthetic_frame(160, seed=5, profile="ch5-1").to_parquet(p)
    return p


@pytest.mark.parametrize("method", ["axis", "kmeans", "forest"])
def test_train_selector__writes_a_policy_that_chooses_as_a_direct_fit(dataset, method,
                                                                      tmp_path: Path,
                                                                      capsys) -> None:
    out = tmp_path / "policy.json"
    lam = [] if method == "forest" else ["--lambda", "3"]  # the forest has no λ (issue 26)
    rc = main(["train", "selector", "--data", str(dataset), "--method", method, "--out",
               str(out), *lam, "--seed", "1", "--json", "-"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_cases"] == 160 and summary["out"] == str(out)
    x, y, _ = load_dataset(dataset)
    params: dict = {} if method == "forest" else {"lam": 3.0}
    direct = make_selector(method, 1, **params).fit(x, y)
    np.testing.assert_array_equal(load_policy(out).select(x), direct.select(x))
    assert json.loads(out.read_text())["training"]["n_cases"] == 160


def test_train_selector__missing_column_is_reported(tmp_path: Path) -> None:
    p = tmp_path / "bad.parquet"
    synthetic_frame(20).drop(columns=["eff_31"]).to_parquet(p)
    with pytest.raises(ValueError, match="eff_31"):  # --debug: the error itself
        main(["--debug", "train", "selector", "--data", str(p), "--method", "axis", "--out",
              str(tmp_path / "p.json")])


@pytest.mark.slow
def test_bench_selection__json_keys_and_yardsticks(dataset, tmp_path: Path) -> None:
    out, plot = tmp_path / "r.json", tmp_path / "map.png"
    assert main(["bench", "selection", "--data", str(dataset), "--folds", "2", "--plot",
                 str(plot), "--json", str(out), "--quiet"]) == 0
    r = json.loads(out.read_text())
    keys = {"lambda", "r2_mean", "r2_pooled", "modes"}
    assert [set(row) for row in r["sparsity"]] == [keys] * len(r["sparsity"])
    assert r["n_train"] == 128 and r["n_test"] == 32 and r["profile"] == "ch5-1"
    names = {"sbs", "vbs", "random", "kmeans", "axis_aligned", "forest"}
    assert names <= set(r["test"]) and names <= set(r["closed_gap"])
    assert r["closed_gap"]["sbs"] == 0.0 and r["closed_gap"]["vbs"] == pytest.approx(1.0)
    assert all(r["test"]["vbs"] >= v for v in r["test"].values())
    assert r["thesis"]["test"]["vbs"] == 78.69
    assert plot.is_file() and Path(r["plots"]["forest"]).is_file()


@pytest.mark.slow
def test_bench_selection__generates_its_dataset_when_none_is_given(monkeypatch, tmp_path: Path,
                                                                   capsys) -> None:
    from assemblyzoo.training.datasets import spia_dataset

    calls = []

    def fake_generate(profile: str, cases: int, seed: int):
        calls.append((profile, cases, seed))
        return synthetic_frame(cases, seed, profile)

    monkeypatch.setattr(spia_dataset, "generate", fake_generate)
    assert main(["bench", "selection", "--profile", "ch5-2", "--cases", "100", "--seed", "3",
                 "--folds", "2", "--plot", str(tmp_path / "m.png"), "--json", "-"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert calls == [("ch5-2", 100, 3)]
    assert r["profile"] == "ch5-2" and r["cases"] == 100 and r["seed"] == 3
    assert r["thesis"]["test"]["sbs"] == 73.94


def test_evaluate__a_train_selector_policy_file_on_wing_heuristic(dataset, tmp_path: Path,
                                                                    capsys) -> None:
    """``evaluate --env assemblyzoo/WingHeuristic-v0 --policy PATH`` plays the heuristic the
    saved selector picks from each case's characteristic variables."""
    import gymnasium

    import assemblyzoo.envs  # noqa: F401
    from assemblyzoo.envs.wing.features import characteristic_variables

    out = tmp_path / "policy.json"
    assert main(["train", "selector", "--data", str(dataset), "--method", "forest", "--out",
                 str(out)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--env", "assemblyzoo/WingHeuristic-v0", "--policy", str(out),
                 "--episodes", "3", "--seed", "4", "--json", "-"]) == 0
    result = json.loads(capsys.readouterr().out)
    selector, env = load_policy(out), gymnasium.make("assemblyzoo/WingHeuristic-v0")
    direct = []
    for ep in range(3):
        env.reset(seed=4 + ep)
        case = env.unwrapped.case
        k = int(selector.select(characteristic_variables(case)[None, :])[0])
        direct.append(env.step(k)[1])
    assert result["mean_return"] == pytest.approx(float(np.mean(direct)))
    with pytest.raises(ValueError, match="WingHeuristic-v0 only"):
        from assemblyzoo.training.env_policies import make_policy

        make_policy(str(out))(object(), None)
