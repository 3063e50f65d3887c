"""The main job's configuration (``assemblyzoo run``): ``MainJobArgs`` and its presets by name.

A light module (no numpy, no pandas): ``assemblyzoo run --help`` reads its defaults here.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True, slots=True)
class MainJobArgs:
    """Configuration of one main-job run; the defaults are the ``quick`` preset."""

    profile: str = "ch5-1"
    """failure profile set of the cases (seed B Table 5.1: ch5-1, ch5-2)"""
    cases: int = 100
    """leftover cases of the dataset, selection and fidelity stages; 20 % are held out
    (seed B uses 1000: the ``paper`` preset)"""
    seed: int = 0
    """one seed for the cases, the split and every selector"""
    cell: str = "mock"
    """``mock`` (seed B's wing, Fig. 3.8) or a generated wing, e.g. ``pairs=4,density=1.5``"""
    out: str = "runs/main"
    """run folder"""
    backend: str = "local"
    """``local`` processes or ``ray``"""
    workers: int | None = None
    """local processes, or CPUs of a fresh local Ray cluster (None: every core)"""
    address: str | None = None
    """address of a running Ray cluster (``--backend ray``)"""
    folds: int = 3
    """k of the selection stage's k-fold CV"""
    resume: bool = False
    """continue an interrupted run in ``out``"""
    render: bool = True
    """MuJoCo picture of the cell in the report"""
    progress: bool = False
    """signs of life on stderr: tqdm bars on a terminal, a line per stage elsewhere"""
    bench_sources: tuple[str, ...] = ()
    """benchmark JSON files or folders to show in the report (default: ``out``'s parent)"""
    per_decision_cases: int = 20
    """held-out cases of the per-decision stage, per profile"""
    per_decision_train_cases: int = 40
    """training cases of the per-decision stage (DAgger, PPO), per profile"""
    per_decision_rl_steps: int = 2048
    """MaskablePPO timesteps of the per-decision stage, per profile"""
    per_decision_expert_iterations: int = 1
    """expert iterations after DAgger's in the per-decision stage
    (docs/wing-cell.md#expert-iteration)"""
    per_decision_optimum_cases: int = 3
    """held-out cases of the per-decision stage also solved by CP-SAT, per profile"""
    per_decision_optimum_limit: float = 5.0
    """CP-SAT seconds per case there"""
    frontier_cases: int = 3
    """held-out cases per rung of the frontier stage (``bench frontier``, rungs S and M)"""
    frontier_train_cases: int = 10
    """cases each rung's SBS is chosen on there"""
    frontier_limits: tuple[float, ...] = (1.0,)
    """CP-SAT seconds per case there (hinted and unhinted at each)"""
    preset: str = "quick"
    """the name of the sizes these came from (``PRESETS``), for the report"""

    def identity(self) -> dict[str, Any]:
        """What the results depend on (a resumed run must match it)."""
        return {k: list(v) if isinstance(v := getattr(self, k), tuple) else v for k in (
            "profile", "cases", "seed", "cell", "folds", "per_decision_cases",
            "per_decision_train_cases", "per_decision_rl_steps", "per_decision_expert_iterations",
            "per_decision_optimum_cases",
            "per_decision_optimum_limit", "frontier_cases", "frontier_train_cases",
            "frontier_limits")}

    def worker_count(self) -> int:
        """``workers``, or every core of this machine when None."""
        return self.workers if self.workers is not None else max(1, os.cpu_count() or 1)


#: sizes of the main job by name. ``quick`` (the default) fits a first run on a 2-core laptop
#: in minutes; ``paper`` is seed B's 1000 cases with the long trainings (times: README).
PRESETS: dict[str, dict[str, Any]] = {
    "quick": {},
    "paper": {"cases": 1000, "per_decision_cases": 200, "per_decision_train_cases": 200,
              "per_decision_rl_steps": 40_000, "per_decision_expert_iterations": 3,
              "per_decision_optimum_cases": 20,
              "per_decision_optimum_limit": 30.0, "frontier_cases": 40,
              "frontier_train_cases": 200, "frontier_limits": (1.0, 10.0)},
}


def preset_args(name: str, **overrides: Any) -> MainJobArgs:
    """``MainJobArgs`` of preset ``name`` with ``overrides`` (those that are not None)."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    given = {k: v for k, v in overrides.items() if v is not None}
    return replace(MainJobArgs(), preset=name, **{**PRESETS[name], **given})


__all__ = ["PRESETS", "MainJobArgs", "preset_args"]
