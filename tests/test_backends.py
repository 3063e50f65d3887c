"""The local backend and backend-independent dataset generation (issues 9 and 15)."""

from __future__ import annotations

import pandas as pd
import pytest

from assemblyzoo.training.backends import LocalBackend, make_backend
from assemblyzoo.training.backends.dataset import (
    ChunkTask,
    chunk_grid,
    encode_part,
    generate_dataset,
    load_parts,
    parts_folder,
    run_parameters,
)
from assemblyzoo.training.backends.parts import write_part
from assemblyzoo.training.datasets.spia_dataset import _chunk, generate


def _square(v: int) -> int:
    return v * v


@pytest.mark.parametrize("workers", [1, 2])
def test_local_backend__yields_every_index_once(workers: int) -> None:
    got = dict(LocalBackend(workers).imap_unordered(_square, list(range(7))))
    assert got == {i: i * i for i in range(7)}


def test_make_backend__rejects_unknown_names_and_stray_address() -> None:
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("dask")
    with pytest.raises(ValueError, match="--address"):
        make_backend("local", 1, "auto")


def test_generate_dataset__equals_the_local_generator_for_any_workers() -> None:
    ref = generate("ch5-1", 5, 11)
    for backend in (LocalBackend(1), LocalBackend(2)):
        got = generate_dataset("ch5-1", 5, 11, backend=backend, chunk=2)
        pd.testing.assert_frame_equal(got, ref)


def test_generate_dataset__resumes_with_every_case_exactly_once(tmp_path) -> None:
    out = tmp_path / "d.parquet"
    calls: list[tuple[int, int]] = []

    def crash_on_third(args):  # in-process backend: the list sees every call
        calls.append((args[2], args[3]))
        if args[2] == 4:
            raise KeyboardInterrupt  # the run is cut short after two finished chunks
        return _chunk(args)

    with pytest.raises(KeyboardInterrupt):
        generate_dataset("ch5-1", 6, 3, out, chunk=2, chunk_fn=crash_on_third)
    assert sorted(p.name for p in parts_folder(out).glob("*.parquet")) == [
        "part-0000000-0000002.parquet", "part-0000002-0000004.parquet"]
    calls.clear()
    seen: list[int] = []
    frame = generate_dataset("ch5-1", 6, 3, out, resume=True, chunk=2,
                             chunk_fn=lambda a: (calls.append((a[2], a[3])), _chunk(a))[1],
                             progress=seen.append)
    assert calls == [(4, 6)]  # only the unfinished chunk ran again
    assert list(frame["case"]) == list(range(6)) and sum(seen) == 6
    pd.testing.assert_frame_equal(frame, generate("ch5-1", 6, 3))
    pd.testing.assert_frame_equal(pd.read_parquet(out), frame)
    assert not parts_folder(out).exists()


def test_load_parts__reports_another_runs_chunks_and_other_chunking(tmp_path) -> None:
    parts = tmp_path / "x.parquet.parts"
    parts.mkdir()
    other = run_parameters("ch5-2", 4, 0, 2, ChunkTask())
    write_part(parts / "part-0000000-0000002.parquet",  # intact, checksummed, another run's
               encode_part(_chunk(("ch5-2", 0, 0, 2)), {"run": other, "lo": 0, "hi": 2}))
    issues: list = []
    mine = run_parameters("ch5-1", 4, 0, 2, ChunkTask())
    assert load_parts(parts, chunk_grid("ch5-1", 0, 4, 2), mine, issues.append) == {}
    assert [(i.path.name, i.recomputed) for i in issues] == [
        ("part-0000000-0000002.parquet", True)]
    assert "another run's: profile ch5-2, not ch5-1" in issues[0].why
    issues.clear()  # other chunking: not a part of this grid, left alone
    assert load_parts(parts, chunk_grid("ch5-2", 0, 4, 3), other, issues.append) == {}
    assert [(i.recomputed, i.why) for i in issues] == [
        (False, "not a chunk of this run's grid")]


def test_chunk_grid__covers_every_case_once() -> None:
    grid = chunk_grid("ch5-1", 0, 11, 4)
    assert [(lo, hi) for _, _, lo, hi in grid] == [(0, 4), (4, 8), (8, 11)]
    with pytest.raises(ValueError):
        chunk_grid("ch5-1", 0, 0)
