"""chair_assembly_v0 and ChairAnytime-v0: consistency with Alg. 1, rewards, masks, SB3."""

import gymnasium
import numpy as np
import pytest

import assemblyzoo.envs  # noqa: F401  (registers the Gymnasium ids)
from assemblyzoo.envs import chair_assembly_v0
from assemblyzoo.envs.chair.assembly_core import load_problem
from assemblyzoo.envs.chair.baseline_policies import (
    RandomPolicy,
    alg1_policy,
    always_regrasp_policy,
    always_transfer_policy,
    make_policy,
)
from assemblyzoo.errors import InvalidActionError
from assemblyzoo.planners.csp.anytime import anytime_regrasp
from assemblyzoo.planners.csp.backtracking import solve_groups
from assemblyzoo.planners.csp.model import regrasp_count, violated_constraints

ANYTIME = "assemblyzoo/ChairAnytime-v0"
TERMS = ("reward_regrasp", "reward_planning", "reward_invalid")


def _run_anytime(env, policy, seed):
    obs, info = env.reset(seed=seed)
    plans, ret, infos = [env.unwrapped.core.plan.copy()], 0.0, [info]
    done = False
    while not done:
        before = env.unwrapped.core.improvements
        obs, r, term, trunc, info = env.step(policy(obs, info["action_mask"]))
        ret += r
        infos.append(info)
        if env.unwrapped.core.improvements > before:
            plans.append(env.unwrapped.core.plan.copy())
        done = term or trunc
    return plans, ret, infos


def _prioritised_prefix(reports):
    """Alg. 1's plans up to its first one found outside the prioritised phase (S + t)."""
    out = [reports[0]]
    for r in reports[1:]:
        prev = out[-1]
        if not (len(r.imposed) == len(prev.kept) + 1 and set(prev.kept) <= set(r.imposed)):
            return out, True
        out.append(r)
    return out, False


@pytest.mark.parametrize("seed, budget", [(0, 600), (1, 2000), (2, 2000), (7, 2000),
                                          (1, 20000), (3, 20000)])  # 3: Alg. 1 falls back
def test_chair_anytime__alg1_policy_reproduces_anytime_regrasp(seed, budget):
    env = gymnasium.make(ANYTIME, budget=budget, masked_action="raise", max_steps=1000)
    plans, ret, infos = _run_anytime(env, alg1_policy, seed)
    csp = load_problem("chair").csp
    reports = list(anytime_regrasp(csp, np.random.default_rng(infos[0]["plan_seed"]),
                                   budget=budget))
    prefix, fell_back = _prioritised_prefix(reports)
    assert len(plans) == len(prefix)
    for plan, report in zip(plans, prefix, strict=True):
        assert np.array_equal(plan, report.assignment)
    end = infos[-1]
    assert end["regrasps"] == prefix[-1].regrasps
    if fell_back:
        assert end["end"] == "exhausted"
    elif end["end"] == "budget":
        assert end["work"] >= budget and reports[-1].stats.work <= end["work"]
    assert end["end"] in ("budget", "exhausted", "all kept")
    assert ret == pytest.approx(-(end["regrasps"] + 1e-3 * end["work"]))


def test_chair_anytime__reward_terms_add_up_and_plans_stay_feasible():
    env = gymnasium.make(ANYTIME, regrasp_weight=2.0, planning_weight=0.01, invalid_weight=0.5)
    csp = load_problem("chair").csp
    policy = RandomPolicy(3)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        rng, done, ret, invalid = np.random.default_rng(seed), False, 0.0, 0
        while not done:
            # every fourth action ignores the mask: a penalised no-op in "penalty" mode
            a = int(rng.integers(32)) if rng.random() < 0.25 else policy(obs, info["action_mask"])
            masked = not info["action_mask"][a]
            obs, r, term, trunc, info = env.step(a)
            assert r == info["reward_regrasp"] + info["reward_planning"] + \
                info["reward_invalid"]
            assert info["reward_invalid"] == (-0.5 if masked else 0.0)
            invalid += masked
            core = env.unwrapped.core
            assert violated_constraints(csp, core.plan, core.imposed) == []
            assert obs in env.observation_space
            ret += r
            done = term or trunc
        assert ret == pytest.approx(-(2.0 * info["regrasps"] + 0.01 * info["work"]
                                      + 0.5 * invalid))


