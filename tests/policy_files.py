"""Policy files for the CLI contract's bad inputs (tests/test_cli_contract.py, issue 26 B):
setups that write a small per-decision policy file, whole or broken."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest


def per_decision_doc(profile: str | None = None) -> dict:
    """A two-tree per-decision policy fitted on random rows; ``profile``: its origin's."""
    from assemblyzoo.policies.origin import PolicyOrigin
    from assemblyzoo.policies.per_decision import MODEL_FEATURES, PerDecisionPolicy
    from assemblyzoo.policies.single_best import SingleBest

    rng = np.random.default_rng(0)
    policy = PerDecisionPolicy(n_estimators=2).fit(rng.random((20, len(MODEL_FEATURES))),
                                                   rng.random(20))
    if profile is not None:
        eff = rng.random((3, 32))
        policy.origin = PolicyOrigin(profile, "S", 0, 200, 3, SingleBest.of(eff, profile, 0,
                                                                              200))
    return policy.to_dict()


def per_decision_file(name: str, profile: str | None = None, bad_child: bool = False
                      ) -> Callable[[Path, pytest.MonkeyPatch], None]:
    """Write ``name``: a per-decision policy (trained on ``profile`` cases), with its first
    inner node's left child out of range when ``bad_child`` (an IndexError mid-run before
    issue 26)."""
    def setup(tmp: Path, _: pytest.MonkeyPatch) -> None:
        doc = per_decision_doc(profile)
        if bad_child:
            tree = doc["trees"][0]
            inner = next(i for i, c in enumerate(tree["left"]) if c >= 0)
            tree["left"][inner] = len(tree["left"]) + 7
        (tmp / name).write_text(json.dumps(doc))
    return setup


def env_and_alone(policy: object, path: Path, seed: int = 5) -> tuple[Any, float, float]:
    """Save ``policy`` to ``path`` and play the file through ``evaluate --policy``'s policy on
    ``wing_auction_v0`` (reset with ``seed``): the policy as loaded, the episode's final
    efficiency, and the efficiency the policy reaches on the same case by itself."""
    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3
    from assemblyzoo.training.env_policies import make_policy

    policy.save(path)  # type: ignore[attr-defined]
    act = make_policy(str(path))
    env = wing_auction_v0.env()
    env.reset(seed=seed)
    case = env.unwrapped.core.case
    final = None
    for _agent in env.agent_iter():
        _obs, r, term, trunc, _info = env.last()
        if term or trunc:
            final = r if final is None else final
            env.step(None)
        else:
            env.step(act(env.unwrapped, _obs))
    alone, _ = policy.play(case.problem)  # type: ignore[attr-defined]
    return act, final, efficiency_eq_5_3(case, alone.makespan, alone.tool_changes)
