"""Evaluate a policy on any registered env: mean return, the env's own quality measure
(efficiency or regrasps, from ``info``) and steps per second.

The policy is checked against the env before the first episode
(:func:`assemblyzoo.training.env_policies.check_policy`): one that means nothing there is a
``UsageError`` naming the policy, the env and what is valid there, never a crash mid-run.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.errors import UsageError
from assemblyzoo.training.env_policies import Policy, check_policy


def env_ids() -> list[str]:
    """Every registered env: the Gymnasium ids, then the PettingZoo module names."""
    from assemblyzoo.envs.registration import GYMNASIUM_ENVS, PETTINGZOO_ENVS

    return [*sorted(GYMNASIUM_ENVS), *(m.rsplit(".", 1)[-1] for m in PETTINGZOO_ENVS)]


def make_env(env_id: str, **kwargs: Any) -> tuple[Any, str]:
    """(env, kind) for a Gymnasium id or a PettingZoo module name (``kind`` gym | pz)."""
    import gymnasium

    import assemblyzoo.envs  # noqa: F401  (registers the ids)

    if env_id in gymnasium.registry:
        return gymnasium.make(env_id, **kwargs), "gym"
    name = env_id if env_id.startswith("assemblyzoo.") else f"assemblyzoo.envs.{env_id}"
    try:
        module = importlib.import_module(name)
    except ModuleNotFoundError:
        module = None
    if module is None or not hasattr(module, "env"):
        raise UsageError(f"unknown env {env_id!r}: use one of {', '.join(env_ids())}")
    return module.env(**kwargs), "pz"


def _quality(info: dict[str, Any]) -> dict[str, float]:
    out: dict[str, float] = {}
    for key in ("efficiency", "regrasps"):
        if key in info:
            out[key] = float(info[key])
    if "reward_efficiency" in info and "efficiency" not in out and info["reward_efficiency"]:
        out["efficiency"] = float(info["reward_efficiency"])
    return out


@dataclass(frozen=True, slots=True)
class Episode:
    """One played episode: its return (mean over agents for PettingZoo envs), the env's
    quality measures from the last ``info``, and the policy's steps (live agents' turns)."""

    total: float
    quality: dict[str, float]
    steps: int


def play_episode(env: Any, kind: str, policy: Policy, seed: int) -> Episode:
    """Reset ``env`` (made by :func:`make_env`) with ``seed`` and play one episode."""
    if kind == "gym":
        obs, info = env.reset(seed=seed)
        done, total, steps = False, 0.0, 0
        while not done:
            obs, r, term, trunc, info = env.step(policy(env.unwrapped, obs))
            total += float(r)
            steps += 1
            done = term or trunc
        return Episode(total, _quality(info), steps)
    env.reset(seed=seed)
    totals: dict[str, float] = {}
    last: dict[str, Any] = {}
    steps = 0
    for agent in env.agent_iter():
        obs, r, term, trunc, info = env.last()
        totals[agent] = totals.get(agent, 0.0) + float(r)
        if term or trunc:
            last = info or last
            env.step(None)
        else:
            env.step(policy(env.unwrapped, obs))
            steps += 1
    total = float(np.mean(list(totals.values()))) if totals else 0.0
    return Episode(total, _quality(last), steps)


def evaluate(env_id: str, policy: Policy, episodes: int, seed: int,
             env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run ``episodes`` episodes seeded ``seed, seed + 1, ...``.

    The policy is checked against the env first (``UsageError`` if it cannot drive it). One
    untimed warm-up reset (seed ``seed + episodes``) comes next, so that one-off costs (numba
    caches, the cell's nominal plan) do not count in ``steps_per_second``.
    """
    if episodes < 1:
        raise UsageError(f"episodes must be >= 1, got {episodes}")
    env, kind = make_env(env_id, **(env_kwargs or {}))
    check_policy(policy, env_id, env.unwrapped)
    env.reset(seed=seed + episodes)
    played = []
    t0 = time.perf_counter()
    for ep in range(episodes):
        played.append(play_episode(env, kind, policy, seed + ep))
    seconds = time.perf_counter() - t0
    env.close()
    steps = sum(e.steps for e in played)
    keys = sorted({k for e in played for k in e.quality})
    return {
        "env": env_id,
        "episodes": episodes,
        "seed": seed,
        "mean_return": float(np.mean([e.total for e in played])),
        **{f"mean_{k}": float(np.mean([e.quality[k] for e in played if k in e.quality]))
           for k in keys},
        "steps": steps,
        "steps_per_second": steps / seconds if seconds > 0 else float("inf"),
    }
