"""The Ray backend on a local cluster (issue 9): the same dataset as the local backend, and a
worker killed mid-run is retried with every case computed into the result exactly once."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pandas as pd
import pytest

ray = pytest.importorskip("ray")

from assemblyzoo.training.backends.dataset import generate_dataset  # noqa: E402
from assemblyzoo.training.backends.ray_backend import RayBackend  # noqa: E402
from assemblyzoo.training.datasets.spia_dataset import _chunk, generate  # noqa: E402

#: minutes of CPU in all; ``make test`` runs them (``-m "not slow"`` skips them)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_backend__same_dataset_as_local(cluster, tmp_path) -> None:
    backend = RayBackend(max_retries=2)
    assert backend.workers == 2
    out = tmp_path / "ray.parquet"
    got = generate_dataset("ch5-1", 6, 5, out, backend=backend, chunk=2)
    backend.close()  # joined, not started: the cluster keeps running
    assert ray.is_initialized()
    ref = generate("ch5-1", 6, 5)
    pd.testing.assert_frame_equal(got, ref)
    pd.testing.assert_frame_equal(pd.read_parquet(out), ref)


def test_ray_backend__killed_worker_is_retried_and_every_case_is_there_once(
        cluster, tmp_path) -> None:
    marker = tmp_path / "killed-once"

    def die_once(args):  # runs in a Ray worker: SIGKILL it the first time chunk 2..4 runs
        if args[2] == 2 and not marker.exists():
            marker.write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return _chunk(args)

    out = tmp_path / "killed.parquet"
    seen: list[int] = []
    frame = generate_dataset("ch5-1", 6, 5, out, backend=RayBackend(max_retries=3), chunk=2,
                             chunk_fn=die_once, progress=seen.append)
    assert marker.exists(), "the worker was never killed: the test tested nothing"
    assert list(frame["case"]) == list(range(6)) and sum(seen) == 6
    pd.testing.assert_frame_equal(frame, generate("ch5-1", 6, 5))
    assert Path(out).exists()


def test_ray_backend__a_tasks_own_error_is_raised_not_retried(cluster) -> None:
    def broken(args):
        raise ValueError(f"bad chunk {args[2]}")

    with pytest.raises(ValueError, match="bad chunk"):
        generate_dataset("ch5-1", 2, 0, backend=RayBackend(), chunk=1, chunk_fn=broken)
