"""Leftover cities (seed B §3.3): groups of adjacent leftover holes scheduled as one unit.

A city is the holes skipped in one failure, or a group of holes relegated from the overlap
region. Seed B §6.2.1: the leftover tasks "are grouped into task cities primarily by the
particular failure during which they were skipped", and "failures that result in city residing
on two different ribs or spars are split into two cities": a skipped run is split where the
structural member (a rib, or a spar: ``structural_members``) changes, where the tool changes
(a city needs one tool, seed B §5.5.1) and into at most ``max_city_holes`` holes
(docs/wing-cell.md#cities; seed B reports cities of 2 to 16 holes). Its centroid is the mean of
its holes, its ``radius`` the largest centroid-to-hole distance (§3.3.3). The arrays the
schedulers read are one ``CitySet`` (planners/scheduling/city_set.py), ``Cities.sites``.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.types import WingCell
from assemblyzoo.planners.scheduling.city_set import CitySet

#: a spar bay's element name: its spar, then ``_b`` and the bay number (geometry.element_names)
_BAY = re.compile(r"^(?P<member>.+)_b\d+$")


@dataclass(frozen=True, slots=True)
class Cities:
    """Leftover cities of one case: the schedulers' arrays (``sites``) and what only the wing
    knows of them; hole indices refer to the cell's hole arrays."""

    holes: tuple[NDArray[np.int64], ...]  # per city, indices into the cell's holes
    sites: CitySet  # (n_c,) service time, centroid, hole extent and tool of each city
    owner: NDArray[np.int64]  # (n_c,) robot of the initial leftover schedule
    # (n_c,) city of its owner's extended part, serviced first (seed B §3.3.1); None: none is
    extended: NDArray[np.bool_] | None = None

    def __len__(self) -> int:
        return len(self.holes)

    def ability(self, cell: WingCell) -> NDArray[np.bool_]:
        """(n_robots, n_c): robot k reaches every hole of city c."""
        return city_ability(cell.ability(), self.holes, cell.n_robots)


def city_ability(hole_ability: NDArray[np.bool_], holes: tuple[NDArray[np.int64], ...],
                 n_robots: int) -> NDArray[np.bool_]:
    """(n_robots, n_c): robot k reaches every hole of each city of ``holes``.

    Counted in one pass over the cities' holes side by side: a robot reaches a city when none
    of its holes is out of reach (an empty city: always)."""
    flat = np.concatenate([np.asarray(h, np.int64).reshape(-1) for h in holes]) if holes \
        else np.empty(0, np.int64)
    ptr = np.cumsum([0] + [np.size(h) for h in holes])
    missed = np.zeros((n_robots, len(flat) + 1), dtype=np.int64)
    np.cumsum(~hole_ability[:n_robots, flat], axis=1, out=missed[:, 1:])
    return missed[:, ptr[1:]] == missed[:, ptr[:-1]]


def structural_members(cell: WingCell) -> NDArray[np.int64]:
    """(n,) id of each hole's structural member (seed B §6.2.1): its rib, or its spar for a
    spar bay (``front_b03`` is on the ``front`` spar); other element names are members."""
    names = [m.group("member") if (m := _BAY.match(n)) else n for n in cell.element_names]
    ids = {n: i for i, n in enumerate(dict.fromkeys(names))}
    per_element = np.array([ids[n] for n in names], dtype=np.int64)
    return per_element[cell.element] if len(per_element) else np.zeros(cell.n_holes, np.int64)


def _split(runs: list[NDArray[np.int64]], member: NDArray[np.int64], tool: NDArray[np.int64],
           max_holes: int) -> list[list[NDArray[np.int64]]]:
    """Per run of holes, its pieces: the run split where the structural member or the tool
    changes (seed B §6.2.1, §5.5.1), then evenly into pieces of at most ``max_holes`` as
    ``np.array_split`` splits (the first n % chunks one hole longer than the rest).

    The changes are found for all runs at once, over the runs side by side (a change between
    the end of one run and the start of the next is no cut)."""
    flat = np.concatenate(runs) if runs else np.empty(0, np.int64)
    m, t = member[flat], tool[flat]
    changes = (np.flatnonzero((m[1:] != m[:-1]) | (t[1:] != t[:-1])) + 1).tolist()
    out: list[list[NDArray[np.int64]]] = []
    lo, c = 0, 0
    for run in runs:
        hi = lo + len(run)
        while c < len(changes) and changes[c] <= lo:
            c += 1  # a change at a run's first hole is between two runs
        bounds = [lo]
        while c < len(changes) and changes[c] < hi:
            bounds.append(changes[c])
            c += 1
        bounds.append(hi)
        pieces = []
        for a, b in itertools.pairwise(bounds):
            if b == a:
                continue  # an empty run
            chunks = -(-(b - a) // max_holes)
            size, longer = divmod(b - a, chunks)
            at = a
            for i in range(chunks):
                k = size + (i < longer)
                pieces.append(flat[at:at + k])
                at += k
        out.append(pieces)
        lo = hi
    return out


def make_cities(cell: WingCell, runs: list[tuple[int, NDArray[np.int64]]],
                max_city_holes: int = 16, extended: list[bool] | None = None) -> Cities:
    """Cities from ``runs``: (owner robot, hole indices in service order) pairs; ``extended``
    (one flag per run) marks the runs of their owner's extended part (§3.3.1)."""
    member = structural_members(cell)
    holes, owner, first = [], [], []
    split = _split([np.asarray(run, np.int64).reshape(-1) for _, run in runs], member, cell.tool,
                   max_city_holes)
    for n, ((robot, _), pieces) in enumerate(zip(runs, split, strict=True)):
        for piece in pieces:
            holes.append(piece)
            owner.append(robot)
            first.append(bool(extended[n]) if extended is not None else False)
    x = np.array([cell.x[h].mean() for h in holes])
    y = np.array([cell.y[h].mean() for h in holes])
    radius = np.array([np.hypot(cell.x[h] - cx, cell.y[h] - cy).max()
                       for h, cx, cy in zip(holes, x, y, strict=True)])
    sites = CitySet(
        service_time=np.array([cell.service_time[h].sum() for h in holes]).reshape(-1),
        x=x.reshape(-1),
        y=y.reshape(-1),
        radius=radius.reshape(-1),
        tool=np.array([cell.tool[h[0]] for h in holes], dtype=np.int64).reshape(-1),
    )
    return Cities(
        holes=tuple(holes),
        sites=sites,
        owner=np.array(owner, dtype=np.int64).reshape(-1),
        extended=None if extended is None else np.array(first, dtype=bool).reshape(-1),
    )
