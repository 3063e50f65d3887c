"""Robot failure profiles and their seeded sampler (seed B Tables 3.1, 4.1 and 5.1).

Per robot, the first occurrence, the recurrence and the repair time are normal draws from the
robot's profile (seed B §3.4.1). DECISIONS (docs/wing-cell.md#failures): the first occurrence and
the recurrence are drawn once per robot and the repair time once per failure ("duration was
randomized for each failure"); recurrence counts working time after the previous repair; every draw
is clipped at 60 s. Profile set ``ch4-k`` assigns each robot a profile drawn uniformly from Profiles
1..k of Table 4.1 (seed B §4.3.1); ``ch5-1`` / ``ch5-2`` are Table 5.1's two profiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.envs.wing.types import FailureInstance

MIN_DRAW = 60.0  # s, every draw is clipped here (docs/wing-cell.md#failures)


@dataclass(frozen=True, slots=True)
class FailureProfile:
    """Normal (mu, sigma) pairs in seconds."""

    first: tuple[float, float]
    recurrence: tuple[float, float]
    repair: tuple[float, float]


#: Table 4.1 (Profile 1 is Table 3.1).
CH4_PROFILES: tuple[FailureProfile, ...] = (
    FailureProfile((5073, 1602), (6942, 1068), (480, 80)),
    FailureProfile((4532, 1704), (6311, 1185), (535, 92)),
    FailureProfile((3991, 1806), (5680, 1302), (590, 104)),
    FailureProfile((3450, 1908), (5049, 1419), (645, 116)),
    FailureProfile((2909, 2010), (4418, 1536), (700, 128)),
)
#: Table 5.1.
CH5_PROFILES: tuple[FailureProfile, ...] = (
    FailureProfile((4123, 1643), (5498, 1205), (696, 214)),
    FailureProfile((3480, 2008), (4640, 1472), (803, 268)),
)
PROFILE_SETS: tuple[str, ...] = (
    tuple(f"ch4-{k}" for k in range(1, 6)) + CH5_PROFILE_NAMES
)


def profiles_of(profile_set: str) -> tuple[tuple[FailureProfile, ...], bool]:
    """(candidate profiles, mixed): ``mixed`` means each robot draws one of them uniformly."""
    if profile_set.startswith("ch4-") and profile_set in PROFILE_SETS:
        k = int(profile_set[4:])
        return CH4_PROFILES[:k], k > 1
    if profile_set in CH5_PROFILE_NAMES:
        return (CH5_PROFILES[int(profile_set[4:]) - 1],), False
    raise ValueError(f"unknown failure profile {profile_set!r}; choose one of {PROFILE_SETS}")


def _draw(rng: np.random.Generator, mu_sigma: tuple[float, float], size: int | None = None
          ) -> np.ndarray:
    return np.maximum(rng.normal(mu_sigma[0], mu_sigma[1], size), MIN_DRAW)


def sample_failures(profile_set: str, n_robots: int, rng: np.random.Generator,
                    max_failures: int = 16) -> FailureInstance:
    """One failure instance: per robot its profile, first occurrence, recurrence, repairs.

    ``max_failures`` repair times are drawn per robot (more than any nominal stage uses), so
    the instance does not depend on how long the schedule turns out to be.
    """
    candidates, mixed = profiles_of(profile_set)
    first, recur, repairs, chosen = [], [], [], []
    for _ in range(n_robots):
        p_idx = int(rng.integers(len(candidates))) if mixed else 0
        prof = candidates[p_idx]
        first.append(float(_draw(rng, prof.first)))
        recur.append(float(_draw(rng, prof.recurrence)))
        repairs.append(_draw(rng, prof.repair, max_failures))
        chosen.append(p_idx + 1)
    return FailureInstance(tuple(first), tuple(recur), tuple(repairs), tuple(chosen))