def test_chair_anytime__masked_action_raises_and_leaves_the_state():
    env = gymnasium.make(ANYTIME, masked_action="raise").unwrapped
    obs, info = env.reset(seed=4)
    masked = int(np.flatnonzero(info["action_mask"] == 0)[0])
    with pytest.raises(InvalidActionError):
        env.step(masked)
    assert np.array_equal(env.action_masks(), info["action_mask"].astype(bool))
    again = env.reset(seed=4)[0]
    assert np.array_equal(obs, again)
    _, r, term, _, _ = env.step(0)  # STOP at once: the all-regrasps plan's cost
    assert term and r == pytest.approx(-(env.core.regrasps() + 1e-3 * env.core.total.work))


@pytest.mark.parametrize("bad", [None, np.nan, 1.5, "1", np.array([1, 2]), True, -1, 32,
                                 np.float32(np.inf)])
def test_chair_envs__reject_bad_actions_with_value_error(bad):
    g = gymnasium.make(ANYTIME).unwrapped
    g.reset(seed=0)
    with pytest.raises(ValueError):
        g.step(bad)
    a = chair_assembly_v0.raw_env(masked_action="penalty")
    a.reset(seed=0)
    with pytest.raises(ValueError):
        a.step(bad)
    p = chair_assembly_v0.parallel_env()
    p.reset(seed=0)
    with pytest.raises(ValueError):
        p.step({ag: bad for ag in p.agents})


def test_chair_anytime__dict_observation_carries_the_mask():
    env = gymnasium.make(ANYTIME, dict_observation=True)
    obs, info = env.reset(seed=2)
    assert obs in env.observation_space
    assert np.array_equal(obs["action_mask"], info["action_mask"])
    a = alg1_policy(obs["observation"], obs["action_mask"])
    assert obs["action_mask"][a] == 1 and a != 0


def _play_assembly(e, policy, seed):
    """Every agent steps once per cycle; the holder's action is played, the others pass (their
    mask offers regrasp only, so a mask-respecting policy never pays the penalty)."""
    e.reset(seed=seed)
    ret, last = 0.0, {}
    for agent in e.agent_iter():
        obs, r, term, trunc, info = e.last()
        ret += r if agent == e.possible_agents[0] else 0.0
        last = info
        if not (term or trunc):
            holder = agent == e.possible_agents[e.unwrapped.core.holder()]
            assert obs["observation"][0] == holder
            if not holder:
                assert obs["action_mask"].tolist() == [1] + [0] * (len(obs["action_mask"]) - 1)
        e.step(None if term or trunc else policy(obs["observation"], obs["action_mask"]))
    assert last["reward_invalid"] == 0.0
    return ret, last


def _cycle(e, holder_action, others=0):
    """One cycle of the AEC form: the holder plays ``holder_action``, the others ``others``;
    returns the holder."""
    holder = e.possible_agents[e.core.holder()]
    for _ in e.possible_agents:
        e.step(holder_action if e.agent_selection == holder else others)
    return holder


def test_chair_assembly__always_regrasp_keeps_the_all_regrasps_plan():
    e = chair_assembly_v0.env()
    ret, info = _play_assembly(e, always_regrasp_policy, 9)
    csp = load_problem("chair").csp
    first = solve_groups(csp, rng=np.random.default_rng(info["plan_seed"]))
    assert info["regrasps"] == regrasp_count(csp, first.assignment)
    assert info["total_work"] == first.stats.work
    assert ret == pytest.approx(-(info["regrasps"] + 1e-3 * first.stats.work))


def test_chair_assembly__reward_terms_add_up_and_plans_satisfy_honoured_transfers():
    csp = load_problem("chair").csp
    for policy in (always_transfer_policy, RandomPolicy(1)):
        e = chair_assembly_v0.raw_env(regrasp_weight=3.0, planning_weight=0.002)
        e.reset(seed=5)
        total = 0.0
        while not all(e.terminations.values()):
            holder = e.possible_agents[e.core.holder()]
            obs = e.observe(holder)
            agent = _cycle(e, policy(obs["observation"], obs["action_mask"]))
            info = e.infos[agent]
            assert e.rewards[agent] == sum(info[t] for t in TERMS)
            assert violated_constraints(csp, e.core.plan, e.core.imposed) == []
            total += e.rewards[agent]
        assert len(e.core.decided) == len(csp.transfers)
        assert total == pytest.approx(-(3.0 * e.core.regrasps() + 0.002 * e.core.total.work))
        assert e.core.regrasps() == regrasp_count(csp, e.core.plan)


