"""SPIA datasets (seed B §5.5.2): one row per leftover case with its seven characteristic
variables, the baseline's efficiency and every heuristic's efficiency, tool changes, makespan.

This module holds the one row builder (``case_row``), the one chunk task (``_chunk``) and the
one column contract (``columns``) of the dataset (issue 15 item 1). The pipeline that runs the
chunks on a backend, writes the manifest and the checksummed parts and resumes an interrupted
run is ``training.backends.dataset.generate_dataset``; ``generate`` is that pipeline on local
processes. The same seed gives the same rows whatever the backend or number of workers.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from assemblyzoo.envs.wing.features import FEATURES, characteristic_variables
from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT
from assemblyzoo.envs.wing.spia_case import (
    BaselineResult,
    LeftoverCase,
    baseline_schedule,
    efficiency_eq_5_3,
    generate_case,
)
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia import spia
from assemblyzoo.policies.features import efficiency_columns, feature_columns
from assemblyzoo.seeding import derived_seed

CHUNK = 25
"""cases per backend task and per part file"""


def case_seed(seed: int, case: int) -> int:
    """The failure-instance seed of case ``case`` of a dataset seeded ``seed``."""
    return derived_seed((seed, case))


def heuristic_columns(prefix: str) -> list[str]:
    """``<prefix>_00`` .. one per SPIA heuristic id (``N_HEURISTICS``, Table 5.2)."""
    return [f"{prefix}_{k:02d}" for k in range(N_HEURISTICS)]


def columns() -> list[str]:
    """Every column of a dataset row, in file order: the contract every reader checks
    (``policies.features.required_columns`` is a subset of it)."""
    return (["case", "seed", "profile", *feature_columns(), "baseline_efficiency",
             "baseline_tool_changes", "baseline_makespan"]
            + efficiency_columns(N_HEURISTICS) + heuristic_columns("tool_changes")
            + heuristic_columns("makespan") + ["n_tasks", "separation_violations"])


def _leftover(profile: str, seed: int, tool_layout: str, cell: str) -> tuple[Any, Any]:
    """(leftover case, baseline result) of failure instance ``seed`` on ``cell``: ``mock``
    (seed B's wing) or a generated wing ``pairs=P[,density=D]`` (``envs/wing/large_cell.py``)."""
    if cell == "mock":
        case = generate_case(profile, seed, tool_layout=tool_layout)
        return case, baseline_schedule(case)
    from assemblyzoo.envs.wing.large_cell import (
        LargeCellSpec,
        baseline_on_plan,
        large_case,
        large_ch5_plan,
    )

    spec = LargeCellSpec.parse(cell)
    case = large_case(spec.pairs, spec.density, profile, seed)
    return case, baseline_on_plan(large_ch5_plan(spec.pairs, spec.density), case)


def case_row(profile: str, seed: int, case: int, tool_layout: str = DEFAULT_TOOL_LAYOUT,
             cell: str = "mock") -> dict[str, object]:
    """Every number of one dataset row (keys: ``columns()``)."""
    s = case_seed(seed, case)
    lc, base = _leftover(profile, s, tool_layout, cell)
    return leftover_row(case, s, profile, lc, base)


def leftover_row(case: int, s: int, profile: str, lc: LeftoverCase, base: BaselineResult
                 ) -> dict[str, object]:
    """The dataset row (keys: ``columns()``) of case index ``case``, failure seed ``s``: the
    leftover case ``lc``, its Table 5.4 ``base``-line, and all 32 SPIA heuristics on it."""
    row: dict[str, object] = {"case": case, "seed": s, "profile": profile}
    row.update(zip(FEATURES, characteristic_variables(lc).tolist(), strict=True))
    row.update(baseline_efficiency=base.efficiency,
               baseline_tool_changes=int(base.tool_changes.sum()),
               baseline_makespan=float(base.makespan.max()))
    threshold = lc.problem.threshold
    bad = int(separation_violations(base.timelines, threshold) > 0)
    columns = zip(efficiency_columns(), heuristic_columns("tool_changes"),
                  heuristic_columns("makespan"), strict=True)
    for k, (eff, changes, makespan) in enumerate(columns):
        r = spia(lc.problem, k)
        if not r.complete:
            raise RuntimeError(f"SPIA heuristic {k} left tasks unscheduled on case {case}")
        row[eff] = efficiency_eq_5_3(lc, r.makespan, r.tool_changes)
        row[changes] = int(r.tool_changes.sum())
        row[makespan] = float(r.makespan.max())
        bad += int(separation_violations(r.timelines, threshold) > 0)
    row["n_tasks"] = len(lc.problem.cities)
    row["separation_violations"] = bad
    return row


def _chunk(args: tuple[str, int, int, int], tool_layout: str = DEFAULT_TOOL_LAYOUT,
           cell: str = "mock") -> pd.DataFrame:
    """The rows of cases LO..HI-1 of ``args`` = (profile, seed, LO, HI), in case order."""
    profile, seed, lo, hi = args
    return pd.DataFrame([case_row(profile, seed, c, tool_layout, cell) for c in range(lo, hi)],
                        columns=columns())


def generate(profile: str, cases: int, seed: int, out: str | Path | None = None,
             workers: int = 1, resume: bool = False,
             progress: Callable[[int], None] | None = None) -> pd.DataFrame:
    """The dataset of ``cases`` cases on ``workers`` local processes; with ``out``, written
    (and resumable) there: ``backends.dataset.generate_dataset`` with chunks of ``CHUNK``."""
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.backends.dataset import generate_dataset

    # _chunk and CHUNK are looked up here, at call time, so that a test may patch them
    return generate_dataset(profile, cases, seed, out, LocalBackend(workers), resume, progress,
                            chunk_fn=_chunk, chunk=CHUNK)


def extended_features_for_frame(frame: Any, coa: int = 1) -> NDArray[np.float64]:
    """(n, len(EXTENDED)) for every row of a SPIA dataset, regenerating each case from its
    ``profile`` and case ``seed`` columns (``envs.wing.spia_case.generate_case``)."""
    from assemblyzoo.policies.case_features import EXTENDED, extended_features

    rows = [extended_features(generate_case(str(p), int(s), coa).problem)
            for p, s in zip(frame["profile"], frame["seed"], strict=True)]
    return np.vstack(rows) if rows else np.zeros((0, len(EXTENDED)))
