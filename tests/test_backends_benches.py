"""``bench two-stage`` and ``bench spia`` on the Ray backend (issue 9): on a local cluster both
give the same efficiencies, violations and rankings as the local backend for the same seed,
with every JSON key unchanged and the timings taken inside the workers."""

from __future__ import annotations

import json

import pytest

ray = pytest.importorskip("ray")

from assemblyzoo.cli import main  # noqa: E402
from assemblyzoo.training.backends import LocalBackend  # noqa: E402
from assemblyzoo.training.backends.ray_backend import RayBackend  # noqa: E402
from assemblyzoo.training.experiments import spia_bench, two_stage_bench  # noqa: E402

TIMING = ("ms_", "cpu_ms_", "plan_ms", "dataset_seconds")
TWO_STAGE = two_stage_bench.TwoStageBenchArgs(cases=3, coas=(1, 2), profile="ch4-1", seed=7)
SPIA = spia_bench.SpiaBenchArgs(profile="ch5-1", cases=4, seed=3, workers=1, timing_cases=2)


def _without_timings(d):
    if isinstance(d, dict):
        return {k: _without_timings(v) for k, v in d.items() if not k.startswith(TIMING)}
    if isinstance(d, list):
        return [_without_timings(v) for v in d]
    return d


def _keys(d, prefix=""):
    if not isinstance(d, dict):
        return set()
    return {f"{prefix}/{k}" for k in d} | {
        k for key, v in d.items() for k in _keys(v, f"{prefix}/{key}")}


def _timings(d, prefix=""):
    """Every timing value, by its path."""
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            if k.startswith(TIMING) and isinstance(v, float):
                out[f"{prefix}/{k}"] = v
            else:
                out.update(_timings(v, f"{prefix}/{k}"))
    return out


@pytest.fixture(scope="module")
def two_stage_local():
    return two_stage_bench.run_benchmark(TWO_STAGE)


@pytest.fixture(scope="module")
def spia_local():
    return spia_bench.run_benchmark(SPIA)


def test_two_stage__local_process_pool_matches_this_process(two_stage_local) -> None:
    # runs before the cluster starts: one task per (COA, chunk) forked to two local processes
    got = two_stage_bench.run_benchmark(TWO_STAGE, backend=LocalBackend(2))
    assert _without_timings(got) == _without_timings(two_stage_local)


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_two_stage__ray_matches_local(cluster, two_stage_local) -> None:
    backend = RayBackend(max_retries=2)
    assert backend.workers == 2  # 3 cases per COA -> chunks of 2 and 1: 4 tasks
    got = two_stage_bench.run_benchmark(TWO_STAGE, backend=backend)
    backend.close()
    assert _keys(got) == _keys(two_stage_local)
    assert _without_timings(got) == _without_timings(two_stage_local)
    for where in (got["methods"], *got["per_coa"].values()):
        for method in ("two_stage", "no_optimisation", "greedy"):
            assert where[method]["separation_violations"] == 0
    times = _timings(got)
    assert times and all(v > 0 for v in times.values())
    assert set(times) == set(_timings(two_stage_local))


def test_two_stage__cli_on_ray_prints_the_local_json(cluster, capsys) -> None:
    args = ["bench", "two-stage", "--cases", "2", "--coas", "1,3", "--seed", "4", "--json", "-"]
    assert main(args) == 0
    local = json.loads(capsys.readouterr().out)
    assert main([*args, "--backend", "ray"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert ray.is_initialized()  # joined the running cluster, left it running
    assert _keys(got) == _keys(local)
    assert _without_timings(got) == _without_timings(local)


def test_two_stage__table_is_unchanged_on_ray(cluster, capsys) -> None:
    args = ["bench", "two-stage", "--cases", "2", "--coas", "2"]
    assert main(args) == 0
    local = capsys.readouterr().out.splitlines()
    assert main([*args, "--backend", "ray"]) == 0
    got = capsys.readouterr().out.splitlines()
    assert got[0] == local[0] and got[1] == local[1] and got[-1] == local[-1]
    assert [line[:57] for line in got] == [line[:57] for line in local]  # up to the timings


def test_spia__ray_matches_local(cluster, spia_local) -> None:
    backend = RayBackend(max_retries=2)
    got = spia_bench.run_benchmark(SPIA, backend=backend)
    backend.close()
    assert _keys(got) == _keys(spia_local)
    assert got["ranking"] == spia_local["ranking"]
    assert got["heuristic_mean_efficiency"] == spia_local["heuristic_mean_efficiency"]
    assert got["separation_violations"] == spia_local["separation_violations"] == 0
    assert got["workers"] == 2
    got.pop("workers")
    spia_local = dict(spia_local)
    spia_local.pop("workers")
    assert _without_timings(got) == _without_timings(spia_local)
    assert got["ms_all_heuristics_median"] > 0 and got["cpu_ms_all_heuristics_median"] > 0


def test_address_without_ray_backend_is_refused(capsys) -> None:
    for bench in ("two-stage", "spia"):
        assert main(["bench", bench, "--cases", "1", "--address", "auto", "--json", "-"]) == 2
        assert "--address is for the ray backend" in capsys.readouterr().err
