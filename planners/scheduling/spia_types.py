"""The plain data of seed B Algorithm 2 (``spia.py``): a tool-typed leftover case, the
auction's counters and its result (§5.3-5.4.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.city_set import CitySet
from assemblyzoo.planners.scheduling.timeline import Timeline

__all__ = ["SpiaProblem", "SpiaResult", "SpiaStats"]


@dataclass(frozen=True, slots=True)
class SpiaProblem:
    """A tool-typed leftover case as plain arrays (seed B §5.3): its n tasks are the cities."""

    cities: CitySet  # the n tasks, each with its one tool (§5.5.1)
    ability: NDArray[np.bool_]  # (R, n)
    current_tool: NDArray[np.int64]  # (R,)
    t0: float  # s, start of the leftover stage
    threshold: float  # rho * d_ee (ft)
    tool_change_time: float = 420.0

    @property
    def n_robots(self) -> int:
        return self.ability.shape[0]

    @property
    def overlap(self) -> NDArray[np.int64]:
        """(n,) number of robots that reach each task (its reach overlap)."""
        return self.ability.sum(axis=0)


@dataclass(slots=True)
class SpiaStats:
    rounds: int = 0  # bidding rounds (lines 9-33)
    initialised: int = 0  # initial current layers set (lines 6-7)
    purchases: int = 0
    waits: int = 0
    jumps: int = 0
    bids_evaluated: int = 0


@dataclass(frozen=True, slots=True)
class SpiaResult:
    """Per robot timelines (task ids index the problem's tasks) and counts."""

    timelines: tuple[Timeline, ...]
    tool_changes: NDArray[np.int64]  # (R,)
    jumps: NDArray[np.int64]  # (R,) layer jumps (the initial layer is not a jump)
    makespan: NDArray[np.float64]  # (R,) s, from t0
    stats: SpiaStats
    complete: bool  # every task scheduled
