"""wing_mobility_v0: PettingZoo conformance, determinism, masks, rewards, consistency."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

from assemblyzoo.envs import wing_mobility_v0 as wm
from assemblyzoo.envs.wing import mobility as mob
from assemblyzoo.errors import InvalidActionError

KW = {"profile": "ch4-5", "max_events": 2, "increments": 2}


def _policy(env, obs, rng):
    return {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in env.agents}


def test_parallel_api_test() -> None:
    parallel_api_test(wm.parallel_env(**KW), num_cycles=10)


def test_parallel_seed_test() -> None:
    # random unmasked samples: the default penalty mode keeps the robot in place
    parallel_seed_test(lambda: wm.parallel_env(**KW), num_cycles=10)


def test_aec_api_test() -> None:
    api_test(wm.env(**KW), num_cycles=10)


def _episode_digest(seed: int) -> str:
    env = wm.parallel_env(**KW)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    while env.agents:
        obs, rew, term, trunc, info = env.step(_policy(env, obs, rng))
        for a in sorted(obs):
            h.update(obs[a]["observation"].tobytes() + obs[a]["action_mask"].tobytes())
        h.update(json.dumps([rew, term, trunc, info], sort_keys=True).encode())
    return h.hexdigest()


def test_determinism__two_instances_and_different_seeds() -> None:
    assert _episode_digest(3) == _episode_digest(3)
    assert _episode_digest(3) != _episode_digest(4)


def test_determinism__two_processes_and_hash_seeds() -> None:
    code = ("from tests.test_wing_mobility_env import _episode_digest; "
            "print(_episode_digest(3))")
    out = []
    for hs in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hs}
        out.append(subprocess.run([sys.executable, "-c", code], env=env, check=True,
                                  capture_output=True, text=True, cwd=os.getcwd()
                                  ).stdout.strip())
    assert out[0] == out[1] == _episode_digest(3)


def test_reset_seed__restores_the_initial_state() -> None:
    env = wm.parallel_env(**KW)
    obs0, _ = env.reset(seed=7)
    text0 = env.render() if env.render_mode else None
    env.step(_policy(env, obs0, np.random.default_rng(0)))
    obs1, _ = env.reset(seed=7)
    for a in obs0:
        assert np.array_equal(obs0[a]["observation"], obs1[a]["observation"])
        assert np.array_equal(obs0[a]["action_mask"], obs1[a]["action_mask"])
    assert text0 is None


def test_invalid_actions__documented_errors() -> None:
    env = wm.parallel_env(**KW, masked_action="raise", start="nominal")
    obs, _ = env.reset(seed=1)
    good = _policy(env, obs, np.random.default_rng(0))
    a = env.agents[0]
    for bad in (99, -1, 2.5, None, np.nan, True, "1", np.array([1, 2]), 2**70, -2**70,
                np.uint64(2**64 - 1)):  # 2**70: an OverflowError before issue 15
        with pytest.raises(ValueError):
            env.step({**good, a: bad})
    masked = {ag: int(np.flatnonzero(obs[ag]["action_mask"] == 0)[0])
              for ag in env.agents if (obs[ag]["action_mask"] == 0).any()}
    ag, act = next(iter(masked.items()))
    with pytest.raises(InvalidActionError):
        env.step({**good, ag: act})
    with pytest.raises(ValueError):
        env.step({k: v for k, v in good.items() if k != a})
    env.step(good)  # the env is still usable after the rejected actions


def test_masked_action_penalty__stays_put_and_is_charged() -> None:
    assert wm.parallel_env().masked_action == "penalty"  # the default since issue 15
    env = wm.parallel_env(**KW, invalid_weight=0.5, start="nominal")
    obs, _ = env.reset(seed=1)
    acts = {a: int(np.flatnonzero(obs[a]["action_mask"] == 0)[0])
            if (obs[a]["action_mask"] == 0).any() else env.core.index(int(a[-1]))
            for a in env.agents}
    n_bad = sum(not obs[a]["action_mask"][v] for a, v in acts.items())
    _, rew, _, _, info = env.step(acts)
    a = next(iter(rew))
    assert info[a]["reward_invalid"] == -0.5 * n_bad and not info[a]["moved"]


def test_rewards__named_terms_sum_exactly_and_render_ansi() -> None:
    env = wm.parallel_env(**{**KW, "render_mode": "ansi"})
    obs, _ = env.reset(seed=2)
    assert "irb120" not in env.render() and "base x" in env.render()
    rng = np.random.default_rng(1)
    while env.agents:
        obs, rew, _, _, info = env.step(_policy(env, obs, rng))
        for a, r in rew.items():
            assert np.isfinite(r)
            assert (info[a]["reward_efficiency"] + info[a]["reward_mobility"]
                    + info[a]["reward_invalid"]) == r
            for space_key, v in obs[a].items():
                assert env.observation_space(a)[space_key].contains(v)


@pytest.mark.parametrize("rails", ["all", "one"])
def test_staying_put__reproduces_citysplit_without_mobility(rails) -> None:
    """Staying put at the start (nominal bases) and at every event is CitySplit alone."""
    env = wm.parallel_env(**{**KW, "rails": rails, "max_events": 3})
    obs, _ = env.reset(seed=5)
    start = env.core.state
    steps = 0
    while env.agents:
        obs, *_ = env.step({a: env.core.index(int(a[-1])) for a in env.agents})
        steps += 1
    ref = mob.schedule_of(mob.run_citysplit(start, (), 3)).efficiency
    assert env.final_efficiency() == ref and steps == 1 + len(env.core.state.events)


def test_start__every_rail_robot_chooses_and_the_leftover_stage_is_planned_there() -> None:
    env = wm.parallel_env(**{**KW, "rails": "one"})
    obs, _ = env.reset(seed=3)
    assert all(obs[a]["observation"][:2].tolist() == [1.0, 1.0] for a in env.agents)
    assert all(obs[a]["action_mask"].all() for a in env.agents)  # no rail limits
    acts = {"irb120_1": 0, "irb120_3": 4}
    _, rew, _, _, info = env.step(acts)
    bases = mob.nominal_bases(env.core.state.plan)
    bases[[1, 3], 0] += env.core.offsets()[[0, 4]]
    ref = mob.leftover_state(env.core.state.plan, env.core.failures, bases)
    assert np.array_equal(env.core.state.bases, bases) and env.core.state.seqs == ref.seqs
    a = "irb120_1"
    assert info[a]["phase"] == "start" and info[a]["moved"]
    from assemblyzoo.envs.wing.cost_model import rail_cost_per_wing

    assert info[a]["reward_mobility"] == -rail_cost_per_wing() * 1e-6 * 2  # two robots moved
    assert rew[a] == info[a]["reward_efficiency"] + info[a]["reward_mobility"]


def test_rail_limits__mask_candidates_beyond_the_rail() -> None:
    for start in ("choose", "nominal"):
        env = wm.parallel_env(**{**KW, "increments": 5, "rail_limits": (6.0, 22.0),
                                 "start": start})
        obs, _ = env.reset(seed=0)
        actors = [env.possible_agents[j] for j in env.core.actors()]
        assert len(actors) == (4 if start == "choose" else 1)
        for a in env.agents:
            k = int(a[-1])
            mask = obs[a]["action_mask"]
            xs = mob.nominal_bases(env.core.state.plan)[k, 0] + env.core.offsets()
            if a in actors:
                assert np.all((xs[mask == 1] >= 6.0) & (xs[mask == 1] <= 22.0))
            else:
                assert mask.sum() == 1
        assert any(obs[a]["action_mask"].sum() < 11 for a in actors)
