"""The 32 SPIA heuristics of seed B Table 5.2 and their ids (docs/wing-cell.md#heuristic-ids).

A heuristic is [b1, b2, b3, b4], one category per decision variable:

- d1 (initial current layer): 1 = the layer of the robot's current tool; 2 = the layer chosen
  by the d4 criterion.
- d2 (task priority): 1 = tasks with minimal robot-reach overlap get beta_k = 20; 2 = tasks with
  maximal overlap get beta_k = 20 (all other tasks beta_k = 1).
- d3 (when to jump): the wait gaps appended before jumping may total at most gamma * t_tc with
  gamma = 0, 0.5, 1, 1.5 for b3 = 1..4.
- d4 (which layer to jump to): 1 = the layer with maximum shared reachability of its tasks;
  2 = the one with minimum shared reachability.

Heuristic id 0..31 enumerates [b1, b2, b3, b4] lexicographically with b1 most significant, so
seed B's M_k is id k - 1 and M28 = id 27 = [2, 2, 2, 2].
"""

from __future__ import annotations

from dataclasses import dataclass

N_HEURISTICS = 32
GAMMAS: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
PRIORITY_BETA = 20.0  # beta_k of the prioritised tasks (Table 5.2)


@dataclass(frozen=True, slots=True)
class Heuristic:
    """One category per decision variable (1-based, as in Table 5.2)."""

    b1: int
    b2: int
    b3: int
    b4: int

    def __post_init__(self) -> None:
        for name, value, hi in (("b1", self.b1, 2), ("b2", self.b2, 2), ("b3", self.b3, 4),
                                ("b4", self.b4, 2)):
            if not 1 <= value <= hi:
                raise ValueError(f"Heuristic.{name} must be in 1..{hi}, got {value}")

    @property
    def id(self) -> int:
        return ((self.b1 - 1) * 2 + (self.b2 - 1)) * 8 + (self.b3 - 1) * 2 + (self.b4 - 1)

    @property
    def gamma(self) -> float:
        return GAMMAS[self.b3 - 1]

    @property
    def categories(self) -> tuple[int, int, int, int]:
        return (self.b1, self.b2, self.b3, self.b4)

    @staticmethod
    def from_id(heuristic_id: int) -> Heuristic:
        if not isinstance(heuristic_id, int | bool) or not 0 <= int(heuristic_id) < N_HEURISTICS:
            raise ValueError(f"heuristic id must be an int in 0..{N_HEURISTICS - 1}, "
                             f"got {heuristic_id!r}")
        k = int(heuristic_id)
        return Heuristic(k // 16 + 1, (k // 8) % 2 + 1, (k // 2) % 4 + 1, k % 2 + 1)


ALL_HEURISTICS: tuple[Heuristic, ...] = tuple(Heuristic.from_id(k) for k in range(N_HEURISTICS))
