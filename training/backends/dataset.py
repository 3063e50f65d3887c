"""The SPIA dataset pipeline on any backend (issue 15 item 1, docs/formats.md#datasets).

The rows are ``spia_dataset``'s (``_chunk`` -> ``case_row``), one backend task per chunk of
cases. With ``out``, the run keeps ``<out>.parts/``: ``manifest.json`` first (``parts``: the
generation parameters, format and package version, git commit), then each finished chunk the
moment it comes back as ``part-LO-HI.parquet``, atomically, with a checksum sidecar and the run
in its Parquet metadata. ``resume=True`` refuses another run's manifest
(``parts.ResumeMismatchError``, naming the parameter), recomputes every part that is truncated,
corrupted or another run's, and ignores (without deleting) files that are not parts of this
run; each of those is reported as a ``PartIssue``. Chunks are put together in case order, every
case exactly once, and the finished file is written atomically, so the frame is the same on
any backend, for any number of workers and however often the run was interrupted.
"""

from __future__ import annotations

import io
import json
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from assemblyzoo import __version__
from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT
from assemblyzoo.training.backends import Backend, LocalBackend
from assemblyzoo.training.backends.parts import (
    MANIFEST,
    atomic_write,
    first_difference,
    prepare_folder,
    read_verified,
    sidecar,
    write_part,
)
from assemblyzoo.training.datasets.spia_dataset import CHUNK, _chunk, case_seed, columns

FORMAT = "assemblyzoo-spia-dataset-parts"
FORMAT_VERSION = 2  # 1: the unversioned parts without manifest or checksums (before issue 15)
OPTION_NAMES = {"profile": "--profile", "cases": "--cases", "seed": "--seed"}
OURS = ("part-*.parquet", "part-*.parquet.sha256", "part-*.tmp", MANIFEST + ".tmp")
PART_NAME = re.compile(r"part-\d{7}-\d{7}\.parquet")
META_KEY = b"assemblyzoo"
ChunkArgs = tuple[str, int, int, int]  # (profile, seed, first case, one past the last case)


@dataclass(frozen=True, slots=True)
class ChunkTask:
    """The chunk task of a dataset on ``cell`` (``mock``: seed B's wing with ``tool_layout``;
    ``pairs=P[,density=D]``: a generated wing); picklable, and recorded in the manifest."""

    cell: str = "mock"
    tool_layout: str = DEFAULT_TOOL_LAYOUT

    def __call__(self, args: ChunkArgs) -> pd.DataFrame:
        return _chunk(args, self.tool_layout, self.cell)


@dataclass(frozen=True, slots=True)
class PartIssue:
    """A file of the parts folder that was not used: recomputed (a part of this run's grid
    that is bad) or ignored (anything else; it is left where it is)."""

    path: Path
    why: str
    recomputed: bool

    def __str__(self) -> str:
        return f"{'recomputed' if self.recomputed else 'ignored'} {self.path} ({self.why})"


def chunk_function(cell: str, tool_layout: str = DEFAULT_TOOL_LAYOUT) -> ChunkTask:
    """The chunk task of a dataset on ``cell``: ``mock`` or ``pairs=P[,density=D]``."""
    if cell != "mock":
        from assemblyzoo.envs.wing.large_cell import LargeCellSpec

        LargeCellSpec.parse(cell)  # a bad spec fails here, not in every task
        if tool_layout != DEFAULT_TOOL_LAYOUT:
            raise ValueError(f"a tool layout applies to the mock wing only, not to {cell!r}")
    return ChunkTask(cell, tool_layout)


def chunk_grid(profile: str, seed: int, cases: int, chunk: int = CHUNK) -> list[ChunkArgs]:
    """The chunks of a dataset of ``cases`` cases, in case order."""
    if cases < 1:
        raise ValueError(f"cases must be >= 1, got {cases}")
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    return [(profile, seed, lo, min(lo + chunk, cases)) for lo in range(0, cases, chunk)]


def run_parameters(profile: str, cases: int, seed: int, chunk: int, task: ChunkTask
                   ) -> dict[str, Any]:
    """What the manifest records and a resumed run must match."""
    return {"format": FORMAT, "format_version": FORMAT_VERSION, "package_version": __version__,
            "profile": profile, "cases": cases, "seed": seed, "chunk": chunk,
            "cell": task.cell, "tool_layout": task.tool_layout}


def parts_folder(out: str | Path) -> Path:
    """Where the manifest and finished chunks of ``out`` wait for the run to complete."""
    return Path(str(out) + ".parts")


def part_name(lo: int, hi: int) -> str:
    return f"part-{lo:07d}-{hi:07d}.parquet"