def test_chair_assembly__masked_actions_raise_or_cost_the_penalty():
    e = chair_assembly_v0.raw_env(masked_action="raise")
    e.reset(seed=0)
    mask = e.observe(e.agent_selection)["action_mask"]
    masked = int(np.flatnonzero(mask == 0)[0])  # the first transfer has one alternative
    with pytest.raises(InvalidActionError):
        e.step(masked)
    p = chair_assembly_v0.raw_env(masked_action="penalty", invalid_weight=0.25)
    p.reset(seed=0)
    agent = _cycle(p, masked)
    assert p.infos[agent]["reward_invalid"] == -0.25 and p.infos[agent]["choice"] == "regrasp"
    other = next(a for a in p.agents if a != p.possible_agents[p.core.holder()])
    assert p.observe(other)["action_mask"].tolist() == [1, 0, 0, 0]
    _cycle(p, 0, others=1)  # a non-holder's masked action costs the penalty too
    assert p.infos[agent]["reward_invalid"] == -0.25 * (len(p.possible_agents) - 1)


def test_chair_assembly__a_non_holder_cannot_play_a_masked_action_in_raise_mode():
    e = chair_assembly_v0.raw_env(masked_action="raise")
    e.reset(seed=0)
    holder = e.possible_agents[e.core.holder()]
    if e.agent_selection == holder:
        e.step(0)
    with pytest.raises(InvalidActionError, match="does not hold the assembly"):
        e.step(1)


def test_chair_assembly__default_masked_action_is_the_penalty():
    """Issue 15: PettingZoo's parallel_seed_test samples without masks; by default a masked
    action costs invalid_weight instead of raising."""
    e = chair_assembly_v0.raw_env()
    e.reset(seed=0)
    holder = e.possible_agents[e.core.holder()]
    agent = _cycle(e, int(np.flatnonzero(e.observe(holder)["action_mask"] == 0)[0]))
    assert e.infos[agent]["reward_invalid"] == -0.1 and e.infos[agent]["choice"] == "regrasp"


@pytest.mark.parametrize("bad", [2**70, -2**70, np.uint64(2**64 - 1)])
def test_chair_envs__huge_integers_are_value_errors(bad):
    g = gymnasium.make(ANYTIME).unwrapped
    g.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        g.step(bad)
    a = chair_assembly_v0.env()
    a.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        a.step(bad)


def test_chair_assembly__deterministic_and_seed_dependent():
    a = _play_assembly(chair_assembly_v0.env(), RandomPolicy(0), 3)
    b = _play_assembly(chair_assembly_v0.env(), RandomPolicy(0), 3)
    c = _play_assembly(chair_assembly_v0.env(), RandomPolicy(0), 4)
    assert a == b and a[1]["plan_seed"] != c[1]["plan_seed"]


def test_chair_assembly__stairs_by_constructor_argument():
    e = chair_assembly_v0.env(problem="stairs-4")
    ret, info = _play_assembly(e, always_transfer_policy, 0)
    assert np.isfinite(ret) and info["regrasps"] >= 0
    assert len(e.possible_agents) == 4


def test_make_policy__names():
    assert make_policy("alg1") is alg1_policy
    with pytest.raises(ValueError):
        make_policy("nope")


def test_chair_anytime__maskable_ppo_trains_saves_and_reloads(tmp_path):
    sb3_contrib = pytest.importorskip("sb3_contrib")
    from assemblyzoo.training.sb3_files import silent_logger

    env = gymnasium.make(ANYTIME)
    model = sb3_contrib.MaskablePPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1,
                                    seed=0, verbose=0)
    silent_logger(model).learn(total_timesteps=256)  # no SB3-<date> folder in /tmp
    path = tmp_path / "chair_anytime_ppo.zip"
    model.save(path)
    loaded = sb3_contrib.MaskablePPO.load(path)
    obs, _ = env.reset(seed=1)
    masks = env.unwrapped.action_masks()
    a1, _ = model.predict(obs, action_masks=masks, deterministic=True)
    a2, _ = loaded.predict(obs, action_masks=masks, deterministic=True)
    assert int(a1) == int(a2) and masks[int(a1)]


def test_chair_anytime__baseline_action_is_alg1_policy():
    env = gymnasium.make(ANYTIME).unwrapped
    obs, info = env.reset(seed=6)
    done = False
    while not done:
        a = env.baseline_action()
        assert a == alg1_policy(obs, info["action_mask"])
        obs, _, term, trunc, info = env.step(a)
        done = term or trunc
