"""Leftover cities (seed B §3.3): groups of adjacent leftover holes scheduled as one unit.

A city is the holes skipped in one failure, or a group of holes relegated from the overlap
region, split so that it stays on one rib or spar bay, needs one tool and holds at most
``max_city_holes`` holes (docs/wing-cell.md#cities; seed B reports cities of 2 to 16 holes). Its
centroid is the mean of its holes, its ``radius`` the largest centroid-to-hole distance (§3.3.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.types import WingCell


@dataclass(frozen=True, slots=True)
class Cities:
    """Leftover cities of one case; hole indices refer to the cell's hole arrays."""

    holes: tuple[NDArray[np.int64], ...]  # per city, indices into the cell's holes
    x: NDArray[np.float64]  # (n_c,) ft, centroid
    y: NDArray[np.float64]  # (n_c,) ft
    radius: NDArray[np.float64]  # (n_c,) ft, hole extent
    service_time: NDArray[np.float64]  # (n_c,) s
    tool: NDArray[np.int64]  # (n_c,) the one tool of the city's holes
    owner: NDArray[np.int64]  # (n_c,) robot of the initial leftover schedule

    def __len__(self) -> int:
        return len(self.holes)

    def ability(self, cell: WingCell) -> NDArray[np.bool_]:
        """(n_robots, n_c): robot k reaches every hole of city c."""
        hole_ability = cell.ability()
        return np.array([[hole_ability[k, h].all() for h in self.holes]
                         for k in range(cell.n_robots)], dtype=bool).reshape(cell.n_robots, -1)


def _split(run: NDArray[np.int64], element: NDArray[np.int64], tool: NDArray[np.int64],
           max_holes: int) -> list[NDArray[np.int64]]:
    """Split a run of holes where the structural element or the tool changes (a city needs
    one tool, seed B §5.5.1), then into <= max_holes."""
    if len(run) == 0:
        return []
    cuts = np.flatnonzero((element[run][1:] != element[run][:-1])
                          | (tool[run][1:] != tool[run][:-1])) + 1
    out = []
    for piece in np.split(run, cuts):
        n_chunks = -(-len(piece) // max_holes)
        out.extend(np.array_split(piece, n_chunks))
    return out


def make_cities(cell: WingCell, runs: list[tuple[int, NDArray[np.int64]]],
                max_city_holes: int = 16) -> Cities:
    """Cities from ``runs``: (owner robot, hole indices in service order) pairs."""
    holes, owner = [], []
    for robot, run in runs:
        for piece in _split(np.asarray(run, np.int64), cell.element, cell.tool,
                            max_city_holes):
            holes.append(piece)
            owner.append(robot)
    x = np.array([cell.x[h].mean() for h in holes])
    y = np.array([cell.y[h].mean() for h in holes])
    radius = np.array([np.hypot(cell.x[h] - cx, cell.y[h] - cy).max()
                       for h, cx, cy in zip(holes, x, y, strict=True)])
    return Cities(
        holes=tuple(holes),
        x=x.reshape(-1),
        y=y.reshape(-1),
        radius=radius.reshape(-1),
        service_time=np.array([cell.service_time[h].sum() for h in holes]).reshape(-1),
        tool=np.array([cell.tool[h[0]] for h in holes], dtype=np.int64).reshape(-1),
        owner=np.array(owner, dtype=np.int64).reshape(-1),
    )
