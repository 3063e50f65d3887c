"""Frozen data of the wing cell (seed B §3.4): holes, robots, failure instances.

Units: full-scale feet and seconds, as in every planner (docs/wing-cell.md#units).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Tool table of seed B §5.5.1 (diameters in inches); a hole's ``tool`` indexes it.
TOOLS: tuple[str, ...] = ("7/16", "3/8", "5/16", "1/4")
#: Tool change time t_ts (s), seed B §5.5.1.
TOOL_CHANGE_TIME = 420.0


def _frozen(a: NDArray, dtype: type) -> NDArray:
    out: NDArray = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class Robot:
    """One IRB-120: ``side`` is ``"bottom"`` (front, y < 0) or ``"top"`` (rear)."""

    name: str
    base: tuple[float, float]  # (x, y) ft
    reach: float  # planar reach radius (ft)
    side: str
    pair: int  # 0-based index of the opposing pair, along the axial direction x


@dataclass(frozen=True, slots=True)
class WingCell:
    """A wing cell: holes with positions, service times (travel included) and tools, robots.

    Robots are ordered as seed B §3.3.2 numbers them: r_{2i-1} = r_b,i and r_{2i} = r_t,i.
    """

    hole_id: NDArray[np.int64]  # (n,) ids stable across COAs (index in the full wing)
    x: NDArray[np.float64]  # (n,) ft, span (axial) direction
    y: NDArray[np.float64]  # (n,) ft, chord direction
    service_time: NDArray[np.float64]  # (n,) s
    tool: NDArray[np.int64]  # (n,) index into TOOLS
    element: NDArray[np.int64]  # (n,) index into element_names (rib or spar bay)
    element_names: tuple[str, ...]
    robots: tuple[Robot, ...]
    d_ee: float = 2.0  # end-effector diameter (ft), seed B §3.4
    alpha: float = 1.5  # safety factor, seed B §3.4
    beta: float = 20.0  # margin weight of Alg. 1, seed B §3.4
    rho: float = 1.5  # SPIA separation factor, seed B §5.5
    name: str = "wing"
    tool_layout: str = "element"  # how ``tool`` was laid out (geometry.TOOL_LAYOUTS)

    def __post_init__(self) -> None:
        n = len(self.hole_id)
        for field, dtype in (("hole_id", np.int64), ("x", np.float64), ("y", np.float64),
                             ("service_time", np.float64), ("tool", np.int64),
                             ("element", np.int64)):
            arr = _frozen(getattr(self, field), dtype)
            if arr.shape != (n,):
                raise ValueError(f"WingCell.{field} has shape {arr.shape}, expected ({n},)")
            object.__setattr__(self, field, arr)

    @property
    def n_holes(self) -> int:
        return len(self.hole_id)

    @property
    def n_robots(self) -> int:
        return len(self.robots)

    @property
    def n_pairs(self) -> int:
        return len(self.robots) // 2

    @property
    def separation_threshold(self) -> float:
        """alpha * d_ee (ft): the minimum end-effector distance of seed B §3.2.2."""
        return self.alpha * self.d_ee

    @property
    def total_service_time(self) -> float:
        return float(self.service_time.sum())

    def ability(self) -> NDArray[np.bool_]:
        """(n_robots, n_holes): a_{k,j} = 1 where hole j lies in robot k's reach disc."""
        bases = np.array([r.base for r in self.robots])  # (R, 2)
        reach = np.array([r.reach for r in self.robots])  # (R,)
        d = np.hypot(self.x[None, :] - bases[:, :1], self.y[None, :] - bases[:, 1:])
        return d <= reach[:, None]


@dataclass(frozen=True, slots=True)
class FailureInstance:
    """Failures of each robot during the nominal stage (seed B §3.4.1).

    Robot i first fails after ``first[i]`` s, then ``recurrence[i]`` s of work after each
    return from repair; its k-th repair lasts ``repairs[i][k]`` s. ``profiles[i]`` is the
    number of the profile robot i was drawn from.
    """

    first: tuple[float, ...]
    recurrence: tuple[float, ...]
    repairs: tuple[NDArray[np.float64], ...]
    profiles: tuple[int, ...]
