"""The parameter-sharing VecEnv adapter for the PettingZoo envs (training/pz_vec.py) and RL
training through it (training/rl.py)."""

import importlib
import json

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")
import torch  # noqa: E402
from sb3_contrib import MaskablePPO  # noqa: E402
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported  # noqa: E402
from stable_baselines3.common.vec_env import VecCheckNan, VecEnv, VecMonitor  # noqa: E402

from assemblyzoo.envs import wing_auction_v0  # noqa: E402
from assemblyzoo.envs.registration import PETTINGZOO_ENVS  # noqa: E402
from assemblyzoo.envs.wing.auction_core import OBS_SIZE  # noqa: E402
from assemblyzoo.training.pz_vec import PettingZooVecEnv  # noqa: E402
from assemblyzoo.training.rl import RLArgs, pettingzoo_name, train  # noqa: E402
from assemblyzoo.training.sb3_files import silent_logger  # noqa: E402


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tiny MLPs: one thread is many times faster than two on shared cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _masked_random(masks: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.choice(np.flatnonzero(row)) for row in masks])


def _play(venv, steps: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    trace = [venv.reset()]
    for _ in range(steps):
        obs, rew, dones, infos = venv.step(_masked_random(get_action_masks(venv), rng))
        trace += [obs, rew, dones]
    return trace


def test_adapter__vecenv_contract_on_wing_auction():
    venv = PettingZooVecEnv(wing_auction_v0.parallel_env(), seed=3)
    assert isinstance(venv, VecEnv) and venv.num_envs == 4
    assert venv.observation_space.shape == (OBS_SIZE,) and venv.action_space.n == 32
    assert venv.seed(5) == [5, 6, 7, 8]
    obs = venv.reset()
    assert obs.shape == (4, OBS_SIZE) and obs.dtype == np.float32
    assert all(venv.observation_space.contains(o) for o in obs)
    assert is_masking_supported(venv) and is_masking_supported(VecMonitor(venv))
    masks = get_action_masks(venv)
    assert masks.shape == (4, 32) and masks.dtype == bool and masks.any(axis=1).all()
    np.testing.assert_array_equal(masks, venv.action_masks())
    assert venv.get_attr("render_mode") == [None] * 4 and venv.has_attr("possible_agents")
    assert venv.env_is_wrapped(VecMonitor) == [False] * 4
    assert len(venv.env_method("action_masks", indices=[1, 2])) == 2

    # the same episode played by hand on the parallel env: the adapter must match it
    ref = wing_auction_v0.parallel_env()
    ref_obs, _ = ref.reset(seed=5)
    np.testing.assert_array_equal(obs, [ref_obs[a]["observation"] for a in ref.possible_agents])
    checked = VecCheckNan(venv, raise_exception=True)
    rng = np.random.default_rng(0)
    for _ in range(500):
        actions = rng.integers(0, 32, size=4)
        ref_obs, ref_rew, _, _, _ = ref.step({a: int(k) for a, k in zip(ref.possible_agents,
                                                                        actions, strict=True)})
        obs, rew, dones, infos = checked.step(actions)
        assert obs.shape == (4, OBS_SIZE) and rew.shape == (4,) and dones.shape == (4,)
        assert len(infos) == 4 and rew.dtype == np.float32 and dones.dtype == bool
        np.testing.assert_allclose(rew, [ref_rew[a] for a in ref.possible_agents], rtol=1e-6)
        if dones.any():
            break
    else:
        pytest.fail("no episode ended in 500 steps")
    # every agent finishes together; the terminal observation is the last one, then auto-reset
    assert dones.all() and not ref.agents and 0 < rew[0] <= 1 and len(set(rew)) == 1
    for i, a in enumerate(ref.possible_agents):
        np.testing.assert_array_equal(infos[i]["terminal_observation"], ref_obs[a]["observation"])
        assert infos[i]["TimeLimit.truncated"] is False
        assert infos[i]["reward_efficiency"] == pytest.approx(rew[i])
    ref_obs, _ = ref.reset()  # the next case from the env's own RNG
    np.testing.assert_array_equal(obs, [ref_obs[a]["observation"] for a in ref.possible_agents])
    assert get_action_masks(venv).shape == (4, 32)
    venv.close()


@pytest.mark.parametrize("module", PETTINGZOO_ENVS)
def test_adapter__masks_follow_each_env_through_an_episode(module):
    par = importlib.import_module(module).parallel_env()
    venv = VecMonitor(PettingZooVecEnv(par, seed=0))
    venv.reset()
    rng = np.random.default_rng(1)
    for _ in range(400):
        masks = get_action_masks(venv)
        assert masks.shape == (venv.num_envs, par.action_space(par.possible_agents[0]).n)
        assert masks.any(axis=1).all()
        # masked sampling never trips the envs' "raise" mode
        _, _, dones, infos = venv.step(_masked_random(masks, rng))
        if dones.any():
            assert dones.all() and "episode" in infos[0] and "terminal_observation" in infos[0]
            break
    else:
        pytest.fail("no episode ended in 400 steps")


def test_adapter__deterministic_for_a_seed():
    def run(seed):
        return _play(PettingZooVecEnv(wing_auction_v0.parallel_env(), seed=seed), 60)

    a, b, c = run(7), run(7), run(8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_pettingzoo_names__with_or_without_the_prefix():
    assert pettingzoo_name("wing_auction_v0") == "wing_auction_v0"
    assert pettingzoo_name("assemblyzoo.envs.chair_assembly_v0") == "chair_assembly_v0"
    assert pettingzoo_name("assemblyzoo/WingHeuristic-v0") is None
    assert pettingzoo_name("pistonball_v6") is None


def test_maskable_ppo__learn_is_deterministic_for_a_seed():
    def params(seed):
        venv = PettingZooVecEnv(wing_auction_v0.parallel_env())
        model = MaskablePPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=2,
                            seed=seed, device="cpu")
        silent_logger(model).learn(total_timesteps=128)  # no SB3-<date> folder in /tmp
        return torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach()

    assert torch.equal(params(4), params(4))


def test_train__maskable_ppo_on_wing_auction_saves_and_reloads(tmp_path):
    result = train(RLArgs(env="assemblyzoo.envs.wing_auction_v0", algo="maskable_ppo",
                          steps=256, n_steps=32, seed=1, out=str(tmp_path), eval_episodes=2))
    assert (tmp_path / "model.zip").exists()
    saved = json.loads((tmp_path / "evaluation.json").read_text())
    assert saved["episodes"] == 2 and saved["eval_seed"] == 10**6 + 1
    assert set(saved["baselines"]) == {"sbs", "random"} and 0 <= saved["sbs_heuristic"] < 32
    for key in ("model_mean", "sbs_mean", "random_mean"):
        assert 0 < saved[key] <= 1
    assert saved["model_mean"] == pytest.approx(result["model_mean"])
    assert saved["model_mean_efficiency"] == pytest.approx(saved["model_mean"])

    model = MaskablePPO.load(tmp_path / "model.zip", device="cpu")
    venv = PettingZooVecEnv(wing_auction_v0.parallel_env(), seed=10**6 + 1)
    obs = venv.reset()
    a1, _ = model.predict(obs, deterministic=True, action_masks=get_action_masks(venv))
    a2, _ = model.predict(obs, deterministic=True, action_masks=get_action_masks(venv))
    assert a1.shape == (4,) and np.array_equal(a1, a2) and ((0 <= a1) & (a1 < 32)).all()
