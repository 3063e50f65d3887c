"""Names that datasets, policy files and environments share (the column contract,
docs/formats.md#columns).

The seven characteristic variables of seed B Table 5.3, in the order every reader and writer
uses (their formulas are in ``envs/wing/features.py``), and the names of the wing's tool
layouts that datasets record and the CLI offers (their meaning, and why ``work`` is the
default, are in ``envs/wing/geometry.py``). They live in the root package so that
``policies`` names them without importing ``envs`` (docs/architecture.md#dependency-direction:
policies do not import envs).
"""

from __future__ import annotations

__all__ = ["CH5_PROFILE_NAMES", "DEFAULT_TOOL_LAYOUT", "FEATURES", "TOOL_LAYOUTS"]

#: the failure profiles of seed B Table 5.1, of every leftover case (their parameters:
#: ``envs/wing/failures.py``); the one place they are spelt
CH5_PROFILE_NAMES: tuple[str, ...] = ("ch5-1", "ch5-2")

FEATURES: tuple[str, ...] = (
    "c1_total_failure_duration",
    "c2_mean_failure_x",
    "c3_tool_duration_spread",
    "c4_tool_overlap_spread",
    "c5_mean_failure_overlap",
    "c6_mean_task_distance",
    "c7_failure_density",
)

#: the wing's tool layouts (``envs/wing/geometry.py``, docs/wing-cell.md#tool-layouts)
TOOL_LAYOUTS: tuple[str, ...] = ("element", "bands", "work")
#: DECISION: the layout closest to the thesis's Table 5.4 baseline (``envs/wing/geometry.py``)
DEFAULT_TOOL_LAYOUT = "work"
