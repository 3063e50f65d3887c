import json

import gymnasium
import numpy as np
import pytest

import assemblyzoo.envs  # noqa: F401
from assemblyzoo.cli import main
from assemblyzoo.training.env_policies import make_policy
from assemblyzoo.training.evaluate import evaluate
from assemblyzoo.training.rl import RLArgs, train


@pytest.mark.slow
def test_maskable_ppo_smoke__trains_saves_reloads_and_predicts_the_same(tmp_path, monkeypatch):
    from sb3_contrib import MaskablePPO

    from assemblyzoo.training import single_best as sb

    # the SBS of 3 training cases, not the default 200 (20 s): what it is, is not tested here
    monkeypatch.setattr(sb, "DEFAULT_CASES", sb.TrainingCases(seed=0, first_case=200,
                                                              n_cases=3))
    result = train(RLArgs(steps=128, n_steps=64, out=str(tmp_path), eval_episodes=3))
    assert (tmp_path / "model.zip").exists()
    saved = json.loads((tmp_path / "evaluation.json").read_text())
    assert saved["episodes"] == 3 and saved["vbs_mean"] >= saved["model_mean"] - 1e-12
    assert saved["vbs_mean"] >= saved["sbs_mean"] - 1e-12 and result["model_mean"] > 0
    model = MaskablePPO.load(tmp_path / "model.zip", device="cpu")
    env = gymnasium.make("assemblyzoo/WingHeuristic-v0")
    obs, _ = env.reset(seed=10**6)
    a1, _ = model.predict(obs, deterministic=True, action_masks=np.ones(32, bool))
    a2, _ = model.predict(obs, deterministic=True, action_masks=np.ones(32, bool))
    assert int(a1) == int(a2) and 0 <= int(a1) < 32


def test_train__rejects_an_unknown_algorithm(tmp_path):
    with pytest.raises(ValueError, match="algo"):
        train(RLArgs(algo="a2c", out=str(tmp_path)))


@pytest.mark.parametrize("env_id", ["assemblyzoo/WingHeuristic-v0", "wing_auction_v0"])
def test_evaluate__fixed_policy_reports_return_efficiency_and_speed(env_id):
    r = evaluate(env_id, make_policy("fixed:27"), 2, 0)
    assert r["episodes"] == 2 and r["steps"] >= 2 and r["steps_per_second"] > 0
    assert 0 < r["mean_efficiency"] <= 1 and r["mean_return"] == pytest.approx(
        r["mean_efficiency"])


