"""The learned per-decision SPIA policy and DAgger (policies/per_decision.py)."""

import json

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import generate_case
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.timeline import TASK
from assemblyzoo.policies.learned import predict_trees
from assemblyzoo.policies.per_decision import (
    MODEL_FEATURES,
    DecisionProcess,
    PerDecisionPolicy,
    dagger,
    decision_features,
    spia_process,
)


class _Linear:
    """A least-squares regressor (fit / predict) for the planted toy."""

    def fit(self, x, y):
        a = np.hstack([x, np.ones((len(x), 1))])
        self.coef_, *_ = np.linalg.lstsq(a, y, rcond=None)
        return self

    def predict(self, x):
        return np.hstack([x, np.ones((len(x), 1))]) @ self.coef_


def test_dagger__recovers_a_planted_linear_rule_on_a_toy():
    rng = np.random.default_rng(0)
    feats = rng.uniform(0, 1, (120, 5, 4, 2))  # (episode, step, option, feature)
    proc = DecisionProcess(
        start=lambda i: (i, 0, -1),
        done=lambda s: s[1] >= 5,
        options=lambda s: [((s[0], s[1] + 1, k), k) for k in range(4)],
        features=lambda s, nxt: feats[s[0], s[1], nxt[2]],
        value=lambda nxt: float(2 * feats[nxt[0], nxt[1] - 1, nxt[2], 0]
                                - feats[nxt[0], nxt[1] - 1, nxt[2], 1]),
    )
    # the toy's rows go through decision_features (each row beside its difference to the
    # decision's mean), so the model sees 4 columns
    policy, rows, added = dagger(proc, range(80), _Linear(), iterations=2)
    assert added == [80 * 5 * 4, 80 * 5 * 4]
    hits = 0
    for ep in range(80, 120):
        for t in range(5):
            f = feats[ep, t]
            pred = policy.predict(decision_features(f))
            hits += int(np.argmin(pred) == np.argmin(2 * f[:, 0] - f[:, 1]))
    assert hits >= 0.97 * 40 * 5


@pytest.fixture(scope="module")
def trained():
    problems = [generate_case("ch5-1", 500 + s).problem for s in range(6)]
    policy, rows, _ = dagger(spia_process(problems), range(6), PerDecisionPolicy(), 2)
    return policy, rows


def test_per_decision_policy__plays_valid_schedules_and_its_fast_predict_matches(trained):
    policy, rows = trained
    x, _ = rows.arrays()
    assert x.shape[1] == len(MODEL_FEATURES)
    assert np.allclose(policy.predict(x[:200]), predict_trees(policy.tree_arrays_, x[:200])[:, 0])
    p = generate_case("ch5-2", 9).problem
    result, choices = policy.play(p)
    assert result.complete and separation_violations(result.timelines, p.threshold) == 0
    done = sorted(int(t) for tl in result.timelines for t in tl.task[tl.kind == TASK])
    assert done == list(range(len(p.cities)))
    assert all(0 <= k < 32 for k in choices)


def test_per_decision_policy__file_round_trips_and_rejects_bad_files(trained, tmp_path):
    policy, _ = trained
    path = tmp_path / "policy.json"
    policy.save(path)
    back = PerDecisionPolicy.load(path)
    p = generate_case("ch5-1", 77).problem
    assert policy.play(p)[1] == back.play(p)[1]
    doc = json.loads(path.read_text())
    for bad, match in ((dict(doc, format="x"), "format"), (dict(doc, version=9), "version"),
                       (dict(doc, candidates=[40]), "heuristic ids"),
                       (dict(doc, trees=[]), "trees"),
                       (dict(doc, features=["a"]), "features")):
        with pytest.raises(ValueError, match=match):
            PerDecisionPolicy.from_dict(bad)


def _with_tree(doc: dict, key: str, i: int, value) -> dict:
    out = json.loads(json.dumps(doc))
    out["trees"][0][key][i] = value
    return out


