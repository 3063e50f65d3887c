"""Conformance of every registered env and PettingZoo module (TESTING.md items 1-7).

Every env runs PettingZoo's ``api_test``, ``parallel_api_test``, ``seed_test``,
``parallel_seed_test``, ``render_test`` and ``performance_benchmark`` (about 5 s per env, its
own fixed loop) or Gymnasium's and SB3's ``check_env`` with its default constructor
arguments, and ``max_cycles_test`` (the turn-based forms of envs/turn_based.py give every
agent one step per cycle).
"""

import hashlib
import importlib
import json
import os
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    performance_benchmark,
    render_test,
    seed_test,
)
from pettingzoo.utils.conversions import parallel_to_aec

import assemblyzoo.envs  # noqa: F401  (registers the Gymnasium ids)
from assemblyzoo.envs.actions import EpisodeEndedError
from assemblyzoo.envs.registration import GYMNASIUM_ENVS, PETTINGZOO_ENVS

GYM_IDS = sorted(GYMNASIUM_ENVS)
PZ_MODULES = list(PETTINGZOO_ENVS)


def _pz(name):
    return importlib.import_module(name)


@pytest.mark.parametrize("env_id", GYM_IDS)
def test_gymnasium_and_sb3_check_env__no_warnings(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make(env_id).unwrapped)
        sb3_check_env(gymnasium.make(env_id).unwrapped)


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pettingzoo_api_tests(module):
    m = _pz(module)
    api_test(m.env(), num_cycles=60)
    parallel_api_test(m.parallel_env(), num_cycles=60)
    api_test(parallel_to_aec(m.parallel_env()), num_cycles=60)


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pettingzoo_seed_tests__over_a_full_episode_with_default_arguments(module):
    """parallel_seed_test samples without masks: the default masked_action accepts that."""
    m = _pz(module)
    seed_test(m.env, num_cycles=400)
    parallel_seed_test(m.parallel_env, num_cycles=400)


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pettingzoo_render_test__every_mode_with_default_arguments(module, capsys):
    m = _pz(module)
    assert m.raw_env.metadata["render_modes"] == ["human", "ansi", "rgb_array"]
    render_test(m.env)
    assert capsys.readouterr().out  # "human" printed the text view


@pytest.mark.slow
@pytest.mark.parametrize("module", PZ_MODULES)
def test_pettingzoo_performance_benchmark__runs_with_default_arguments(module, capsys):
    """PettingZoo's own fixed 5 s loop (no budget argument): about 5 s per env."""
    performance_benchmark(_pz(module).env())
    out = capsys.readouterr().out
    turns = float(next(line for line in out.splitlines() if "turns per second" in line)
                  .split()[0])
    assert turns > 0


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pettingzoo_max_cycles_test__passes_with_default_arguments(module):
    """Every agent steps once per cycle (envs/turn_based.py): PettingZoo's own utility holds.
    It samples unseeded cases and actions, so it runs a few times."""
    for _ in range(3):
        max_cycles_test(_pz(module))  # raises AssertionError where a count is off
    e = _pz(module).env(max_cycles=4)  # the count it checks, on a seeded episode
    e.reset(seed=0)
    turns = dict.fromkeys(e.possible_agents, 0)
    for agent in e.agent_iter():
        turns[agent] += 1
        _, _, term, trunc, _ = e.last()
        e.step(None if term or trunc else int(np.flatnonzero(e.observe(agent)["action_mask"])[0]))
    assert set(turns.values()) == {5}  # 4 cycles, then each agent's final step(None)


@pytest.mark.parametrize("module", PZ_MODULES)
@pytest.mark.parametrize("max_cycles", [1, 2])
def test_max_cycles__truncates_both_forms_after_that_many_cycles(module, max_cycles):
    """A cycle of these turn-based games is one decision in both forms: one parallel step,
    one step of every agent in the AEC form."""
    m = _pz(module)
    p = m.parallel_env(max_cycles=max_cycles)
    obs, _ = p.reset(seed=3)
    rng = np.random.default_rng(0)
    steps = 0
    while p.agents:
        acts = {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in p.agents}
        obs, _, term, trunc, _ = p.step(acts)
        steps += 1
    assert steps == max_cycles and all(trunc.values()) and not any(term.values())
    e = m.env(max_cycles=max_cycles)
    e.reset(seed=3)
    live, truncated = 0, set()
    for agent in e.agent_iter():
        o, _, term, trunc, _ = e.last()
        if term or trunc:
            assert trunc and not term
            truncated.add(agent)
            e.step(None)
        else:
            e.step(int(rng.choice(np.flatnonzero(o["action_mask"]))))
            live += 1
    assert live == max_cycles * len(e.possible_agents) and truncated == set(e.possible_agents)