def test_evaluate_cli__json(capsys):
    assert main(["evaluate", "--env", "wing_auction_v0", "--policy", "random", "--episodes",
                 "2", "--json", "-"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["policy"] == "random" and out["episodes"] == 2


def test_policies__unknown_names_and_bad_ids_are_errors():
    with pytest.raises(ValueError):
        make_policy("greedy")
    with pytest.raises(ValueError):
        make_policy("fixed:40")


def test_train_rl_cli__writes_model_and_evaluation(tmp_path):
    assert main(["train", "rl", "--env", "assemblyzoo/WingHeuristic-v0", "--algo", "ppo",
                 "--steps", "32", "--eval-episodes", "2", "--out", str(tmp_path),
                 "--json", str(tmp_path / "r.json")]) == 0
    assert (tmp_path / "model.zip").exists()
    assert json.loads((tmp_path / "r.json").read_text())["episodes"] == 2


# --- issue 15, item 4: a policy is checked against the env it drives, before any episode ---

from assemblyzoo.errors import UsageError  # noqa: E402
from assemblyzoo.training.experiments.envs_bench import (  # noqa: E402
    EnvsBenchArgs,
    run_benchmark,
)

REFUSED = [  # (env, policy, words the one-line message must hold)
    ("wing_auction_v0", "alg1", "baseline_action"),  # the README example's crash
    ("chair_assembly_v0", "alg1", "baseline_action"),
    ("chair_assembly_v0", "sbs", "heuristic id"),
    ("assemblyzoo/ChairAnytime-v0", "fixed:27", "not a heuristic id or an alternative"),
    ("assemblyzoo/ChairAnytime-v0", "sbs", "heuristic id"),
    ("wing_mobility_v0", "sbs", "heuristic id"),
    ("wing_mobility_v0", "fixed:3", "not a heuristic id or an alternative"),
    ("chair_assembly_v0", "fixed:2", "alternative 1 is missing"),
    ("assemblyzoo/WingHeuristic-v0", "alg1", "baseline_action"),
]


@pytest.mark.parametrize(("env_id", "policy", "why"), REFUSED)
def test_evaluate__a_policy_that_means_nothing_on_the_env_is_a_usage_error(env_id, policy,
                                                                           why):
    with pytest.raises(UsageError) as err:
        evaluate(env_id, make_policy(policy), 1, 0)
    msg = str(err.value)
    assert "\n" not in msg and policy in msg and env_id in msg and why in msg
    assert "valid there:" in msg and "random" in msg


@pytest.mark.parametrize(("env_id", "policy"), [
    ("chair_assembly_v0", "fixed:0"), ("chair_assembly_v0", "fixed:1"),
    ("assemblyzoo/ChairAnytime-v0", "alg1"), ("wing_mobility_v0", "random"),
    ("assemblyzoo/ChairAnytime-v0", "random")])
def test_evaluate__the_policies_the_table_allows_run(env_id, policy):
    r = evaluate(env_id, make_policy(policy), 1, 0)
    assert r["episodes"] == 1 and r["steps"] >= 1


def test_evaluate_cli__alg1_on_wing_auction_is_an_error_line_not_a_traceback(capsys):
    assert main(["evaluate", "--env", "wing_auction_v0", "--policy", "alg1",
                 "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: policy 'alg1' cannot drive wing_auction_v0")
    assert "Traceback" not in err and "hint:" in err


def test_evaluate__unknown_env_and_bad_episodes_are_usage_errors():
    with pytest.raises(UsageError, match="WingHeuristic-v0"):
        evaluate("no_such_env_v0", make_policy("random"), 1, 0)
    with pytest.raises(UsageError, match="episodes"):
        evaluate("wing_auction_v0", make_policy("random"), 0, 0)
    with pytest.raises(UsageError, match="0..31"):
        make_policy("fixed:abc")


def _selector_file(tmp_path):
    from assemblyzoo.policies.evaluation import make_selector
    from assemblyzoo.policies.persistence import save_policy
    from assemblyzoo.policies.synthetic import synthetic_selection_data

    x, y = synthetic_selection_data(60, np.random.default_rng(0))
    return save_policy(make_selector("sbs").fit(x, y), tmp_path / "selector.json")


def _per_decision_file(tmp_path):
    from assemblyzoo.policies.per_decision import MODEL_FEATURES, PerDecisionPolicy

    rng = np.random.default_rng(0)
    policy = PerDecisionPolicy(n_estimators=2).fit(rng.random((20, len(MODEL_FEATURES))),
                                                   rng.random(20))
    path = tmp_path / "pd.json"
    policy.save(path)
    return path


@pytest.mark.parametrize("env_id", ["wing_auction_v0", "assemblyzoo/ChairAnytime-v0"])
def test_evaluate__a_selector_file_drives_wing_heuristic_only(tmp_path, env_id):
    path = str(_selector_file(tmp_path))
    assert evaluate("assemblyzoo/WingHeuristic-v0", make_policy(path), 1, 0)["steps"] == 1
    with pytest.raises(UsageError, match="selector file .* cannot drive .*one heuristic"):
        evaluate(env_id, make_policy(path), 1, 0)


def test_evaluate__a_per_decision_file_drives_wing_auction_only(tmp_path):
    path = str(_per_decision_file(tmp_path))
    with pytest.raises(UsageError, match="per-decision file .* cannot drive "
                                         "assemblyzoo/WingHeuristic-v0"):
        evaluate("assemblyzoo/WingHeuristic-v0", make_policy(path), 1, 0)


def test_evaluate__an_sb3_model_drives_only_the_env_it_was_trained_on(tmp_path):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gymnasium.make("assemblyzoo/WingHeuristic-v0"), n_steps=8,
                batch_size=8, device="cpu")
    path = tmp_path / "a" / "model.zip"
    model.save(path)
    assert evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(path)), 1, 0)["steps"] == 1
    with pytest.raises(UsageError, match=r"shape \(7,\) and 32 actions, the env has"):
        evaluate("assemblyzoo/ChairAnytime-v0", make_policy(str(path)), 1, 0)
    with pytest.raises(UsageError, match="shape"):
        evaluate("wing_auction_v0", make_policy(str(path)), 1, 0)
    # train rl's evaluation.json beside model.zip names the env it trained on
    (path.parent / "evaluation.json").write_text(json.dumps(
        {"args": {"env": "wing_auction_v0"}}))
    with pytest.raises(UsageError, match=r"trained on wing_auction_v0 \(evaluation.json\)"):
        evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(path)), 1, 0)


