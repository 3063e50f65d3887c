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
    assert done == list(range(len(p.service_time)))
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


@pytest.mark.slow
def test_bench_per_decision__json_keys_and_no_method_above_the_vbs_of_fixed_heuristics_by_sbs(
        tmp_path):
    """The bench's keys; the SBS scores 0 % and the VBS 100 % of its own gap; the rollout is
    never below the SBS it is based on."""
    from assemblyzoo.cli import main

    out = tmp_path / "pd.json"
    assert main(["bench", "per-decision", "--cases", "8", "--train-cases", "4",
                 "--dagger-iterations", "1", "--rl-steps", "256", "--json", str(out),
                 "--quiet"]) == 0
    r = json.loads(out.read_text())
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
    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3
    from assemblyzoo.training.env_policies import make_policy

    policy, _ = trained
    path = tmp_path / "p.json"
    policy.save(path)
    act = make_policy(str(path))
    env = wing_auction_v0.env()
    env.reset(seed=5)
    case = env.unwrapped.core.case
    final = None
    for _agent in env.agent_iter():
        obs, r, term, trunc, info = env.last()
        if term or trunc:
            final = r if final is None else final
            env.step(None)
        else:
            env.step(act(env.unwrapped, obs))
    alone, _ = policy.play(case.problem)
    assert final == pytest.approx(efficiency_eq_5_3(case, alone.makespan, alone.tool_changes))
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
    for r in (one, two):
        r.pop("_example")
    assert one["efficiency_per_case"] == two["efficiency_per_case"]
    assert one["learning_curve"] == two["learning_curve"]
    assert one["sbs_heuristic"] == two["sbs_heuristic"]
    assert one["training"]["rows"] == two["training"]["rows"] > 0
    assert one["optimum"]["method_efficiency_mean"] == two["optimum"]["method_efficiency_mean"]
