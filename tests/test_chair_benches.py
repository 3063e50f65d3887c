"""Seed A's Fig. 5 (``chair_bench``) and Table I (``scaling_bench``) from Python, no CLI."""

from dataclasses import FrozenInstanceError

import pytest

from assemblyzoo.training.experiments.chair_bench import ChairBenchArgs
from assemblyzoo.training.experiments.chair_bench import format_table as chair_table
from assemblyzoo.training.experiments.chair_bench import run_benchmark as run_chair
from assemblyzoo.training.experiments.scaling_bench import ScalingBenchArgs, run_problem
from assemblyzoo.training.experiments.scaling_bench import format_table as scaling_table
from assemblyzoo.training.experiments.scaling_bench import run_benchmark as run_scaling


def test_bench_args__are_frozen() -> None:
    with pytest.raises(FrozenInstanceError):
        ChairBenchArgs().runs = 3  # type: ignore[misc]
    with pytest.raises(FrozenInstanceError):
        ScalingBenchArgs().runs = 3  # type: ignore[misc]


def test_chair_run_benchmark__runs_from_python_with_small_args() -> None:
    result = run_chair(ChairBenchArgs(runs=2, budget=20_000, time_limit=2.0, plot=None,
                                      repeats=1))
    assert {"benchmark", "runs", "seed", "method", "optimum_regrasps", "optimal_runs",
            "final_regrasps", "curves", "per_operation_solvers", "paper"} <= set(result)
    assert result["benchmark"] == "chair" and result["runs"] == 2
    assert len(result["final_regrasps"]) == len(result["curves"]) == 2
    assert "Chair (seed A" in chair_table(result)


def test_scaling_run_problem__runs_from_python_with_small_args() -> None:
    args = ScalingBenchArgs(problems=("stairs-4",), runs=2, time_limit=1.0, naive_limit=0.0,
                            cpsat_limit=0.0)
    row = run_problem("stairs-4", args)
    assert {"problem", "transfers_total", "transfers_solved_mean", "seconds_per_transfer_mean",
            "naive_seconds", "cpsat_best", "paper"} <= set(row)
    assert row["problem"] == "stairs-4" and row["naive_status"] == "skipped"
    result = run_scaling(args)
    assert result["benchmark"] == "scaling" and [r["problem"] for r in result["rows"]] == \
        ["stairs-4"]
    assert "stairs-4" in scaling_table(result)