# --- issue 15, item 9: bench envs times each env for a fixed wall time ---

@pytest.mark.parametrize("bad", [{"seconds": 0}, {"seconds": -1.0}, {"seconds": float("nan")},
                                 {"seconds": "5"}, {"min_episodes": 0},
                                 {"min_episodes": 1.5}])
def test_envs_bench__bad_arguments_are_usage_errors(bad):
    with pytest.raises(UsageError):
        run_benchmark(EnvsBenchArgs(**bad))


def test_envs_bench__times_every_env_for_at_least_the_wall_time_in_whole_episodes():
    r = run_benchmark(EnvsBenchArgs(seconds=0.2, seed=3))
    names = {"assemblyzoo/ChairAnytime-v0", "assemblyzoo/WingHeuristic-v0",
             "wing_auction_v0", "wing_mobility_v0", "chair_assembly_v0"}
    assert set(r["steps_per_second"]) == names and r["seconds"] == 0.2
    for name in names:
        assert r["episodes"][name] >= 1 and r["timed_seconds"][name] >= 0.2
        assert r["steps_per_second"][name] == pytest.approx(
            r["steps"][name] / r["timed_seconds"][name])
    # WingHeuristic-v0 is a one-step bandit: one step per episode, many episodes in 0.2 s
    assert r["steps"]["assemblyzoo/WingHeuristic-v0"] == r["episodes"][
        "assemblyzoo/WingHeuristic-v0"] > 1


def test_envs_bench_cli__json_keys(capsys):
    assert main(["bench", "envs", "--seconds", "0.05", "--json", "-", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"steps_per_second", "steps", "episodes", "timed_seconds", "seconds"} <= set(out)
    assert main(["bench", "envs", "--seconds", "0"]) == 2


def test_fixed_policy__passes_where_an_agent_does_not_act():
    """chair_assembly_v0 gives every youBot a turn per cycle; fixed:1 plays 1 for the holder
    and the pass (regrasp, its only unmasked action) for the others: no penalty is charged."""
    from assemblyzoo.envs import chair_assembly_v0

    act = make_policy("fixed:1")
    e = chair_assembly_v0.env()
    e.reset(seed=0)
    invalid = 0.0
    for agent in e.agent_iter():
        obs, _, term, trunc, info = e.last()
        if agent == e.possible_agents[-1]:
            invalid += info["reward_invalid"]
        holder = not (term or trunc) and agent == e.possible_agents[e.unwrapped.core.holder()]
        a = None if term or trunc else act(e.unwrapped, obs)
        assert a is None or a == (1 if holder else 0)
        e.step(a)
    assert invalid == 0.0


# --- issue 26: policy files say where they came from; evaluate checks it against the env ---

def _origin(profile: str):
    from assemblyzoo.policies.origin import PolicyOrigin
    from assemblyzoo.policies.single_best import SingleBest
    from assemblyzoo.provenance import provenance

    eff = np.random.default_rng(1).random((3, 32))
    return PolicyOrigin(profile, "S", 0, 200, 3, SingleBest.of(eff, profile, 0, 200),
                        package=provenance())


def _per_decision_file_of(tmp_path, profile: str | None, version: int = 2):
    from assemblyzoo.policies.per_decision import PerDecisionPolicy

    path = _per_decision_file(tmp_path)
    policy = PerDecisionPolicy.load(path)
    policy.origin = None if profile is None else _origin(profile)
    doc = policy.to_dict()
    if version == 1:
        doc = {k: v for k, v in doc.items() if k not in ("training", "assemblyzoo")}
        doc["version"] = 1
    path.write_text(json.dumps(doc))
    return str(path)


def test_evaluate__a_policy_file_of_another_profile_is_refused_unless_allowed(tmp_path):
    path = _per_decision_file_of(tmp_path, "ch5-2")
    with pytest.raises(UsageError, match=r"does not match wing_auction_v0: it was trained on "
                                         r"ch5-2 cases, the env draws ch5-1 cases") as err:
        evaluate("wing_auction_v0", make_policy(path), 1, 0)
    assert "--allow-mismatch" in err.value.hint
    r = evaluate("wing_auction_v0", make_policy(path), 1, 0, allow_mismatch=True)
    assert r["steps"] > 0 and "(--allow-mismatch)" in r["warnings"][0]
    assert r["policy_origin"]["profile"] == "ch5-2" and r["policy_origin"]["rung"] == "S"
    same = evaluate("wing_auction_v0", make_policy(path), 1, 0, {"profile": "ch5-2"})
    assert same["warnings"] == [] and same["policy_origin"]["sbs"]["profile"] == "ch5-2"


def test_evaluate_cli__mismatch_is_one_error_line_and_allow_mismatch_a_warning(tmp_path,
                                                                               capsys):
    path = _per_decision_file_of(tmp_path, "ch5-2")
    argv = ["evaluate", "--env", "wing_auction_v0", "--policy", path, "--episodes", "1"]
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"error: per-decision file {path} does not match") and len(err) == 2
    assert main([*argv, "--allow-mismatch"]) == 0
    out, err = capsys.readouterr()
    assert err.startswith("warning: per-decision file") and "--allow-mismatch" in err
    assert f"{path}: trained on ch5-2 cases 200..202 of seed 0 (rung S), SBS = id" in out
    assert main([*argv, "--profile", "ch5-2"]) == 0
    assert capsys.readouterr().err == ""


