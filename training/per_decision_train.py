"""The per-decision SPIA policy trained by DAgger on a backend, resumably (issue 14 item 5).

``policies.per_decision.dagger`` on ``spia_process``, base heuristic the SBS of the training
cases (``policies/single_best.SingleBest.of``: argmax of the mean eq. 5.3 efficiency of the 32
fixed heuristics, seed B §5.4.2; the summary and the policy file record it), but with the
efficiencies and each iteration's labels computed per chunk of cases on a ``training.backends``
backend (the policy travels as its ``to_dict`` document) and put back in case order: the same
policy whatever the backend, workers or completion order. With ``out_dir`` it resumes like a dataset
(docs/formats.md#resume): ``manifest.json`` first, then each chunk atomically as
``<stage>-LO-HI.npz`` (stage ``sbs``, ``itI`` or, for expert iterations, ``eiK``; it records its
run, stage and roll-in policy) with a ``.sha256`` sidecar; the manifest and part files are
``training.backends.parts``'s, shared with the SPIA dataset (issue 15).
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo import __version__
from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.envs.wing.ladder import parse_rung, rung_case
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.policies.expert_iteration import HeuristicPolicy, policy_process
from assemblyzoo.policies.origin import PolicyOrigin
from assemblyzoo.policies.per_decision import (
    MODEL_FEATURES,
    DecisionRows,
    PerDecisionPolicy,
    collect,
    spia_process,
)
from assemblyzoo.policies.per_decision_files import LEARNERS, policy_from_dict
from assemblyzoo.policies.single_best import SingleBest
from assemblyzoo.provenance import provenance
from assemblyzoo.training.backends import Backend, LocalBackend
from assemblyzoo.training.backends.parts import (
    MANIFEST,
    ResumeMismatchError,
    prepare_folder,
    read_verified,
    write_part,
)
from assemblyzoo.training.datasets.spia_dataset import case_seed
from assemblyzoo.training.single_best import case_efficiencies

FORMAT = "assemblyzoo-per-decision-train-parts"
FORMAT_VERSION = 1
PROFILES: tuple[str, ...] = CH5_PROFILE_NAMES
Parts = dict[str, NDArray[Any]]  # one chunk's arrays: cases, and eff or x, y, sizes, case_rows
__all__ = ["MANIFEST", "PerDecisionTrainArgs", "ResumeMismatchError", "train_per_decision"]


@dataclass(frozen=True, slots=True)
class PerDecisionTrainArgs:
    """What the trained policy depends on (a resumed run must match all of it)."""

    profile: str = "ch5-1"
    """failure profile set of the cases (seed B Table 5.1: ch5-1, ch5-2)"""
    cases: int = 200
    """training cases"""
    first_case: int = 200
    """index of the first training case (``bench per-decision`` holds out 0..N-1)"""
    seed: int = 0
    """dataset seed: case c is failure instance ``case_seed(seed, first_case + c)``"""
    iterations: int = 3
    """DAgger iterations (the first rolls in with the expert)"""
    chunk: int = 10
    """cases per task and per part file"""
    rung: str = "S"
    """the size-ladder rung of the cases (``envs/wing/ladder.py``; S: the mock wing)"""
    learner: str = "extra-trees"
    """the regressor of the outcomes' regret: ``extra-trees`` or ``neural``
    (``policies/per_decision_files.LEARNERS``)"""
    expert_iterations: int = 0
    """expert iterations after the DAgger ones: the expert is the fortified rollout over the
    current policy (``policies/expert_iteration``), not over the SBS"""
    validation_cases: int = 0
    """cases right after the training ones on which every iterate plays; the best of them is
    the policy returned (DAgger's rule, Ross et al. 2011: the best iterate on validation).
    0: the last iterate"""

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise ValueError(f"learner must be one of {LEARNERS}, got {self.learner!r}")
        if self.expert_iterations < 0:
            raise ValueError(f"expert_iterations must be >= 0, got {self.expert_iterations}")
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {PROFILES}, got {self.profile!r}")
        if parse_rung(self.rung).name != self.rung:
            raise ValueError(f"rung {self.rung!r}: give it as {parse_rung(self.rung).name!r}")
        for name, low in (("cases", 1), ("iterations", 1), ("chunk", 1), ("first_case", 0),
                          ("validation_cases", 0)):
            if getattr(self, name) < low:
                raise ValueError(f"{name} must be >= {low}, got {getattr(self, name)}")

    def identity(self) -> dict[str, Any]:
        """The manifest: every parameter, the parts format and the package version. The
        validation cases are not in it: no part depends on them, so a run resumes with
        another count (and a manifest from before the option still matches)."""
        own = {k: v for k, v in asdict(self).items() if k != "validation_cases"}
        return {"format": FORMAT, "format_version": FORMAT_VERSION,
                "package_version": __version__, **own}


def heuristic_efficiencies(task: tuple[str, int, int, int, str]) -> Parts:
    """Eq. 5.3 efficiency of every fixed heuristic on cases LO..HI-1: ``eff`` (HI-LO, 32)
    (``training/single_best.case_efficiencies``, the SBS's one source)."""
    return case_efficiencies(task)


def label_chunk(task: tuple[str, int, int, int, str, int],
                policy_doc: dict[str, Any] | None = None) -> Parts:
    """``collect``'s rows of cases LO..HI-1 of (profile, seed, LO, HI, rung, SBS), rolled in by
    the expert or ``policy_doc``'s policy: ``x`` (n, 54), ``y`` (n,) regret (h), ``sizes``
    (decisions,), ``case_rows`` (HI-LO,)."""
    return _labels(task, policy_doc, expert=False)


def expert_label_chunk(task: tuple[str, int, int, int, str, int],
                       policy_doc: dict[str, Any] | None) -> Parts:
    """``label_chunk`` of an expert iteration: rolled in by ``policy_doc``'s policy, each
    outcome valued by its completion by that policy or by the SBS heuristic, whichever is
    better (``expert_iteration.policy_process``, the fortified expert's values)."""
    return _labels(task, policy_doc, expert=True)


def validation_chunk(task: tuple[str, int, int, int, str], policy_doc: dict[str, Any]
                     ) -> NDArray[np.float64]:
    """Eq. 5.3 efficiency of ``policy_doc``'s policy playing cases LO..HI-1 of (profile,
    seed, LO, HI, rung) alone (the validation score of an iterate)."""
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    profile, seed, lo, hi, rung = task
    policy = policy_from_dict(policy_doc)
    out = []
    for c in range(lo, hi):
        case = rung_case(rung, profile, case_seed(seed, c))
        result, _ = policy.play(case.problem)
        out.append(efficiency_eq_5_3(case, result.makespan, result.tool_changes))
    return np.asarray(out, dtype=np.float64)


def _labels(task: tuple[str, int, int, int, str, int], policy_doc: dict[str, Any] | None,
            expert: bool) -> Parts:
    profile, seed, lo, hi, rung, sbs = task
    policy = None if policy_doc is None else policy_from_dict(policy_doc)
    chooser = None if policy is None else (  # ``dagger``'s roll-in chooser
        lambda state, opts, feats: int(np.argmin(policy.predict(feats))))
    problems = [rung_case(rung, profile, case_seed(seed, c)).problem for c in range(lo, hi)]
    if expert:
        if policy is None:
            raise ValueError("an expert iteration needs the policy it improves")
        process = policy_process(problems, policy, fortify=(HeuristicPolicy(sbs),), tie=sbs)
    else:
        process = spia_process(problems, base=sbs)
    rows = DecisionRows()
    per_case = [collect(process, [i], rows, chooser) for i in range(len(problems))]
    x = np.vstack(rows.x) if rows.x else np.empty((0, len(MODEL_FEATURES)))
    return {"cases": np.arange(lo, hi), "x": x, "y": np.asarray(rows.y, dtype=np.float64),
            "sizes": np.bincount(np.asarray(rows.group, dtype=np.int64)),
            "case_rows": np.asarray(per_case, dtype=np.int64)}


def _flaw(stage: str, arrays: Parts, lo: int, hi: int) -> str | None:
    """What is wrong with one chunk's arrays (None when they are whole)."""
    keys = ("cases", "eff") if stage == "sbs" else ("cases", "x", "y", "sizes", "case_rows")
    if any(k not in arrays for k in keys):
        return f"missing arrays (needs {', '.join(keys)})"
    if not np.array_equal(arrays["cases"], np.arange(lo, hi)):
        return f"holds cases other than {lo}..{hi - 1}"
    if stage == "sbs":
        return None if arrays["eff"].shape == (hi - lo, N_HEURISTICS) else "eff of wrong shape"
    n = len(arrays["y"])
    ok = arrays["x"].shape == (n, len(MODEL_FEATURES)) and len(arrays["case_rows"]) == hi - lo
    ok = ok and int(arrays["sizes"].sum()) == n == int(arrays["case_rows"].sum())
    return None if ok else "rows of inconsistent sizes"


def _write_part(path: Path, arrays: Parts, meta: dict[str, Any]) -> None:
    buf, named = io.BytesIO(), dict[str, Any](arrays)  # Any: numpy's stub takes **kw as bool
    np.savez_compressed(buf, meta=np.array(json.dumps(meta, sort_keys=True)), **named)
    write_part(path, buf.getvalue())


def _read_part(path: Path, meta: dict[str, Any]) -> tuple[Parts | None, str | None]:
    """(arrays, None) for an intact part of this run, (None, why) for a bad one."""
    data, why = read_verified(path)
    if data is None:
        return None, why
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        return None, f"unreadable ({exc})"
    if "meta" not in arrays or json.loads(str(arrays.pop("meta"))) != meta:
        return None, "belongs to another run, stage or roll-in policy"
    flaw = _flaw(meta["stage"], arrays, meta["lo"], meta["hi"])
    return (None, flaw) if flaw else (arrays, None)


def _prepare(parts: Path, identity: dict[str, Any], resume: bool) -> None:
    """Check a resumed run's manifest, or clear the folder's parts and write a new one."""
    names = {f.name: "--" + f.name.replace("_", "-") for f in fields(PerDecisionTrainArgs)}
    prepare_folder(parts, identity, resume, names, ("*.npz", "*.sha256", "*.tmp"))


def make_learner(learner: str, sbs: int, seed: int) -> Any:
    """An unfitted policy of ``learner`` whose base (ties, the expert's completions) is the
    SBS; the neural scorer's weights and batches are seeded by the dataset ``seed``."""
    if learner == "neural":
        from assemblyzoo.policies.neural_scorer import NeuralPerDecisionPolicy

        return NeuralPerDecisionPolicy(base=sbs, random_state=seed)
    return PerDecisionPolicy(base=sbs)


def origin_of(args: PerDecisionTrainArgs, sbs: SingleBest) -> PolicyOrigin:
    """The policy file's provenance: the training cases of ``args``, their SBS, this code."""
    return PolicyOrigin(args.profile, args.rung, args.seed, args.first_case, args.cases, sbs,
                        package=provenance())


def train_per_decision(args: PerDecisionTrainArgs, backend: Backend | None = None,
                       out_dir: str | Path | None = None, resume: bool = False,
                       progress: Callable[[int], None] | None = None,
                       policy_path: str | Path | None = None,
                       on_iteration: Callable[[int, Any, int], None] | None = None
                       ) -> tuple[Any, dict[str, Any]]:
    """The DAgger policy of ``args`` on ``backend`` (default: this process) and a summary;
    with ``args.expert_iterations``, that many expert iterations follow (stages ``eiK``).

    ``out_dir`` keeps the manifest and parts; ``resume=True`` refuses another run's manifest
    (``ResumeMismatchError``), recomputes bad parts (``summary["recomputed_parts"]``). The policy
    goes to ``policy_path`` (default ``out_dir/policy.json``); ``progress(n)``: n more cases
    done, of cases * (iterations + expert iterations + 1); ``on_iteration(it, policy, rows)``
    after each iteration's fit (``dagger``'s ``progress``: the learning curve of
    ``bench per-decision``)."""
    t0 = time.perf_counter()
    rung_case(args.rung, args.profile, case_seed(args.seed, args.first_case))  # forks inherit it
    backend = backend or LocalBackend(1)
    parts, identity = (None if out_dir is None else Path(out_dir)), args.identity()
    if parts is not None:
        _prepare(parts, identity, resume)
    bounds = [(lo, min(lo + args.chunk, args.first_case + args.cases))
              for lo in range(args.first_case, args.first_case + args.cases, args.chunk)]
    reused, recomputed, tick = [0], [], progress or (lambda n: None)

    def stage(name: str, fn: Callable[[Any], Parts], tail: tuple[str | int, ...],
              extra: dict[str, Any]) -> list[Parts]:
        done: dict[int, Parts] = {}
        meta = {"run": identity, "stage": name, **extra}
        where = {lo: parts / f"{name}-{lo:07d}-{hi:07d}.npz" for lo, hi in bounds} if parts else {}
        for lo, hi in bounds:
            if lo in where and where[lo].exists():
                arrays, why = _read_part(where[lo], {**meta, "lo": lo, "hi": hi})
                if arrays is None:
                    recomputed.append(f"{where[lo].name}: {why}")
                    continue
                done[lo], reused[0] = arrays, reused[0] + 1
                tick(hi - lo)
        todo = [(lo, hi) for lo, hi in bounds if lo not in done]
        tasks = [(args.profile, args.seed, lo, hi, *tail) for lo, hi in todo]
        for i, arrays in backend.imap_unordered(fn, tasks):
            lo, hi = todo[i]
            if (flaw := _flaw(name, arrays, lo, hi)) is not None:
                raise RuntimeError(f"{name} task of cases {lo}..{hi - 1} came back wrong: {flaw}")
            done[lo] = arrays
            if where:
                _write_part(where[lo], arrays, {**meta, "lo": lo, "hi": hi})
            tick(hi - lo)
        return [done[lo] for lo, _ in bounds]  # case order, never completion order

    eff = np.vstack([a["eff"] for a in stage("sbs", heuristic_efficiencies, (args.rung,), {})])
    best = SingleBest.of(eff, args.profile, args.seed, args.first_case, args.rung)
    sbs = best.heuristic
    policy, xs, ys, sizes, added = make_learner(args.learner, sbs, args.seed), [], [], [], []
    policy.origin = origin_of(args, best)
    start = args.first_case + args.cases  # the validation cases follow the training ones
    checks = [(args.profile, args.seed, lo, min(lo + args.chunk, start + args.validation_cases),
               args.rung) for lo in range(start, start + args.validation_cases, args.chunk)]
    scores: list[float] = []
    chosen: tuple[int, dict[str, Any]] | None = None  # (iteration, document) of the best
    for it in range(args.iterations + args.expert_iterations):
        doc = None if it == 0 else policy.to_dict()
        digest = doc and hashlib.sha256(json.dumps(PerDecisionPolicy.model_part(doc),
                                                   sort_keys=True).encode()).hexdigest()
        expert = it >= args.iterations  # DAgger's iterations first, then expert iterations
        name = f"ei{it - args.iterations}" if expert else f"it{it}"
        label = expert_label_chunk if expert else label_chunk
        chunks = stage(name, functools.partial(label, policy_doc=doc), (args.rung, sbs),
                       {"sbs": sbs, "policy": digest})
        xs += [a["x"] for a in chunks]
        ys += [a["y"] for a in chunks]
        sizes += [a["sizes"] for a in chunks]
        added.append(int(sum(len(a["y"]) for a in chunks)))
        per_decision = np.concatenate(sizes)
        policy.fit(np.vstack(xs), np.concatenate(ys),
                   np.repeat(np.arange(len(per_decision)), per_decision))
        if checks:
            doc = policy.to_dict()
            done = dict(backend.imap_unordered(functools.partial(validation_chunk,
                                                                 policy_doc=doc), checks))
            scores.append(float(np.mean(np.concatenate([done[i] for i in range(len(checks))]))))
            if chosen is None or scores[-1] > max(scores[:-1]):  # ties: the earlier iterate
                chosen = (it, doc)
        if on_iteration is not None:
            on_iteration(it, policy, int(sum(added)))
    if chosen is not None and chosen[0] != len(scores) - 1:
        origin, policy = policy.origin, policy_from_dict(chosen[1])
        policy.origin = origin
    out = Path(policy_path) if policy_path is not None else (
        parts / "policy.json" if parts is not None else None)
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        policy.save(out.with_name(out.name + ".tmp"))
        os.replace(out.with_name(out.name + ".tmp"), out)
    summary = {"out": None if out is None else str(out), "profile": args.profile,
               "cases": args.cases, "first_case": args.first_case, "seed": args.seed,
               "sbs_heuristic": sbs, "sbs": best.to_dict(), "rung": args.rung,
               "learner": args.learner, "expert_iterations": args.expert_iterations,
               "rows": int(sum(added)), "rows_per_iteration": added,
               "validation": None if not checks else {
                   "cases": args.validation_cases, "first_case": start,
                   "efficiency_per_iteration": scores, "chosen_iteration": chosen[0] + 1
                   if chosen is not None else None},
               "seconds": time.perf_counter() - t0,
               "backend": getattr(backend, "describe", lambda: {"backend": backend.name})(),
               "resumed_parts": reused[0], "recomputed_parts": recomputed}
    return policy, summary
