"""The parts folder of a resumable ``bench frontier`` (issue 22 item 5; docs/cli.md#bench-frontier).

Like a dataset (docs/formats.md#resume) and on ``training.backends.parts``'s manifest and part
files: ``manifest.json`` first (``identity``: every argument a number depends on, the policy
files' content digests, the parts format and the package version), then per (rung, profile)
``sbs-<rung>-<profile>.json`` (the SBS record, ``SingleBest.to_dict``) and per finished chunk
``held-out-<rung>-<profile>-LO-HI.json`` (its ``CaseRow``s), each written atomically with a
``.sha256`` sidecar and recording its run. JSON keeps every float exactly, so a resumed run's
result equals an uninterrupted one's (the ms too: they are the stored ones).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from assemblyzoo import __version__
from assemblyzoo.training.backends.parts import prepare_folder, read_verified, write_part
from assemblyzoo.training.experiments.frontier_bench import CaseRow, FrontierArgs, Score

FORMAT = "assemblyzoo-frontier-parts"
FORMAT_VERSION = 1
OPTIONS = {"rungs": "--rungs", "profiles": "--profiles", "cases": "--cases", "seed": "--seed",
           "train_cases": "--train-cases", "cpsat_limits": "--cpsat-limits",
           "rollout_budgets": "--rollout-budgets", "policies": "--policy", "chunk": "--chunk"}
"""the CLI option of each manifest key (a mismatch names it)"""
OURS = ("sbs-*.json", "held-out-*.json", "*.sha256", "*.tmp")


def identity(args: FrontierArgs) -> dict[str, Any]:
    """The manifest: the arguments as JSON reads them back, each policy file's sha256 by method
    name (not its path: a moved file is the same policy), the parts format, the version."""
    policies = {f"policy:{Path(f).stem}": hashlib.sha256(Path(f).read_bytes()).hexdigest()
                for f in args.policy_files}
    return {"format": FORMAT, "format_version": FORMAT_VERSION,
            "package_version": __version__, "rungs": list(args.rungs),
            "profiles": list(args.profiles), "cases": args.cases, "seed": args.seed,
            "train_cases": args.train_cases, "cpsat_limits": list(args.cpsat_limits),
            "rollout_budgets": list(args.rollout_budgets), "policies": policies,
            "chunk": args.chunk}


def _plain(v: Any) -> Any:
    """A numpy scalar of a score (``np.float64``, ``np.bool_``) as the Python value JSON takes."""
    item = getattr(v, "item", None)
    if item is None:
        raise TypeError(f"not JSON: {type(v).__name__}")
    return item()


@dataclass
class FrontierParts:
    """One run's parts folder; ``recomputed`` collects ``<file>: <why>`` of each bad part."""

    folder: Path
    run: dict[str, Any]  # identity(args)
    recomputed: list[str] = field(default_factory=list)

    @staticmethod
    def open(folder: str | Path, args: FrontierArgs, resume: bool) -> FrontierParts:
        """Check a resumed run's manifest (``ResumeMismatchError`` naming the option), or clear
        the folder's parts and write a new manifest."""
        parts = FrontierParts(Path(folder), identity(args))
        prepare_folder(parts.folder, parts.run, resume, OPTIONS, OURS, folder_option="--parts")
        return parts

    def _read(self, name: str, meta: dict[str, Any]) -> Any:
        """The ``body`` of part ``name`` when intact and this run's, else None (a bad one is
        noted in ``recomputed``)."""
        path = self.folder / name
        if not path.exists():
            return None
        data, why = read_verified(path)
        doc: Any = None
        if data is not None:
            try:
                doc = json.loads(data)
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                why = f"unreadable ({exc})"
        if doc is not None and (not isinstance(doc, dict) or doc.get("meta") != meta
                                or "body" not in doc):
            doc, why = None, "belongs to another run or chunk"
        if doc is None:
            self.recomputed.append(f"{name}: {why}")
            return None
        return doc["body"]

    def _write(self, name: str, meta: dict[str, Any], body: Any) -> None:
        write_part(self.folder / name,
                   json.dumps({"meta": meta, "body": body}, default=_plain).encode())

    def _meta(self, stage: str, rung: str, profile: str, **extra: int) -> dict[str, Any]:
        return {"run": self.run, "stage": stage, "rung": rung, "profile": profile, **extra}

    def read_sbs(self, rung: str, profile: str) -> Any:
        """The stored ``SingleBest`` of (rung, profile), or None."""
        from assemblyzoo.policies.single_best import SingleBest

        name = f"sbs-{rung}-{profile}.json"
        body = self._read(name, self._meta("sbs", rung, profile))
        if body is None:
            return None
        try:
            return SingleBest.from_dict(body)
        except ValueError as exc:
            self.recomputed.append(f"{name}: {exc}")
            return None

    def write_sbs(self, rung: str, profile: str, sbs: Any) -> None:
        self._write(f"sbs-{rung}-{profile}.json", self._meta("sbs", rung, profile),
                    sbs.to_dict())

    @staticmethod
    def rows_name(rung: str, profile: str, lo: int, hi: int) -> str:
        return f"held-out-{rung}-{profile}-{lo:07d}-{hi:07d}.json"

    def read_rows(self, rung: str, profile: str, lo: int, hi: int,
                  methods: Sequence[str]) -> list[CaseRow] | None:
        """The stored rows of held-out cases LO..HI-1, or None (missing or bad)."""
        name = self.rows_name(rung, profile, lo, hi)
        body = self._read(name, self._meta("held-out", rung, profile, lo=lo, hi=hi))
        if body is None:
            return None
        try:
            rows = [CaseRow(int(r["case"]), int(r["seed"]), int(r["tasks"]),
                            {k: Score(**s) for k, s in r["scores"].items()}) for r in body]
        except (TypeError, KeyError, ValueError, AttributeError) as exc:
            self.recomputed.append(f"{name}: not case rows ({type(exc).__name__}: {exc})")
            return None
        if [r.case for r in rows] != list(range(lo, hi)) or any(
                list(r.scores) != list(methods) for r in rows):
            self.recomputed.append(f"{name}: holds other cases or methods than "
                                   f"{lo}..{hi - 1} of this run")
            return None
        return rows

    def write_rows(self, rung: str, profile: str, lo: int, hi: int,
                   rows: Sequence[CaseRow]) -> None:
        self._write(self.rows_name(rung, profile, lo, hi),
                    self._meta("held-out", rung, profile, lo=lo, hi=hi),
                    [asdict(r) for r in rows])
