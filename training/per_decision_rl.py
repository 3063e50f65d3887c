"""MaskablePPO as a per-decision SPIA policy on ``wing_auction_v0`` (issue 14 item 4b).

The four robots share one MaskablePPO policy through the PettingZoo→SB3 adapter
(``training/pz_vec.PettingZooVecEnv``, one VecEnv slot per agent). The env's observation
holds the bidder's decision (its situation and one block per heuristic id describing that
id's outcome) and the mask keeps one id per distinct outcome, so the policy chooses among the
2-3 outcomes a round really has. Episodes are drawn from the training cases only
(``wing_auction_v0(case_seeds=...)``); the reward is the shared eq. 5.3 efficiency of the
finished schedule.

Warm start (DECISION: on by default, as the issue suggests "if that helps"; the benchmark
reports both the warm-started policy before PPO and after): the actor is first fitted by
behaviour cloning to the DAgger policy's choices (``policies/per_decision.py``) on the
training cases — cross-entropy of the masked action distribution, Adam, a few epochs — then
PPO fine-tunes it with a small learning rate. Without a DAgger policy PPO starts from scratch.

Models are SB3 zip files (``model.save``), played by ``play`` on a case or by
``assemblyzoo evaluate --env wing_auction_v0 --policy PATH.zip``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class PerDecisionRLArgs:
    """Configuration of one MaskablePPO run."""

    profile: str = "ch5-1"
    """failure profile set (seed B Table 5.1)"""
    steps: int = 40_000
    """PPO timesteps (counted over the four agent slots, as SB3 counts them)"""
    seed: int = 0
    """seed of torch, of the model and of the episode draws"""
    learning_rate: float = 1e-4
    """PPO's Adam step"""
    n_steps: int = 512
    """rollout length per slot, at most: a budget of fewer than ``n_steps`` per slot shortens
    it, so that PPO runs the ``steps`` asked for (SB3 otherwise collects one whole rollout)"""
    bc_epochs: int = 30
    """behaviour-cloning epochs of the warm start (0: none)"""
    shaping_weight: float = 1.0
    """the env's potential-based shaping term with the SBS as base: each decision is
    credited with the change of the makespan (h) the SBS would finish from its state, and
    the terms add up to what the episode gains over the SBS (the optimum is unchanged)"""
    gamma: float = 1.0
    """PPO's discount (1: the shaping telescopes exactly)"""
    target_kl: float | None = 0.02
    """PPO stops an update's epochs past this KL (keeps the warm start from being undone)"""


def play(model: Any, case: Any) -> tuple[Any, list[int]]:
    """One auction on ``case`` with the model's greedy, masked choice at every decision."""
    from assemblyzoo.envs.wing.auction_core import AuctionCore
    from assemblyzoo.planners.scheduling.spia import result_of

    core = AuctionCore.for_case(case)
    choices: list[int] = []
    limit = 200 * (len(case.problem.cities) + 1)
    while not core.done and len(choices) < limit:
        j = core.bidder()
        action, _ = model.predict(core.observation(j), deterministic=True,
                                  action_masks=core.action_mask().astype(bool))
        choices.append(int(action))
        core.step(int(action))
    return result_of(core.auction), choices


def imitation_samples(policy: Any, cases: Sequence[Any]
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(observations, masks, actions) of the bidder at every decision with more than one
    outcome while ``policy`` (a ``PerDecisionPolicy``) plays each case; its choice is given
    as the env's representative id of the chosen outcome."""
    from assemblyzoo.envs.wing.auction_core import AuctionCore

    obs, masks, acts = [], [], []
    for case in cases:
        core = AuctionCore.for_case(case)
        while not core.done:
            _, k = policy.choose(core.auction)
            mask = core.action_mask()
            action = core.representative(k)
            if mask.sum() > 1:
                obs.append(core.observation(core.bidder()))
                masks.append(mask.astype(bool))
                acts.append(action)
            core.step(action)
    return np.array(obs), np.array(masks), np.array(acts)


def behaviour_cloning(model: Any, obs: np.ndarray, masks: np.ndarray, actions: np.ndarray,
                      epochs: int, seed: int, batch: int = 256) -> list[float]:
    """Fit the actor to ``actions`` (masked cross-entropy); returns the mean loss per epoch."""
    import torch

    pol = model.policy
    rng = np.random.default_rng(seed)
    opt = torch.optim.Adam(pol.parameters(), lr=1e-3)
    o = torch.as_tensor(obs, dtype=torch.float32)
    m = torch.as_tensor(masks, dtype=torch.bool)
    a = torch.as_tensor(actions, dtype=torch.int64)
    losses = []
    for _ in range(epochs):
        order, total = rng.permutation(len(o)), 0.0
        for lo in range(0, len(o), batch):
            idx = torch.as_tensor(order[lo:lo + batch])
            _, logp, _ = pol.evaluate_actions(o[idx], a[idx], action_masks=m[idx])
            loss = -logp.mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        losses.append(total / max(1, len(o)))
    return losses


def train(args: PerDecisionRLArgs, case_seeds: Sequence[int], warm_start: Any = None,
          cases: Sequence[Any] | None = None, base: int = 5) -> tuple[Any, Any, dict[str, Any]]:
    """(model, warm-started model before PPO or None, summary): MaskablePPO on
    ``wing_auction_v0`` restricted to ``case_seeds``; ``warm_start`` is a DAgger policy to
    clone first, on ``cases`` (the LeftoverCases of ``case_seeds``); ``base`` the SBS that
    defines the shaping potential."""
    import torch
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.vec_env import VecMonitor

    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.training.pz_vec import PettingZooVecEnv
    from assemblyzoo.training.sb3_files import silent_logger

    if args.steps < 0 or args.bc_epochs < 0:
        raise ValueError("steps and bc_epochs must be >= 0")
    torch.manual_seed(args.seed)
    t0 = time.perf_counter()
    env = VecMonitor(PettingZooVecEnv(
        wing_auction_v0.parallel_env(profile=args.profile, case_seeds=list(case_seeds),
                                     shaping_weight=args.shaping_weight,
                                     shaping_base=base),
        seed=args.seed))
    n_steps = max(8, min(args.n_steps, -(-args.steps // env.num_envs)))
    batch = min(256, n_steps * env.num_envs)
    model = MaskablePPO("MlpPolicy", env, n_steps=n_steps, batch_size=batch,
                        learning_rate=args.learning_rate, target_kl=args.target_kl,
                        gamma=args.gamma,
                        seed=args.seed, verbose=0, device="cpu")
    summary: dict[str, Any] = {"steps": args.steps, "warm_start": warm_start is not None}
    cloned = None
    if warm_start is not None and args.bc_epochs > 0:
        if cases is None:
            raise ValueError("a warm start needs the training cases")
        obs, masks, acts = imitation_samples(warm_start, cases)
        losses = behaviour_cloning(model, obs, masks, acts, args.bc_epochs, args.seed)
        summary.update(bc_samples=int(len(acts)), bc_loss_first=losses[0],
                       bc_loss_last=losses[-1])
        cloned = MaskablePPO("MlpPolicy", env, n_steps=n_steps, batch_size=batch,
                             seed=args.seed, device="cpu")
        cloned.policy.load_state_dict(model.policy.state_dict())
    summary["bc_seconds"] = time.perf_counter() - t0
    if args.steps > 0:
        silent_logger(model).learn(total_timesteps=args.steps)
    summary["seconds"] = time.perf_counter() - t0
    env.close()
    return model, cloned, summary
