"""Leftover cities as the schedulers see them: one set of arrays (seed B §3.3).

A city is a group of adjacent leftover holes scheduled as one unit (seed B §3.3, §6.2.1: the
holes skipped in one failure, split per rib or spar; docs/wing-cell.md#cities). Every leftover
scheduler reads the same five arrays of it: its service time, its centroid, its hole extent
(§3.3.3: separation is measured between the cities' extents, radius 0 for a single hole) and
its one tool (§5.5.1: a city needs one tool). ``CitySet`` holds them once; the market of
Alg. 1 (``market.Market``), the SPIA case of Alg. 2 (``spia_types.SpiaProblem``) and the wing's
cities (envs/wing/cities.py, which adds the hole indices and the owners) each hold a
``CitySet`` rather than copies of its arrays.

The Ch. 3 schedulers have no tools (seed B Ch. 3); they ignore ``tool``, and ``CitySet.of``
builds a set with every city on tool 0 for callers that have none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["CitySet"]

_FIELDS = ("service_time", "x", "y", "radius", "tool")


@dataclass(frozen=True, slots=True)
class CitySet:
    """Leftover cities as arrays (seed B §3.3); index c is the same city in every array.

    Invariant: the five arrays are 1-D and of one length n_c (checked on construction).
    """

    service_time: NDArray[np.float64]  # (n_c,) s, the city's holes together
    x: NDArray[np.float64]  # (n_c,) ft, centroid
    y: NDArray[np.float64]  # (n_c,) ft, centroid
    radius: NDArray[np.float64]  # (n_c,) ft, hole extent: largest centroid-to-hole (§3.3.3)
    tool: NDArray[np.int64]  # (n_c,) the one tool of each city (seed B §5.5.1)

    def __post_init__(self) -> None:
        n = len(self.service_time)
        for name in _FIELDS:
            shape = np.shape(getattr(self, name))
            if shape != (n,):
                raise ValueError(f"CitySet.{name} has shape {shape}; every field must be 1-D "
                                 f"of the same length as service_time, ({n},)")

    def __len__(self) -> int:
        return len(self.service_time)

    @classmethod
    def of(cls, service_time: ArrayLike, x: ArrayLike, y: ArrayLike, radius: ArrayLike,
           tool: ArrayLike | None = None) -> CitySet:
        """Cities from array-likes (float64, tool int64); ``tool`` None: every city on tool 0,
        for callers without tools (the Ch. 3 schedulers, tests)."""
        t = np.asarray(service_time, dtype=np.float64).reshape(-1)
        tools = np.zeros(len(t), np.int64) if tool is None else np.asarray(tool, np.int64)
        return cls(t, np.asarray(x, dtype=np.float64).reshape(-1),
                   np.asarray(y, dtype=np.float64).reshape(-1),
                   np.asarray(radius, dtype=np.float64).reshape(-1), tools.reshape(-1))

    def take(self, index: ArrayLike) -> CitySet:
        """The cities ``index`` (ints or a boolean mask), in that order."""
        i = np.asarray(index)
        return CitySet(self.service_time[i], self.x[i], self.y[i], self.radius[i], self.tool[i])