def _finish_aec(e, rng):
    for _agent in e.agent_iter():
        o, _, term, trunc, _ = e.last()
        e.step(None if term or trunc else int(rng.choice(np.flatnonzero(o["action_mask"]))))
    assert not e.agents


@pytest.mark.parametrize("name", GYM_IDS + PZ_MODULES)
def test_every_env__stepping_a_finished_episode_raises(name):
    """Issue 15, conventions: no env accepts a step once its episode is over."""
    rng = np.random.default_rng(1)
    if name in GYM_IDS:
        e = gymnasium.make(name).unwrapped
        e.reset(seed=2)
        done = False
        while not done:
            _, _, term, trunc, _ = e.step(int(rng.choice(np.flatnonzero(e.action_masks()))))
            done = term or trunc
        with pytest.raises(EpisodeEndedError, match="reset"):
            e.step(0)
        e.reset(seed=2)
        e.step(0)  # a reset makes it usable again
        return
    m = _pz(name)
    for make in (m.env, m.raw_env):  # raw_env: the AEC form without the wrapper
        e = make()
        e.reset(seed=2)
        _finish_aec(e, rng)
        with pytest.raises(EpisodeEndedError, match="reset"):
            e.step(0)
    p = m.parallel_env()
    obs, _ = p.reset(seed=2)
    while p.agents:
        obs, *_ = p.step({a: int(np.flatnonzero(obs[a]["action_mask"])[0]) for a in p.agents})
    with pytest.raises(EpisodeEndedError, match="reset"):
        p.step({a: 0 for a in p.possible_agents})


def test_chair_anytime__a_step_after_truncation_raises():
    e = gymnasium.make("assemblyzoo/ChairAnytime-v0", max_steps=1).unwrapped
    e.reset(seed=0)
    _, _, term, trunc, _ = e.step(int(np.flatnonzero(e.action_masks())[-1]))
    assert trunc and not term
    with pytest.raises(EpisodeEndedError, match="reset"):
        e.step(0)


def test_wing_heuristic__a_second_step_does_not_pay_another_heuristics_reward():
    """Item 7: the bandit paid every heuristic's reward on the same case, one per step."""
    e = gymnasium.make("assemblyzoo/WingHeuristic-v0")
    e.reset(seed=4)
    _, r, term, _, _ = e.step(3)
    assert term and r > 0
    with pytest.raises(EpisodeEndedError):
        e.step(27)
    with pytest.raises(EpisodeEndedError):  # stays ended, however often it is asked
        e.step(3)


@pytest.mark.parametrize("name", GYM_IDS + PZ_MODULES)
def test_rgb_array__renders_the_mujoco_cell(name):
    if name in GYM_IDS:
        e = gymnasium.make(name, render_mode="rgb_array")
        assert "rgb_array" in e.unwrapped.metadata["render_modes"]
        e.reset(seed=1)
        e.step(int(np.flatnonzero(e.unwrapped.action_masks())[0]))
    else:
        e = _pz(name).env(render_mode="rgb_array")
        assert "rgb_array" in e.metadata["render_modes"]
        e.reset(seed=1)
    img = e.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 5


TRAJECTORY = r"""
import hashlib, importlib, json, sys
import numpy as np
import gymnasium
import assemblyzoo.envs
kind, name, seeds = sys.argv[1], sys.argv[2], int(sys.argv[3])
h = hashlib.sha256()
def feed(*objs):
    for o in objs:
        h.update(json.dumps(o, sort_keys=True, default=lambda a: np.asarray(a).tolist())
                 .encode())
for seed in range(seeds):
    rng = np.random.default_rng(seed)
    if kind == "gym":
        env = gymnasium.make(name)
        obs, info = env.reset(seed=seed)
        feed(obs, info)
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(int(rng.integers(32)))
            feed(obs, r, term, trunc, info)
            done = term or trunc
    else:
        env = importlib.import_module(name).env()
        env.reset(seed=seed)
        for agent in env.agent_iter(max_iter=2000):
            obs, r, term, trunc, info = env.last()
            feed(agent, obs, r, term, trunc, info)
            if term or trunc:
                action = None
            else:
                mask = obs["action_mask"]
                action = int(rng.choice(np.flatnonzero(mask)))
            env.step(action)
print(h.hexdigest())
"""


