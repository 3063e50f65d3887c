"""Baseline policies for every environment (issue: environments, item 6).

A policy maps (env, observation) to an action. ``fixed:K`` always picks heuristic K; ``sbs``
picks the single best heuristic, measured on its own generated training cases (never the
evaluation episodes); ``random`` picks uniformly among the unmasked actions with its own
seeded generator; ``alg1`` (chair envs) follows seed A Algorithm 1's own ordering where the env
offers it as ``baseline_action``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np

Policy = Callable[[Any, Any], Any]


def _mask(obs: Any, env: Any) -> np.ndarray | None:
    if isinstance(obs, dict) and "action_mask" in obs:
        return np.asarray(obs["action_mask"], dtype=bool)
    masks = getattr(env, "action_masks", None)
    return None if masks is None else np.asarray(masks(), dtype=bool)


@functools.cache
def single_best_heuristic(profile: str = "ch5-1", cases: int = 40, seed: int = 12345) -> int:
    """SBS: the heuristic with the highest mean eq. 5.3 efficiency over ``cases`` training
    cases generated from ``seed`` (disjoint from evaluation seeds by construction)."""
    from assemblyzoo.training.datasets.spia_dataset import generate

    frame = generate(profile, cases, seed)
    means = frame[[f"eff_{k:02d}" for k in range(32)]].to_numpy().mean(axis=0)
    return int(np.argmax(means))


def make_policy(name: str, seed: int = 0, profile: str = "ch5-1") -> Policy:
    """The policy called ``name`` (``fixed:K``, ``sbs``, ``random``, ``alg1``)."""
    if name.startswith("fixed:"):
        k = int(name.split(":", 1)[1])
        if not 0 <= k < 32:
            raise ValueError(f"fixed heuristic must be in 0..31, got {k}")
        return lambda env, obs: k
    if name == "sbs":
        k = single_best_heuristic(profile)
        return lambda env, obs: k
    if name == "random":
        rng = np.random.default_rng(seed)

        def random_policy(env: Any, obs: Any) -> int:
            mask = _mask(obs, env)
            if mask is None:
                return int(rng.integers(env.action_space.n))
            return int(rng.choice(np.flatnonzero(mask)))

        return random_policy
    if name == "alg1":
        def alg1(env: Any, obs: Any) -> Any:
            base = getattr(env, "baseline_action", None)
            if base is None:
                raise ValueError("policy alg1 needs an env with baseline_action() (chair envs)")
            return base()

        return alg1
    if name.endswith(".json"):
        return policy_file(name)
    if name.endswith(".zip"):
        return sb3_file(name)
    raise ValueError(f"unknown policy {name!r}: use fixed:K, sbs, random, alg1, a policy "
                     f"file (.json: `train selector` or `train per-decision`) or an SB3 "
                     f"model (.zip: `train rl`)")


def policy_file(path: str) -> Policy:
    """A JSON policy file, by its ``format``: a selector (``train selector``) on
    WingHeuristic-v0, or a per-decision policy (``train per-decision``) on wing_auction_v0."""
    import json
    from pathlib import Path

    if not Path(path).is_file():
        raise ValueError(f"policy file {path} does not exist")
    try:
        fmt = json.loads(Path(path).read_text()).get("format")
    except (json.JSONDecodeError, AttributeError, UnicodeDecodeError) as exc:
        raise ValueError(f"policy file {path} is not a JSON object ({exc})") from None
    if fmt == "assemblyzoo-selector-policy":
        return selector_file(path)
    return per_decision_file(path)


def selector_file(path: str) -> Policy:
    """A selector policy file on WingHeuristic-v0: the heuristic it selects from the case's
    seven characteristic variables (Table 5.3), as ``train selector`` fitted it."""
    from assemblyzoo.envs.wing.features import characteristic_variables
    from assemblyzoo.policies.persistence import load_policy

    selector = load_policy(path)

    def select(env: Any, obs: Any) -> int:
        case = getattr(env, "case", None)
        if case is None or not hasattr(case, "problem") or hasattr(env, "core"):
            raise ValueError("a selector policy file drives assemblyzoo/WingHeuristic-v0 only")
        return int(selector.select(characteristic_variables(case)[None, :])[0])

    return select


def sb3_file(path: str) -> Policy:
    """An SB3 / sb3-contrib model zip (``train rl``, or the per-decision MaskablePPO of
    ``bench per-decision``): its greedy action on the observation, masked when the env
    gives a mask."""
    from pathlib import Path

    if not Path(path).is_file():
        raise ValueError(f"model file {path} does not exist")
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import DQN, PPO

    model = None
    for cls in (MaskablePPO, PPO, DQN):
        try:
            model = cls.load(path, device="cpu")
            break
        except (KeyError, ValueError, TypeError, AttributeError, RuntimeError):
            continue
    if model is None:
        raise ValueError(f"{path} is not an SB3 model this version can load")
    masked = isinstance(model, MaskablePPO)

    def act(env: Any, obs: Any) -> int:
        x = obs["observation"] if isinstance(obs, dict) else obs
        kw = {}
        mask = _mask(obs, env)
        if masked and mask is not None:
            kw["action_masks"] = mask
        action, _ = model.predict(np.asarray(x), deterministic=True, **kw)
        return int(action)

    return act


def per_decision_file(path: str) -> Policy:
    """A per-decision policy file (``assemblyzoo train per-decision``) on ``wing_auction_v0``:
    the acting robot plays the heuristic the policy picks for the auction's next decision."""
    from pathlib import Path

    from assemblyzoo.policies.per_decision import PerDecisionPolicy

    if not Path(path).is_file():
        raise ValueError(f"policy file {path} does not exist")
    policy = PerDecisionPolicy.load(path)

    def play(env: Any, obs: Any) -> int:
        core = getattr(env, "core", None)
        if core is None or not hasattr(core, "auction"):
            raise ValueError("a per-decision policy file drives wing_auction_v0 only")
        return policy.choose(core.auction)[1]

    return play