def test_evaluate__a_version_1_policy_file_runs_with_a_warning(tmp_path):
    path = _per_decision_file_of(tmp_path, None, version=1)
    r = evaluate("wing_auction_v0", make_policy(path), 1, 0)
    assert r["policy_origin"] is None
    assert "does not say which cases it was trained on" in r["warnings"][0]


def test_evaluate__a_selector_file_names_its_dataset_cases(tmp_path, capsys):
    """``train selector`` writes the dataset's profile, cases and SBS into the file."""
    from assemblyzoo.policies.synthetic import synthetic_frame

    frame = synthetic_frame(40, seed=2)
    frame["profile"] = "ch5-2"
    data, out = tmp_path / "d.parquet", tmp_path / "sel.json"
    frame.to_parquet(data)
    assert main(["train", "selector", "--data", str(data), "--method", "sbs", "--out",
                 str(out)]) == 0
    assert "against SBS = id " in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["version"] == 2 and doc["training"]["profile"] == "ch5-2"
    assert doc["training"]["n_cases"] == 40 and doc["training"]["seed"] is None
    assert doc["training"]["sbs"]["heuristic"] == doc["state"]["heuristic"]
    with pytest.raises(UsageError, match="trained on ch5-2 cases"):
        evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(out)), 1, 0)


def test_evaluate__sbs_says_which_id_it_plays_and_on_which_cases(monkeypatch):
    from assemblyzoo.training import single_best as sb

    monkeypatch.setattr(sb, "DEFAULT_CASES", sb.TrainingCases(seed=0, first_case=200,
                                                              n_cases=2))
    r = evaluate("assemblyzoo/WingHeuristic-v0", make_policy("sbs"), 1, 0)
    best = sb.single_best("ch5-1")
    assert r["policy_info"]["sbs"] == best.to_dict()
    assert r["policy_info"]["note"].startswith(f"SBS = id {best.heuristic}: best mean")
    assert "ch5-1 cases 200..201 of dataset seed 0" in r["policy_info"]["note"]


def _sb3_model(path):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gymnasium.make("assemblyzoo/WingHeuristic-v0"), n_steps=8,
                batch_size=8, device="cpu")
    model.save(path)
    return path


def test_evaluate__an_sb3_zip_carries_its_origin_and_a_truncated_one_is_refused(tmp_path):
    from assemblyzoo.training.sb3_files import read_origin, write_origin

    path = _sb3_model(tmp_path / "m.zip")
    write_origin(path, "assemblyzoo/WingHeuristic-v0", _origin("ch5-2"))
    env, origin = read_origin(path, "m")
    assert env == "assemblyzoo/WingHeuristic-v0" and origin.profile == "ch5-2"
    with pytest.raises(UsageError, match="it was trained on ch5-2 cases"):
        evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(path)), 1, 0)
    r = evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(path)), 1, 0,
                 {"profile": "ch5-2"})
    assert r["steps"] == 1 and r["policy_origin"]["profile"] == "ch5-2"
    write_origin(other := _sb3_model(tmp_path / "w.zip"), "wing_auction_v0", None)
    with pytest.raises(UsageError, match=r"trained on wing_auction_v0 \(its assemblyzoo.json\)"):
        evaluate("assemblyzoo/WingHeuristic-v0", make_policy(str(other)), 1, 0)
    cut = tmp_path / "cut.zip"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(UsageError, match=r"cut\.zip: not a readable SB3 model zip"):
        make_policy(str(cut))