def _digest(kind, name, seeds, hashseed):
    env = dict(os.environ, PYTHONHASHSEED=str(hashseed))
    out = subprocess.run([sys.executable, "-c", TRAJECTORY, kind, name, str(seeds)],
                         capture_output=True, text=True, env=env, check=True)
    return out.stdout.strip()


@pytest.mark.slow
@pytest.mark.parametrize("kind, name", [("gym", i) for i in GYM_IDS] +
                         [("pz", m) for m in PZ_MODULES])
def test_trajectories__identical_across_processes_and_hash_seeds(kind, name):
    seeds = 20
    a = _digest(kind, name, seeds, 0)
    b = _digest(kind, name, seeds, 4242)
    assert a == b and len(a) == 64
    assert _digest(kind, name, 1, 0) != a  # a different set of seeds differs


@pytest.mark.parametrize("env_id", GYM_IDS)
def test_gym_reset_after_steps__restores_the_initial_state(env_id):
    e = gymnasium.make(env_id)
    first, _ = e.reset(seed=5)
    e.step(e.action_space.sample())
    again, _ = e.reset(seed=5)
    if isinstance(first, dict):
        assert first.keys() == again.keys()
        assert all(np.array_equal(first[k], again[k]) for k in first)
    else:
        assert np.array_equal(first, again)


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pz_reset_after_steps__restores_the_initial_state(module):
    e = _pz(module).env()
    e.reset(seed=5)
    first = {a: e.observe(a) for a in e.agents}
    for _ in range(3):
        if not e.agents or e.terminations[e.agent_selection] or \
                e.truncations[e.agent_selection]:
            break
        mask = e.observe(e.agent_selection)["action_mask"]
        e.step(int(np.flatnonzero(mask)[0]))
    e.reset(seed=5)
    for a, o in first.items():
        for k in o:
            assert np.array_equal(o[k], e.observe(a)[k])


BAD_ACTIONS = st.one_of(
    st.none(), st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, -1),
    st.integers(32, 10**6), st.text(max_size=3), st.just(np.array([1, 2])),
    st.just(np.float32(np.nan)), st.just(np.array([[3]])), st.just(True),
    st.integers(2**62, 2**80), st.just(-2**70), st.just(np.uint64(2**64 - 1)))


def _raise_kwargs(make, **extra):
    """Construct with masked_action="raise" where the env has that option."""
    try:
        return make(masked_action="raise", **extra)
    except TypeError:
        return make(**extra)


@pytest.mark.parametrize("env_id", GYM_IDS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=BAD_ACTIONS)
def test_gym_envs__reject_bad_actions_with_value_error(env_id, action):
    e = gymnasium.make(env_id).unwrapped
    e.reset(seed=0)
    with pytest.raises(ValueError):
        e.step(action)


@pytest.mark.parametrize("module", PZ_MODULES)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=BAD_ACTIONS.filter(lambda a: a is not None))
def test_pz_envs__reject_bad_actions_with_value_error(module, action):
    m = _pz(module)
    a = m.env()
    a.reset(seed=0)
    if a.agents and not (a.terminations[a.agent_selection] or a.truncations[a.agent_selection]):
        with pytest.raises(ValueError):
            a.step(action)  # at once, by the agent that steps (AEC views included)
    p = m.parallel_env()
    p.reset(seed=0)
    if p.agents:
        with pytest.raises(ValueError):
            p.step({ag: action for ag in p.agents})


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pz_envs__none_for_a_live_agent_is_a_value_error(module):
    a = _pz(module).env()
    a.reset(seed=0)
    if a.agents and not a.terminations[a.agent_selection]:
        with pytest.raises(ValueError):
            a.step(None)


@pytest.mark.parametrize("module", PZ_MODULES)
def test_pz_envs__2_to_the_70_is_a_value_error_not_an_overflow(module):
    m = _pz(module)
    a = m.env()
    a.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        a.step(2**70)
    p = m.parallel_env()
    p.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        p.step(dict.fromkeys(p.agents, 2**70))


@pytest.mark.parametrize("masked_action", ["raise", "penalty"])
def test_wing_mobility_aec__checks_each_agents_action_when_it_steps(masked_action):
    """Item 8: the AEC view took a bad action from one agent and raised only when the
    cycle's last agent stepped."""
    from assemblyzoo.envs import wing_mobility_v0
    from assemblyzoo.errors import InvalidActionError

    def mask():
        return np.asarray(e.observe(e.agent_selection)["action_mask"])

    e = wing_mobility_v0.env(masked_action=masked_action, start="nominal")
    e.reset(seed=1)
    first = e.agent_selection
    with pytest.raises(ValueError, match=first):
        e.step(99)
    assert e.agent_selection == first  # nothing was recorded
    while mask().all():  # the mover may choose any candidate: it plays one
        e.step(int(np.flatnonzero(mask())[0]))
    agent = e.agent_selection
    assert agent != e.possible_agents[-1]  # not the agent whose step ends the cycle
    masked = int(np.flatnonzero(mask() == 0)[0])
    if masked_action == "raise":
        with pytest.raises(InvalidActionError, match=agent):
            e.step(masked)
        assert e.agent_selection == agent
    else:
        e.step(masked)  # the documented penalty, charged when the cycle ends
        assert e.agent_selection != agent


