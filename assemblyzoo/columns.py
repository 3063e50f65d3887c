"""Names that datasets, policy files and environments share (the column contract, DESIGN §8).

The seven characteristic variables of seed B Table 5.3, in the order every reader and writer
uses (their formulas are in ``envs/wing/features.py``). They live in the root package so that
``policies`` names them without importing ``envs`` (DESIGN §1: policies import envs only for
RL adapters).
"""

from __future__ import annotations

__all__ = ["FEATURES"]

FEATURES: tuple[str, ...] = (
    "c1_total_failure_duration",
    "c2_mean_failure_x",
    "c3_tool_duration_spread",
    "c4_tool_overlap_spread",
    "c5_mean_failure_overlap",
    "c6_mean_task_distance",
    "c7_failure_density",
)
