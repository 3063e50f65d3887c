"""The SBS of dataset cases: the one function every command calls (issue 26 item 1).

Case ``c`` of dataset seed ``s`` is failure instance ``case_seed(s, c)`` on a rung of the size
ladder (``envs/wing/ladder.py``; default ``S``, the mock wing: COA 1, the cell's default tool
layout), exactly as in ``dataset spia``, ``bench per-decision`` and ``train per-decision``
(``training/datasets/spia_dataset.py``). The SBS of
cases ``first_case .. first_case + n_cases - 1`` is :meth:`SingleBest.of` over their 32
heuristic efficiencies (seed B §5.4.2). ``DEFAULT_CASES`` are the training cases of ``train
per-decision`` and ``bench per-decision`` at their defaults (the bench holds out cases
0..199): the SBS that ``evaluate --policy sbs`` plays and that ``schedule wing --method
rollout`` takes as base when not told otherwise (docs/formats.md#single-best-heuristic).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.policies.single_best import SingleBest


@dataclass(frozen=True, slots=True)
class TrainingCases:
    """Cases ``first_case .. first_case + n_cases - 1`` of dataset seed ``seed`` on ``rung``."""

    seed: int = 0
    first_case: int = 200
    n_cases: int = 200
    rung: str = "S"


#: the default training cases of every profile (``train per-decision``'s defaults)
DEFAULT_CASES = TrainingCases()
#: cases per backend task
CHUNK = 10


def case_efficiencies(task: tuple[str, int, int, int, str]) -> dict[str, NDArray[Any]]:
    """Eq. 5.3 efficiency of every fixed heuristic on the cases LO..HI-1 of ``task`` =
    (profile, seed, LO, HI, rung): ``cases`` (HI-LO,) and ``eff`` (HI-LO, 32), in case order."""
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3
    from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    profile, seed, lo, hi, rung = task
    eff = [[efficiency_eq_5_3(c, r.makespan, r.tool_changes)
            for r in (spia(c.problem, k) for k in range(N_HEURISTICS))]
           for c in (rung_case(rung, profile, case_seed(seed, c)) for c in range(lo, hi))]
    return {"cases": np.arange(lo, hi), "eff": np.array(eff, dtype=np.float64)}


def single_best(profile: str, cases: TrainingCases | None = None, backend: Any = None
                ) -> SingleBest:
    """The SBS of ``cases`` (default ``DEFAULT_CASES``, looked up at call time) of
    ``profile``, on ``backend`` (default: this process, cached per process); the same whatever
    the backend."""
    cases = DEFAULT_CASES if cases is None else cases
    if cases.n_cases < 1 or cases.first_case < 0 or cases.seed < 0:
        raise ValueError(f"training cases need n_cases >= 1, first_case >= 0 and seed >= 0, "
                         f"got {cases}")
    if backend is None:
        return _single_best_here(profile, cases)
    bounds = [(lo, min(lo + CHUNK, cases.first_case + cases.n_cases))
              for lo in range(cases.first_case, cases.first_case + cases.n_cases, CHUNK)]
    done = dict(backend.imap_unordered(case_efficiencies,
                                       [(profile, cases.seed, lo, hi, cases.rung)
                                        for lo, hi in bounds]))
    eff = np.vstack([done[i]["eff"] for i in range(len(bounds))])
    return SingleBest.of(eff, profile, cases.seed, cases.first_case, cases.rung)


@functools.cache
def _single_best_here(profile: str, cases: TrainingCases) -> SingleBest:
    eff = case_efficiencies((profile, cases.seed, cases.first_case,
                             cases.first_case + cases.n_cases, cases.rung))["eff"]
    return SingleBest.of(eff, profile, cases.seed, cases.first_case, cases.rung)


def default_note(sbs: SingleBest) -> str:
    """What a command prints when it plays the default SBS: the id and why."""
    return (f"{sbs.describe()} (the default training cases of every profile, those of "
            f"train/bench per-decision; docs/formats.md#single-best-heuristic)")
