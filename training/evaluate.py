"""Evaluate a policy on any registered env: mean return, the env's own quality measure
(efficiency or regrasps, from ``info``) and steps per second.

The policy is checked against the env before the first episode
(:func:`assemblyzoo.training.env_policies.check_policy`): one that means nothing there is a
``UsageError`` naming the policy, the env and what is valid there, never a crash mid-run; so is
a policy file trained on other cases (``check_origin``: another profile or size rung) unless
``allow_mismatch``. With ``case_seeds`` the episodes play those failure instances, one each, in
order (the wing envs' ``reset(options={"case_seed": S})``): case c of dataset seed s is
``spia_dataset.case_seed(s, c)``, so a policy scores here what ``bench per-decision`` and a
dataset give it on the same cases.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.errors import UsageError
from assemblyzoo.training.env_policies import EnvPolicy, Policy, check_origin, check_policy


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


def play_episode(env: Any, kind: str, policy: Policy, seed: int,
                 options: dict[str, Any] | None = None) -> Episode:
    """Reset ``env`` (made by :func:`make_env`) with ``seed`` (and ``options``) and play one
    episode."""
    if kind == "gym":
        obs, info = env.reset(seed=seed, options=options)
        done, total, steps = False, 0.0, 0
        while not done:
            obs, r, term, trunc, info = env.step(policy(env.unwrapped, obs))
            total += float(r)
            steps += 1
            done = term or trunc
        return Episode(total, _quality(info), steps)
    env.reset(seed=seed, options=options)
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
             env_kwargs: dict[str, Any] | None = None, case_seeds: Sequence[int] | None = None,
             allow_mismatch: bool = False) -> dict[str, Any]:
    """Run ``episodes`` episodes seeded ``seed, seed + 1, ...`` (with ``case_seeds``: one per
    seed, on that failure instance; ``episodes`` is then their number).

    The policy is checked against the env first (``UsageError`` if it cannot drive it, or was
    trained on other cases and ``allow_mismatch`` is off). One untimed warm-up reset (seed
    ``seed + episodes``) comes next, so that one-off costs (numba caches, the cell's nominal
    plan) do not count in ``steps_per_second``. ``warnings`` lists what the origin check
    let pass; ``policy_info`` what the policy plays (the SBS record, a file's origin).
    """
    if case_seeds is not None:
        episodes = len(case_seeds)
    if episodes < 1:
        raise UsageError(f"episodes must be >= 1, got {episodes}")
    env, kind = make_env(env_id, **(env_kwargs or {}))
    check_policy(policy, env_id, env.unwrapped)
    warnings = check_origin(policy, env_id, env.unwrapped, allow_mismatch)
    env.reset(seed=seed + episodes)
    played = []
    t0 = time.perf_counter()
    for ep in range(episodes):
        options = None if case_seeds is None else {"case_seed": int(case_seeds[ep])}
        played.append(play_episode(env, kind, policy, seed + ep, options))
    seconds = time.perf_counter() - t0
    env.close()
    return {**_summary(env_id, episodes, seed, played, seconds),
            **_named_cases(case_seeds, played), **_policy_info(policy), "warnings": warnings}


def _named_cases(case_seeds: Sequence[int] | None, played: list[Episode]) -> dict[str, Any]:
    """The case seeds and each one's eq. 5.3 efficiency (None where the env gives none)."""
    if case_seeds is None:
        return {}
    return {"case_seeds": [int(s) for s in case_seeds],
            "efficiency_per_case": [e.quality.get("efficiency") for e in played]}


def _policy_info(policy: Policy) -> dict[str, Any]:
    """What a named policy plays: ``policy_info`` (sbs: its record and note) and a policy
    file's ``policy_origin`` (its ``training`` object; null when the file does not say)."""
    if not isinstance(policy, EnvPolicy):
        return {}
    out: dict[str, Any] = {}
    if policy.info is not None and policy.info():
        out["policy_info"] = policy.info()
    if policy.is_file:
        out["policy_origin"] = None if policy.origin is None else {
            **policy.origin.training_dict(), "assemblyzoo": policy.origin.package}
    return out


def _summary(env_id: str, episodes: int, seed: int, played: list[Episode], seconds: float
             ) -> dict[str, Any]:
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