def test_per_decision_policy__a_tree_that_would_crash_mid_run_is_refused_naming_it(trained):
    """Issue 26: an out-of-range child or feature gave an IndexError mid-episode; from_dict
    now checks every tree before any is walked, naming the first bad entry."""
    policy, _ = trained
    doc = policy.to_dict()
    n = len(doc["trees"][0]["left"])
    inner = next(i for i, c in enumerate(doc["trees"][0]["left"]) if c >= 0)
    leaf = doc["trees"][0]["left"].index(-1)
    for bad, match in (
            (_with_tree(doc, "left", inner, n + 5), rf"trees\[0\]\.left\[{inner}\]: a child"),
            (_with_tree(doc, "right", inner, inner), rf"trees\[0\]\.right\[{inner}\]"),
            (_with_tree(doc, "left", leaf, n - 1), r"trees\[0\]\.(left|right)\["),
            (_with_tree(doc, "feature", inner, len(MODEL_FEATURES)),
             rf"trees\[0\]\.feature\[{inner}\]: a split feature"),
            (_with_tree(doc, "feature", inner, 1.5), rf"trees\[0\]\.feature\[{inner}\]"),
            (_with_tree(doc, "value", 0, [1.0, 2.0]), r"trees\[0\]\.value"),
            (_with_tree(doc, "threshold", inner, "x"), r"trees\[0\]\.threshold"),
            (dict(doc, trees=[{"left": [-1]}]), r"trees\[0\]: an object with exactly"),
            (dict(doc, trees=["x"]), r"trees\[0\]"),
            (dict(doc, params={"n_estimators": "3"}), "params"),
            (dict(doc, training={"seed": -1}), r"training\.seed")):
        with pytest.raises(ValueError, match=match):
            PerDecisionPolicy.from_dict(bad)


def test_per_decision_policy__version_2_carries_its_origin_version_1_still_loads(trained):
    """The file says where it came from (training cases, SBS, code); a version 1 file, from
    before issue 26, loads with no origin and plays the same."""
    from assemblyzoo.policies.origin import PolicyOrigin
    from assemblyzoo.policies.single_best import SingleBest
    from assemblyzoo.provenance import provenance

    policy, _ = trained
    doc = policy.to_dict()
    assert doc["version"] == 2 and doc["training"] is None
    assert doc["assemblyzoo"] == provenance()
    eff = np.random.default_rng(0).random((4, 32))
    policy.origin = PolicyOrigin("ch5-2", "S", 3, 200, 4, SingleBest.of(eff, "ch5-2", 3, 200),
                                 package=provenance())
    try:
        back = PerDecisionPolicy.from_dict(policy.to_dict())
    finally:
        policy.origin = None
    assert back.origin.profile == "ch5-2" and back.origin.sbs.heuristic == int(
        np.argmax(eff.mean(axis=0)))
    assert "trained on ch5-2 cases 200..203 of seed 3 (rung S)" in back.origin.describe()
    old = {k: v for k, v in doc.items() if k not in ("training", "assemblyzoo")}
    old["version"] = 1
    v1 = PerDecisionPolicy.from_dict(old)
    assert v1.origin is None and v1.tree_arrays_ == policy.tree_arrays_


# -- issue 26: one SBS per training cases; every method compared on the same cases -----------

SMALL = dict(profile="ch5-2", cases=2, seed=1, train_cases=3, dagger_iterations=1,
             optimum_cases=1, optimum_limit=2.0, rl_steps=0, chunk=1)


@pytest.fixture(scope="module")
def small_bench():
    """``bench per-decision`` on 2 held-out ch5-2 cases of seed 1 (CP-SAT on the first),
    trained on cases 2..4."""
    from assemblyzoo.training.experiments.per_decision_bench import PerDecisionArgs, run_benchmark

    return run_benchmark(PerDecisionArgs(**SMALL))


def test_bench_per_decision__the_optimum_is_reported_beside_the_others_on_its_own_cases(
        small_bench):
    from assemblyzoo.training.experiments.per_decision_bench import format_table

    r, per_case = small_bench, small_bench["efficiency_per_case"]
    assert "optimum" not in r["methods"] and "optimum" not in r["closed_gap_vs_vbs"]
    o = r["optimum"]
    assert o["cases"] == 1 and o["case_indices"] == [0]
    assert set(o["methods"]) >= {"baseline", "sbs", "vbs", "rollout", "learned_il", "optimum"}
    for k, m in o["methods"].items():  # means over the optimum's case only
        assert m["efficiency_mean"] == pytest.approx(per_case[k][0])
        assert o["method_efficiency_mean"][k] == pytest.approx(per_case[k][0])
    for k, m in r["methods"].items():  # means over every held-out case
        if m is not None:
            assert m["efficiency_mean"] == pytest.approx(np.mean(per_case[k][:2]))
    spread = per_case["vbs"][0] - per_case["sbs"][0]
    if spread > 0:
        assert o["closed_gap_vs_vbs"]["optimum"] == pytest.approx(
            (per_case["optimum"][0] - per_case["sbs"][0]) / spread)
    table = format_table(r)
    assert "on all 2 held-out cases:" in table and "on the 1 optimum cases" in table
    head = table.split("on the 1 optimum cases")[0]
    assert "\noptimum " not in head  # the optimum's row only in the table of its own cases


