"""``assemblyzoo bench envs``: steps per second of every registered env (random policy).

Each env is timed for a fixed wall time (``seconds``, default 5 s) of whole episodes, after
one untimed warm-up episode (numba caches, the cell's nominal plan): it plays episodes seeded
``seed, seed + 1, ...`` until at least ``seconds`` have passed and at least ``min_episodes``
episodes are done, so the timed span is never shorter than one episode. Reported per env:
policy steps (live agents' turns), episodes, the timed seconds and steps per second.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

from assemblyzoo.errors import UsageError


@dataclass(frozen=True)
class EnvsBenchArgs:
    seconds: float = 5.0
    """wall time each env is timed for (s, > 0; whole episodes, so at least one episode)"""
    min_episodes: int = 1
    """episodes each env plays at least (> 0), however long they take"""
    seed: int = 0
    """seed of the first episode (then seed + 1, ...) and of the random policy"""

    def validate(self) -> EnvsBenchArgs:
        if not (isinstance(self.seconds, int | float) and math.isfinite(self.seconds)
                and self.seconds > 0):
            raise UsageError(f"seconds must be a finite number > 0, got {self.seconds!r}",
                             hint="e.g. --seconds 5")
        if isinstance(self.min_episodes, bool) or not isinstance(self.min_episodes, int) \
                or self.min_episodes < 1:
            raise UsageError(f"episodes must be an integer >= 1, got {self.min_episodes!r}",
                             hint="e.g. --episodes 1")
        return self


def time_env(env_id: str, args: EnvsBenchArgs) -> dict[str, Any]:
    """Steps, episodes, seconds and steps/s of the random policy on ``env_id``."""
    from assemblyzoo.training.env_policies import check_policy, make_policy
    from assemblyzoo.training.evaluate import make_env, play_episode

    env, kind = make_env(env_id)
    policy = make_policy("random", args.seed)
    check_policy(policy, env_id, env.unwrapped)
    play_episode(env, kind, policy, 10**9 + args.seed)  # warm-up, untimed, its own seed
    steps = episodes = 0
    t0 = time.perf_counter()
    while True:
        steps += play_episode(env, kind, policy, args.seed + episodes).steps
        episodes += 1
        seconds = time.perf_counter() - t0
        if seconds >= args.seconds and episodes >= args.min_episodes:
            break
    env.close()
    return {"steps": steps, "episodes": episodes, "seconds": seconds,
            "steps_per_second": steps / seconds if seconds > 0 else 0.0}


def run_benchmark(args: EnvsBenchArgs) -> dict[str, Any]:
    """Time every registered env (Gymnasium ids, then PettingZoo modules)."""
    from assemblyzoo.training.evaluate import env_ids

    args.validate()
    out: dict[str, Any] = {"benchmark": "envs", **asdict(args), "policy": "random",
                           "steps_per_second": {}, "steps": {}, "episodes": {},
                           "timed_seconds": {}}
    for env_id in env_ids():
        name = env_id.rsplit(".", 1)[-1]
        r = time_env(env_id, args)
        out["steps_per_second"][name] = r["steps_per_second"]
        out["steps"][name] = r["steps"]
        out["episodes"][name] = r["episodes"]
        out["timed_seconds"][name] = r["seconds"]
    return out
