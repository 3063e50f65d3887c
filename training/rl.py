"""RL on the Gymnasium and PettingZoo envs with stable-baselines3 / sb3-contrib (extra ``[rl]``).

CleanRL-style: one ``RLArgs`` dataclass, seeding once at the top, a run name with env id, seed
and time; the model is saved with its evaluation on held-out episodes against the SBS and VBS
heuristics (``WingHeuristic-v0``) or the env's baseline policy.

A PettingZoo env (a module of ``PETTINGZOO_ENVS``, named with or without the
``assemblyzoo.envs.`` prefix) is trained with parameter sharing: its parallel form goes through
:class:`~assemblyzoo.training.pz_vec.PettingZooVecEnv` (one VecEnv slot per agent, action masks
kept for MaskablePPO), and the shared policy is evaluated against the env's baselines
(``PZ_BASELINES``) on the same held-out seeds.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

ALGOS = ("ppo", "maskable_ppo", "dqn")
#: PettingZoo env -> the baseline policies (training/env_policies.py) its model is compared with
PZ_BASELINES: dict[str, tuple[str, ...]] = {
    "wing_auction_v0": ("sbs", "random"),
    "chair_assembly_v0": ("fixed:0", "random"),
    "wing_mobility_v0": ("random",),
}
#: constructor arguments of a masked PettingZoo env for the algorithms that ignore masks
UNMASKED_KWARGS: dict[str, dict[str, Any]] = {
    "chair_assembly_v0": {"masked_action": "penalty"},
    "wing_mobility_v0": {"masked_action": "penalty"},
}


@dataclass(frozen=True)
class RLArgs:
    env: str = "assemblyzoo/WingHeuristic-v0"
    """Gymnasium env id, or a PettingZoo module (wing_auction_v0, assemblyzoo.envs.<name>)"""
    algo: str = "maskable_ppo"
    """ppo | maskable_ppo | dqn"""
    steps: int = 2048
    """environment steps to train for"""
    seed: int = 0
    """seed of the model and of the training episodes"""
    out: str = "runs/rl"
    """folder for the model (model.zip) and its evaluation (evaluation.json)"""
    eval_episodes: int = 100
    """held-out evaluation episodes (seeds 10**6 + seed + i, never seen in training)"""
    n_steps: int = 256
    """PPO rollout length"""


def _make(env_id: str, masked: bool) -> Any:
    import gymnasium

    import assemblyzoo.envs  # noqa: F401

    env = gymnasium.make(env_id)
    if masked:
        from sb3_contrib.common.wrappers import ActionMasker

        env = ActionMasker(env, lambda e: e.unwrapped.action_masks())  # type: ignore[attr-defined]
    return env


def pettingzoo_name(env_id: str) -> str | None:
    """The short name (``wing_auction_v0``) if ``env_id`` is a registered PettingZoo module,
    with or without the ``assemblyzoo.envs.`` prefix; None otherwise (a Gymnasium id)."""
    from assemblyzoo.envs.registration import PETTINGZOO_ENVS

    short = env_id.removeprefix("assemblyzoo.envs.")
    return short if f"assemblyzoo.envs.{short}" in PETTINGZOO_ENVS else None


def pz_env_kwargs(name: str, masked: bool) -> dict[str, Any]:
    """Constructor arguments of PettingZoo env ``name`` for training and evaluation."""
    return {} if masked else dict(UNMASKED_KWARGS.get(name, {}))


def make_pz_vec_env(name: str, masked: bool, seed: int) -> Any:
    """The parallel form of PettingZoo env ``name`` as a parameter-sharing VecEnv."""
    import importlib

    from assemblyzoo.training.pz_vec import PettingZooVecEnv

    module = importlib.import_module(f"assemblyzoo.envs.{name}")
    return PettingZooVecEnv(module.parallel_env(**pz_env_kwargs(name, masked)), seed=seed)


def _origin(args: RLArgs, env: Any) -> Any:
    """The model's origin (``training/sb3_files.py``): the env's profile (None off the wing)
    and the training seed; its episodes are fresh draws, so no named cases."""
    from assemblyzoo.policies.origin import MOCK_RUNG, PolicyOrigin
    from assemblyzoo.provenance import provenance

    unwrapped = env.unwrapped if hasattr(env, "unwrapped") else None
    profile = getattr(unwrapped, "profile", None)
    if profile is None and pettingzoo_name(args.env) is not None:
        import importlib

        name = pettingzoo_name(args.env)
        profile = getattr(importlib.import_module(f"assemblyzoo.envs.{name}").parallel_env(),
                          "profile", None)
    return PolicyOrigin(profile, MOCK_RUNG if profile else None, args.seed,
                        package=provenance())


def train(args: RLArgs) -> dict[str, Any]:
    """Train, save and evaluate; returns the evaluation written to evaluation.json. The
    model zip carries its origin (``training/sb3_files.write_origin``)."""
    from assemblyzoo.training.sb3_files import silent_logger, write_origin

    if args.algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {args.algo!r}")
    if args.steps < 1:
        raise ValueError(f"steps must be >= 1, got {args.steps}")
    import torch
    from stable_baselines3 import DQN, PPO

    torch.manual_seed(args.seed)
    masked = args.algo == "maskable_ppo"
    pz = pettingzoo_name(args.env)
    n_envs = 1
    if pz is None:
        env = _make(args.env, masked)
        env.reset(seed=args.seed)
    else:
        from stable_baselines3.common.vec_env import VecMonitor

        env = VecMonitor(make_pz_vec_env(pz, masked, args.seed))
        n_envs = env.num_envs
    kw: dict[str, Any] = {"seed": args.seed, "verbose": 0, "device": "cpu"}
    model: Any
    if args.algo == "dqn":
        model = DQN("MlpPolicy", env, learning_starts=min(100, args.steps), **kw)
    else:
        n = max(8, min(args.n_steps, -(-args.steps // n_envs)))
        batch = max(4, n * n_envs // 4)
        if masked:
            from sb3_contrib import MaskablePPO

            model = MaskablePPO("MlpPolicy", env, n_steps=n, batch_size=batch, **kw)
        else:
            model = PPO("MlpPolicy", env, n_steps=n, batch_size=batch, **kw)
    t0 = time.perf_counter()
    silent_logger(model).learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    write_origin(out / "model.zip", pz or args.env, _origin(args, env))
    evaluation = (evaluate_model(model, args, masked) if pz is None
                  else evaluate_pz_model(model, args, masked, pz))
    evaluation.update(args=asdict(args), train_seconds=train_s,
                      run_name=f"{args.env.replace('/', '_')}__{args.algo}__{args.seed}__"
                               f"{int(time.time())}")
    from assemblyzoo.jsonio import write_json_file
    from assemblyzoo.provenance import stamp

    write_json_file(out / "evaluation.json", stamp(evaluation))
    return evaluation


def evaluate_model(model: Any, args: RLArgs, masked: bool) -> dict[str, Any]:
    """Mean reward of the model's greedy actions on held-out episodes; for WingHeuristic-v0
    also the SBS (``training/single_best.py``: the default training cases of the env's
    profile, never these episodes), VBS and the closed gap."""
    import gymnasium

    import assemblyzoo.envs  # noqa: F401

    wing = args.env == "assemblyzoo/WingHeuristic-v0"
    env = gymnasium.make(args.env, **({"all_efficiencies": True} if wing else {}))
    chosen, table = [], []
    for i in range(args.eval_episodes):
        obs, _ = env.reset(seed=10**6 + args.seed + i)
        masks = getattr(env.unwrapped, "action_masks", None)
        kw = {"action_masks": masks()} if masked and masks is not None else {}
        action, _ = model.predict(obs, deterministic=True, **kw)
        _, r, _, _, info = env.step(int(action))
        chosen.append(float(r))
        if wing:
            table.append(info["efficiencies"])
    result: dict[str, Any] = {"episodes": args.eval_episodes, "model_mean": float(np.mean(chosen))}
    if wing:
        from assemblyzoo.training.single_best import single_best

        eff = np.array(table)
        best = single_best(str(getattr(env.unwrapped, "profile", "ch5-1")))
        sbs = best.heuristic
        vbs = float(eff.max(axis=1).mean())
        sbs_mean = float(eff[:, sbs].mean())
        result.update(sbs_heuristic=sbs, sbs=best.to_dict(), sbs_mean=sbs_mean, vbs_mean=vbs,
                      closed_gap=(result["model_mean"] - sbs_mean) / (vbs - sbs_mean)
                      if vbs > sbs_mean else 0.0)
    return result


def evaluate_pz_model(model: Any, args: RLArgs, masked: bool, name: str) -> dict[str, Any]:
    """Mean episode return of the shared policy's greedy actions (every agent acting through
    the one model, with its mask) on the parallel env, episodes seeded ``10**6 + seed + i``;
    and the env's baselines (``PZ_BASELINES``) through :func:`evaluate` on the same seeds."""
    import importlib

    from assemblyzoo.training.env_policies import make_policy
    from assemblyzoo.training.evaluate import _quality, evaluate

    kwargs = pz_env_kwargs(name, masked)
    env = importlib.import_module(f"assemblyzoo.envs.{name}").parallel_env(**kwargs)
    first = 10**6 + args.seed
    returns, quality = [], []
    for i in range(args.eval_episodes):
        obs, _ = env.reset(seed=first + i)
        totals = dict.fromkeys(env.agents, 0.0)
        last: dict[str, Any] = {}
        while env.agents:
            agents = list(env.agents)
            batch = np.stack([obs[a]["observation"] for a in agents])
            kw = ({"action_masks": np.stack([np.asarray(obs[a]["action_mask"], bool)
                                             for a in agents])} if masked else {})
            actions, _ = model.predict(batch, deterministic=True, **kw)
            obs, rewards, _, _, infos = env.step(
                {a: int(act) for a, act in zip(agents, actions, strict=True)})
            for a in agents:
                totals[a] = totals.get(a, 0.0) + float(rewards.get(a, 0.0))
            last = infos.get(agents[0], last) or last
        returns.append(float(np.mean(list(totals.values()))) if totals else 0.0)
        quality.append(_quality(last))
    env.close()
    result: dict[str, Any] = {"episodes": args.eval_episodes, "eval_seed": first,
                              "model_mean": float(np.mean(returns))}
    keys = sorted({k for q in quality for k in q})
    result.update({f"model_mean_{k}": float(np.mean([q[k] for q in quality if k in q]))
                   for k in keys})
    baselines: dict[str, Any] = {}
    for policy in PZ_BASELINES.get(name, ("random",)):
        r = evaluate(name, make_policy(policy, seed=args.seed), args.eval_episodes, first,
                     env_kwargs=kwargs)
        baselines[policy] = {k: v for k, v in r.items() if k.startswith("mean_")}
        result[f"{policy.replace(':', '_')}_mean"] = r["mean_return"]
    result["baselines"] = baselines
    if name == "wing_auction_v0":
        from assemblyzoo.training.single_best import single_best

        best = single_best(str(kwargs.get("profile", "ch5-1")))
        result["sbs_heuristic"], result["sbs"] = best.heuristic, best.to_dict()
    return result