@pytest.mark.parametrize("name", GYM_IDS + PZ_MODULES)
def test_masked_actions__raise_invalid_action_error(name):
    from assemblyzoo.errors import InvalidActionError

    if name in GYM_IDS:
        e = _raise_kwargs(lambda **kw: gymnasium.make(name, **kw).unwrapped)
        e.reset(seed=0)
        masked = np.flatnonzero(~np.asarray(e.action_masks(), dtype=bool))
        step = e.step
    else:
        e = _raise_kwargs(_pz(name).env)
        e.reset(seed=0)
        for _ in range(40):  # the first agent whose mask excludes something (a turn passes)
            mask = np.asarray(e.observe(e.agent_selection)["action_mask"])
            if not mask.all() or not e.agents:
                break
            e.step(int(np.flatnonzero(mask)[0]))
        masked = np.flatnonzero(np.asarray(e.observe(e.agent_selection)["action_mask"]) == 0)
        step = e.step  # at once, AEC views of parallel envs included
    if len(masked) == 0:
        pytest.skip(f"{name}: every action is valid in its first state (mask of ones)")
    with pytest.raises(InvalidActionError):
        step(int(masked[0]))


@pytest.mark.parametrize("k", [0, 5, 27, 31])
def test_wing_auction__constant_action_reproduces_spia(k):
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3, generate_case
    from assemblyzoo.planners.scheduling.spia import spia

    m = _pz("assemblyzoo.envs.wing_auction_v0")
    e = m.raw_env()
    e.reset(seed=11)
    case_seed = e.core.case.seed
    total = dict.fromkeys(e.possible_agents, 0.0)
    for agent in e.agent_iter():
        _, r, term, trunc, info = e.last()
        total[agent] += r
        e.step(None if term or trunc else k)
    ref_case = generate_case("ch5-1", case_seed)
    ref = spia(ref_case.problem, k)
    from assemblyzoo.planners.scheduling.spia import result_of

    for j, tl in enumerate(result_of(e.core.auction).timelines):
        assert np.array_equal(tl.start, ref.timelines[j].start)
        assert np.array_equal(tl.task, ref.timelines[j].task)
    eff = efficiency_eq_5_3(ref_case, ref.makespan, ref.tool_changes)
    assert all(v == pytest.approx(eff) for v in total.values())


def test_reward_terms__add_up_to_the_reward():
    m = _pz("assemblyzoo.envs.wing_auction_v0")
    e = m.raw_env(makespan_weight=0.5)
    e.reset(seed=2)
    steps = 0
    while not any(e.terminations.values()) and not any(e.truncations.values()):
        for _ in e.possible_agents:  # one cycle: the rewards come at its end
            e.step(3)
        steps += 1
        for a in e.agents:
            terms = [v for k, v in e.infos[a].items() if k.startswith("reward_")]
            assert len(terms) == 2 and e.rewards[a] == sum(terms)
    assert steps > 1 and e.rewards[e.agents[0]] != 0
    g = gymnasium.make("assemblyzoo/WingHeuristic-v0", efficiency_weight=2.0)
    g.reset(seed=0)
    _, r, _, _, info = g.step(4)
    assert r == info["reward_efficiency"] == pytest.approx(2.0 * info["efficiency"])


def test_wing_heuristic__info_carries_all_32_efficiencies():
    g = gymnasium.make("assemblyzoo/WingHeuristic-v0", all_efficiencies=True)
    g.reset(seed=1)
    _, r, term, _, info = g.step(9)
    assert term and len(info["efficiencies"]) == 32 and info["efficiencies"][9] == r


def test_wing_heuristic__vectorises():
    v = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make("assemblyzoo/WingHeuristic-v0")
                                        for _ in range(3)])
    obs, _ = v.reset(seed=[1, 2, 3])
    assert obs.shape == (3, 7)
    _, r, term, _, _ = v.step(np.array([0, 5, 27]))
    assert r.shape == (3,) and term.all()
    json.dumps([float(x) for x in r])  # plain floats
    hashlib.sha256(obs.tobytes())
