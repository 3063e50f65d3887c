"""``bench frontier --merge DIR ...``: one frontier from the parts folders of separate runs.

The rungs of the size ladder differ in cost by orders of magnitude (docs/wing-cell.md#size-ladder),
so a user runs them apart: rung S with 40 cases in minutes, rung L with 10 overnight or on another
machine, each with ``--parts DIR`` (``frontier_parts``). Merging reads every folder's manifest,
SBS records and held-out rows, and assembles the result that one run over all of them would give
(``frontier_bench.assemble``): each (rung, profile) block as its own run computed it, and the cost
exponents fitted over the rows of every rung (the only figures that need more than one rung).

The folders must agree on what makes a method (the seed, the CP-SAT limits, the rollout budgets,
the policy files by content digest) and may differ in rungs, profiles, cases, training cases and
chunk; a (rung, profile) in two folders, a folder with a missing or damaged chunk, or another
method set is a one-line ``ValueError`` naming the folder and what to do.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from assemblyzoo.training.backends.parts import MANIFEST
from assemblyzoo.training.experiments.frontier_bench import CaseRow, _chunks, _jsonable, assemble
from assemblyzoo.training.experiments.frontier_parts import FORMAT, FrontierParts

#: manifest keys every merged folder shares: they define the methods and the cases' seeds
SHARED = ("format", "format_version", "seed", "cpsat_limits", "rollout_budgets", "policies")


def _manifest(folder: Path) -> dict[str, Any]:
    path = folder / MANIFEST
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        raise ValueError(f"{folder}: no readable {MANIFEST} (not a `bench frontier --parts` "
                         f"folder)") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{folder}: {MANIFEST} is not a frontier parts manifest")
    return doc


def _methods(run: dict[str, Any]) -> list[Any]:
    """The run's method table: policy methods by their recorded names (the files need not be
    here: their rows are stored)."""
    from assemblyzoo.training.leftover_methods import methods_for

    files = [f"{name.removeprefix('policy:')}.json" for name in run["policies"]]
    return methods_for(run["cpsat_limits"], run["rollout_budgets"], files)


def merge_parts(folders: Sequence[str | Path]) -> dict[str, Any]:
    """The frontier result of the finished runs whose parts are in ``folders`` (module
    docstring); ``meta.merged_from`` lists each folder with its run's options and commit."""
    if not folders:
        raise ValueError("give at least one parts folder")
    blocks: dict[tuple[str, str], list[CaseRow]] = {}
    sbs: dict[tuple[str, str], Any] = {}
    first: dict[str, Any] | None = None
    sources = []
    for name in folders:
        folder = Path(name)
        manifest = _manifest(folder)
        run = {k: v for k, v in manifest.items() if k != "git_commit"}
        if first is None:
            first = run
        differ = next((k for k in SHARED if run.get(k) != first.get(k)), None)
        if differ is not None:
            raise ValueError(f"{folder}: its {differ.replace('_', ' ')} differs from "
                             f"{folders[0]}'s; merge runs of one method set only")
        methods = _methods(run)
        store = FrontierParts(folder, run)
        names = [m.name for m in methods]
        for rung in run["rungs"]:
            for profile in run["profiles"]:
                if (rung, profile) in blocks:
                    raise ValueError(f"{folder}: rung {rung} {profile} is in an earlier folder "
                                     f"too; merge each (rung, profile) once")
                sbs[(rung, profile)] = store.read_sbs(rung, profile)
                rows: list[CaseRow] = []
                for lo, hi in _chunks(0, run["cases"], run["chunk"]):
                    got = store.read_rows(rung, profile, lo, hi, names)
                    if got is None or sbs[(rung, profile)] is None:
                        raise ValueError(f"{folder}: rung {rung} {profile} is unfinished or "
                                         f"damaged at cases {lo}..{hi - 1}; finish it with "
                                         f"`bench frontier ... --parts {folder} --resume`")
                    rows += got
                blocks[(rung, profile)] = rows
        sources.append({"folder": str(folder), "git_commit": manifest.get("git_commit"),
                        "args": _jsonable({k: run[k] for k in (
                            "rungs", "profiles", "cases", "train_cases", "chunk")})})
    assert first is not None
    from assemblyzoo.provenance import provenance

    result = assemble(blocks, sbs, _methods(first), int(first["seed"]))
    result["meta"] = {"merged_from": sources, **provenance(),
                      "methods": [m.name for m in _methods(first)],
                      "seed": first["seed"], "cpsat_limits": first["cpsat_limits"],
                      "rollout_budgets": first["rollout_budgets"],
                      "policies": first["policies"], "warnings": [], "recomputed_parts": []}
    return result