def test_sbs__train_bench_and_the_function_give_one_id_on_the_same_cases(small_bench):
    """The same profile, seed and training cases give the same SBS record through ``train
    per-decision``, ``bench per-decision`` and ``training.single_best`` itself."""
    from assemblyzoo.training.per_decision_train import PerDecisionTrainArgs, train_per_decision
    from assemblyzoo.training.single_best import TrainingCases, single_best

    first = SMALL["cases"]  # the bench trains on the cases after its held-out ones
    own = single_best("ch5-2", TrainingCases(seed=1, first_case=first, n_cases=3))
    policy, summary = train_per_decision(PerDecisionTrainArgs(
        profile="ch5-2", cases=3, first_case=first, seed=1, iterations=1, chunk=2))
    assert summary["sbs"] == small_bench["sbs"] == own.to_dict()
    assert summary["sbs_heuristic"] == small_bench["sbs_heuristic"] == own.heuristic
    assert policy.base == own.heuristic and policy.origin.sbs == own
    assert (own.profile, own.seed, own.first_case, own.n_cases) == ("ch5-2", 1, first, 3)
    assert f"SBS = id {own.heuristic}: " in own.describe()
    assert "ch5-2 cases 2..4 of dataset seed 1" in own.describe()


@pytest.mark.parametrize("env_id", ["wing_auction_v0", "assemblyzoo/WingHeuristic-v0"])
def test_evaluate__the_bench_cases_by_dataset_seed_give_the_bench_efficiencies(
        small_bench, env_id, capsys, monkeypatch):
    """``evaluate --dataset-seed S --cases LO:HI`` plays the bench's held-out cases: the SBS
    (as fixed:K, and as ``sbs`` on the same training cases) scores what the bench says."""
    from assemblyzoo.cli import main
    from assemblyzoo.training import single_best as sb

    k, want = small_bench["sbs_heuristic"], small_bench["efficiency_per_case"]["sbs"]
    argv = ["evaluate", "--env", env_id, "--profile", "ch5-2", "--dataset-seed", "1",
            "--cases", "0:2", "--json", "-"]
    assert main([*argv, "--policy", f"fixed:{k}"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 2 and out["cases"] == {"dataset_seed": 1, "lo": 0, "hi": 2}
    assert out["efficiency_per_case"] == pytest.approx(want, abs=1e-12)
    monkeypatch.setattr(sb, "DEFAULT_CASES", sb.TrainingCases(seed=1, first_case=2, n_cases=3))
    assert main([*argv, "--policy", "sbs"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["policy_info"]["sbs"] == small_bench["sbs"]
    assert out["efficiency_per_case"] == pytest.approx(want, abs=1e-12)
    assert main(argv[:-2] + ["--policy", "sbs"]) == 0  # and says which id, and why
    printed = capsys.readouterr().out
    assert printed.startswith(f"sbs: SBS = id {k}: best mean eq. 5.3 efficiency")
    assert "ch5-2 cases 2..4 of dataset seed 1" in printed


@pytest.mark.slow
def test_bench_per_decision__json_keys_and_no_method_above_the_vbs_of_fixed_heuristics_by_sbs(
        tmp_path):
    """The bench's keys; the SBS scores 0 % and the VBS 100 % of its own gap; the rollout is
    never below the SBS it is based on."""
    from assemblyzoo.cli import main

    out, saved = tmp_path / "pd.json", tmp_path / "policy.json"
    assert main(["bench", "per-decision", "--cases", "8", "--train-cases", "4",
                 "--first-train-case", "9", "--dagger-iterations", "1", "--rl-steps", "256",
                 "--json", str(out), "--policy-out", str(saved), "--quiet"]) == 0
    r = json.loads(out.read_text())
    from assemblyzoo.policies.per_decision_files import load_per_decision_policy

    policy = load_per_decision_policy(saved)  # the policy the bench scored, with its origin
    assert policy.origin is not None and policy.origin.rung == "S"
    assert policy.origin.n_cases == 4 and policy.origin.first_case == 9
    assert r["training"]["first_case"] == 9
    for k in ("baseline", "sbs", "vbs", "rollout", "learned_il", "learned_rl"):
        assert set(r["methods"][k]) == {"efficiency_mean", "efficiency_std", "efficiency_ci95",
                                        "ms_per_case_median"}
    assert r["optimum"] is None and r["training"]["rl"]["warm_start"]
    from assemblyzoo.training.experiments.per_decision_bench import format_table

    table = format_table(r)  # every row prints, a method without a time included
    assert "learned_rl_warm_start" in table and "learned_rl " in table
    assert r["closed_gap_vs_vbs"]["sbs"] == 0 and r["closed_gap_vs_vbs"]["vbs"] == 1
    assert r["methods"]["rollout"]["efficiency_mean"] >= r["methods"]["sbs"]["efficiency_mean"]
    assert r["training"]["rows"] > 0


def test_per_decision_policy_file__drives_wing_auction_v0_as_it_plays_alone(trained, tmp_path):
    """``evaluate --policy PATH``'s policy on the PettingZoo env gives the schedule the
    policy makes on the same case by itself."""
    from assemblyzoo.training.env_policies import make_policy
    from tests.policy_files import env_and_alone

    policy, _ = trained
    act, final, alone = env_and_alone(policy, tmp_path / "p.json")
    assert act.envs == ("wing_auction_v0",) and act.is_file
    assert final == pytest.approx(alone)
    with pytest.raises(ValueError, match="does not exist"):
        make_policy(str(tmp_path / "missing.json"))


@pytest.mark.slow
def test_bench_per_decision__same_numbers_on_one_or_two_workers() -> None:
    """Labels, the learning curve and held-out cases (with CP-SAT) on a process pool give the
    numbers of this process (PPO on the pool: the main job's test runs on two workers)."""
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.experiments.per_decision_bench import PerDecisionArgs, run_benchmark

    args = PerDecisionArgs("ch5-2", cases=3, seed=1, train_cases=3, dagger_iterations=2,
                           optimum_cases=1, optimum_limit=2.0, curve=True, rl_steps=0, chunk=2)
    one, two = (run_benchmark(args, backend=LocalBackend(w)) for w in (1, 2))
    assert one["efficiency_per_case"] == two["efficiency_per_case"]
    assert one["learning_curve"] == two["learning_curve"]
    assert one["sbs_heuristic"] == two["sbs_heuristic"]
    assert one["training"]["rows"] == two["training"]["rows"] > 0
    assert one["optimum"]["method_efficiency_mean"] == two["optimum"]["method_efficiency_mean"]


def test_bench_per_decision__expert_iteration_curve_scores_apprentice_and_expert() -> None:
    """With expert iterations the curve has DAgger's points, then the expert iterations',
    each with its apprentice and its fortified expert, never below the apprentice on the
    same held-out cases."""
    from assemblyzoo.training.experiments.per_decision_bench import PerDecisionArgs, run_benchmark

    args = {**SMALL, "optimum_cases": 0, "train_cases": 2, "dagger_iterations": 2}
    r = run_benchmark(PerDecisionArgs(**args, curve=True, expert_iterations=1))
    curve = r["learning_curve"]
    assert [c["kind"] for c in curve] == ["dagger", "dagger", "expert"]
    # experts from the last DAgger policy on (the first expert iteration's labeller)
    assert ["expert_efficiency_mean" in c for c in curve] == [False, True, True]
    assert all(c["expert_efficiency_mean"] >= c["efficiency_mean"] - 1e-12 for c in curve[1:])
    assert curve[-1]["efficiency_mean"] == pytest.approx(
        r["methods"]["learned_il"]["efficiency_mean"])


@pytest.mark.slow
def test_bench_per_decision__runs_on_a_larger_rung_with_its_own_baseline_plan(tmp_path):
    """On rung M every held-out method runs, the Table 5.4 baseline on the rung's own nominal
    plan (the mock wing's plan would not fit the generated cell), and the saved policy says
    it was trained there."""
    from assemblyzoo.cli import main
    from assemblyzoo.policies.per_decision_files import load_per_decision_policy

    out, saved = tmp_path / "m.json", tmp_path / "m-policy.json"
    assert main(["bench", "per-decision", "--rung", "M", "--cases", "1", "--train-cases", "2",
                 "--dagger-iterations", "1", "--rl-steps", "0", "--json", str(out),
                 "--policy-out", str(saved), "--quiet"]) == 0
    r = json.loads(out.read_text())
    assert r["config"]["rung"] == "M" and r["cases"] == 1
    m = r["methods"]
    assert 0 < m["baseline"]["efficiency_mean"] <= m["vbs"]["efficiency_mean"]
    assert m["rollout"]["efficiency_mean"] >= m["sbs"]["efficiency_mean"] - 1e-12
    assert load_per_decision_policy(saved).origin.rung == "M"