def encode_part(frame: pd.DataFrame, meta: dict[str, Any]) -> bytes:
    """A chunk as Parquet bytes with ``meta`` (its run and bounds) in the schema metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           META_KEY: json.dumps(meta, sort_keys=True).encode()})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return bytes(sink.getvalue().to_pybytes())


def read_part(path: Path, meta: dict[str, Any]) -> tuple[pd.DataFrame | None, str | None]:
    """(frame, None) for an intact part of the run and bounds in ``meta``, (None, why) else."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    data, why = read_verified(path)
    if data is None:
        return None, why
    try:
        table = pq.read_table(pa.BufferReader(data))
        stored = json.loads((table.schema.metadata or {}).get(META_KEY, b"null"))
    except (pa.ArrowException, OSError, ValueError) as exc:  # JSONDecodeError is a ValueError
        return None, f"unreadable: {(str(exc).splitlines() or [type(exc).__name__])[0]}"
    if stored != meta:
        stored = stored if isinstance(stored, dict) else {}
        if stored.get("run") != meta["run"]:
            return None, f"another run's: {first_difference(stored.get('run'), meta['run'])}"
        return None, f"other bounds: {first_difference(stored, meta)}"
    frame = table.to_pandas()
    lo, hi = meta["lo"], meta["hi"]
    run = meta["run"]
    if list(frame.columns) != columns():
        return None, "its columns are not the dataset's"
    if frame["case"].tolist() != list(range(lo, hi)):
        return None, f"holds cases other than {lo}..{hi - 1}"
    if (frame["profile"] != run["profile"]).any() or (
            frame["seed"].tolist() != [case_seed(run["seed"], c) for c in range(lo, hi)]):
        return None, "rows of another profile or seed"
    return frame, None


def load_parts(folder: Path, grid: list[ChunkArgs], params: dict[str, Any],
               report: Callable[[PartIssue], None]) -> dict[int, pd.DataFrame]:
    """The intact parts of this run under ``folder`` keyed by first case; every other file is
    ``report``-ed: a bad part of the grid as recomputed, anything else as ignored."""
    bounds = {part_name(lo, hi): (lo, hi) for _, _, lo, hi in grid}
    known = {MANIFEST, *(sidecar(Path(n)).name for n in bounds)}
    done: dict[int, pd.DataFrame] = {}
    for f in sorted(folder.iterdir()):
        if f.name in known or (f.name.endswith(".sha256") and (folder / f.name[:-7]).exists()):
            continue  # the manifest, or a checksum reported (if at all) with its part
        if f.name.endswith(".tmp") and f.name[:-4] in {*known, *bounds}:
            f.unlink()  # a write this run's interruption cut short: never a finished file
            continue
        if f.name not in bounds:
            why = ("not a chunk of this run's grid" if PART_NAME.fullmatch(f.name)
                   else "not a part of this run")
            report(PartIssue(f, why, recomputed=False))
            continue
        lo, hi = bounds[f.name]
        frame, flaw = read_part(f, {"run": params, "lo": lo, "hi": hi})
        if frame is None:
            report(PartIssue(f, str(flaw), recomputed=True))
        else:
            done[lo] = frame
    return done


def _warn(issue: PartIssue) -> None:
    warnings.warn(str(issue), RuntimeWarning, stacklevel=3)


def _clear(folder: Path, grid: list[ChunkArgs]) -> None:
    """Delete this run's files; the folder too unless something else is left in it."""
    for name in [MANIFEST, *(n for _, _, lo, hi in grid for n in
                             (part_name(lo, hi), part_name(lo, hi) + ".sha256"))]:
        (folder / name).unlink(missing_ok=True)
    if not any(folder.iterdir()):
        folder.rmdir()


def generate_dataset(profile: str, cases: int, seed: int, out: str | Path | None = None,
                     backend: Backend | None = None, resume: bool = False,
                     progress: Callable[[int], None] | None = None,
                     chunk_fn: Callable[[ChunkArgs], pd.DataFrame] | None = None,
                     chunk: int = CHUNK,
                     on_issue: Callable[[PartIssue], None] | None = None) -> pd.DataFrame:
    """The dataset of ``cases`` cases on ``backend`` (default: this process).

    ``chunk_fn`` computes one chunk (default ``ChunkTask()``, seed B's wing; ``chunk_function``
    gives another cell's, recorded in the manifest; any other function must compute seed B's
    rows, as a test's wrapper of ``_chunk`` does). ``progress(n)``: n more cases are done (in
    parts, when resumed or written). ``on_issue`` receives each part recomputed or file ignored
    on resume (default: a ``RuntimeWarning``). With ``out``, the finished file is written
    atomically and this run's files in the parts folder removed.
    """
    task = chunk_fn if chunk_fn is not None else ChunkTask()
    params = run_parameters(profile, cases, seed, chunk,
                            task if isinstance(task, ChunkTask) else ChunkTask())
    grid = chunk_grid(profile, seed, cases, chunk)
    backend = backend or LocalBackend(1)
    folder = parts_folder(out) if out is not None else None
    done: dict[int, pd.DataFrame] = {}
    if folder is not None:
        prepare_folder(folder, params, resume, OPTION_NAMES, OURS)
        done = load_parts(folder, grid, params, on_issue or _warn)
    if progress and done:
        progress(sum(len(f) for f in done.values()))
    todo = [c for c in grid if c[2] not in done]
    for i, frame in backend.imap_unordered(task, todo):
        _, _, lo, hi = todo[i]
        if frame["case"].tolist() != list(range(lo, hi)):
            raise RuntimeError(f"chunk {lo}..{hi} came back with cases "
                               f"{frame['case'].tolist()[:3]}...; a task returned another's rows")
        done[lo] = frame
        if folder is not None:
            write_part(folder / part_name(lo, hi),
                       encode_part(frame, {"run": params, "lo": lo, "hi": hi}))
        if progress:
            progress(len(frame))
    frame = pd.concat([done[c[2]] for c in grid], ignore_index=True)  # case order
    if frame["case"].tolist() != list(range(cases)):
        raise RuntimeError(f"the dataset does not hold cases 0..{cases - 1} exactly once")
    if out is not None and folder is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        frame.to_parquet(buf, index=False)
        atomic_write(Path(out), buf.getvalue())
        _clear(folder, grid)
    return frame
