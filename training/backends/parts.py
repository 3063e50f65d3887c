"""Manifest and part files of a resumable job (issue 15 item 1, docs/formats.md#manifest-and-parts).

A resumable job keeps a folder: ``manifest.json`` written first (the parameters the results
depend on, the parts' format and version, the package version, and the git commit of a
checkout, ``assemblyzoo.provenance.git_commit``), then each finished part written atomically
(temporary file + ``os.replace``) with a ``<part>.sha256`` sidecar. A resumed run must match
the manifest in every parameter but the commit, else ``ResumeMismatchError`` names the first
one that differs; a part is trusted only when its checksum matches (``read_verified``). The
SPIA dataset (``training.backends.dataset``) and the per-decision training
(``training.per_decision_train``) and ``bench frontier`` (``training.experiments.frontier_parts``)
share this code; each encodes its own parts (Parquet, npz, JSON).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from assemblyzoo.errors import UsageError
from assemblyzoo.provenance import git_commit

MANIFEST = "manifest.json"
NOT_COMPARED: tuple[str, ...] = ("git_commit",)
"""manifest keys a resumed run may differ in (they do not change a result)"""


class ResumeMismatchError(UsageError):
    """``resume=True`` on a folder whose manifest is another run's (names the parameter)."""


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sidecar(path: Path) -> Path:
    """Where the checksum of part ``path`` is kept."""
    return path.with_name(path.name + ".sha256")


def atomic_write(path: Path, data: bytes) -> None:
    """``data`` to ``path``: whole or not at all, even when the run is killed mid-write."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_part(path: Path, data: bytes) -> None:
    """A part and then its checksum, each atomically (a part without one is recomputed)."""
    atomic_write(path, data)
    atomic_write(sidecar(path), f"{sha256_hex(data)}  {path.name}\n".encode())


def read_verified(path: Path) -> tuple[bytes | None, str | None]:
    """(bytes, None) when ``path`` matches its sidecar checksum, else (None, why)."""
    side = sidecar(path)
    data = path.read_bytes()
    if not side.is_file() or side.read_bytes().split()[:1] != [sha256_hex(data).encode()]:
        return None, "checksum missing or wrong: truncated or corrupted"
    return data, None


def option_name(key: str, names: Mapping[str, str]) -> str:
    return names.get(key, key.replace("_", " "))


def _mismatch(path: Path, params: Mapping[str, Any], names: Mapping[str, str],
              folder_option: str = "--out") -> str | None:
    """The one-line reason the manifest at ``path`` is not ``params``'s run (None if it is)."""
    tail = f"use another {folder_option} or drop --resume"
    try:
        old = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return f"resume: {path} is not a readable manifest ({type(exc).__name__}); {tail}"
    if not isinstance(old, dict):
        return f"resume: {path} is not a manifest (a JSON object); {tail}"
    for key in [*params, *(k for k in old if k not in params)]:
        if key not in NOT_COMPARED and old.get(key) != params.get(key):
            return (f"resume: {option_name(key, names)} is {params.get(key)} here but "
                    f"{old.get(key)} in {path}; {tail}")
    return None


def prepare_folder(folder: Path, params: Mapping[str, Any], resume: bool,
                   names: Mapping[str, str], ours: Iterable[str],
                   folder_option: str = "--out") -> None:
    """Check a resumed run's manifest (``ResumeMismatchError`` naming the first differing
    parameter, as ``names[key]`` or the key in words), or, when not resuming or when there is
    no manifest, delete the files matching the glob patterns ``ours`` (nothing else) and write
    ``params`` + ``git_commit`` as the new manifest before any part. ``folder_option``: the
    CLI option that names the folder (the mismatch message says to choose another)."""
    path = folder / MANIFEST
    if resume and path.exists():
        why = _mismatch(path, params, names, folder_option)
        if why is not None:
            raise ResumeMismatchError(why)
        return
    folder.mkdir(parents=True, exist_ok=True)
    for f in sorted({f for pattern in (MANIFEST, *ours) for f in folder.glob(pattern)}):
        if f.is_file():
            f.unlink()
    manifest = {**params, "git_commit": git_commit()}
    atomic_write(path, (json.dumps(manifest, indent=2) + "\n").encode())


def first_difference(got: Any, want: Mapping[str, Any]) -> str:
    """``key X, not Y`` for the first key of ``want`` that ``got`` (a mapping) differs in."""
    got = got if isinstance(got, dict) else {}
    for key, value in want.items():
        if got.get(key) != value:
            return f"{key.replace('_', ' ')} {got.get(key)}, not {value}"
    return "extra keys " + ", ".join(sorted(set(got) - set(want)))
