"""``assemblyzoo bench frontier``: every leftover method on one quality-time frontier, rung by
rung of the size ladder (issue 22; ``envs/wing/ladder.py``, ``training/leftover_methods.py``).

Per rung and failure profile (seed B Table 5.1), held-out cases ``0 .. cases-1`` of dataset
seed ``seed`` (case c is ``rung_case(rung, profile, case_seed(seed, c))``) and training cases
``cases .. cases + train_cases - 1``, on which the rung's SBS is chosen (seed B §5.4.2,
``training/single_best.single_best`` on the rung: the same cases give the same id as in every
other command). Every method of ``leftover_methods.methods_for`` runs on every held-out
case; per method: the mean eq. 5.3 efficiency (seed B §5.3) with its 95 % normal interval
(``per_decision_bench.Z95``), the median wall ms per case (one core per worker), and the mean
gap 1 - bound / makespan to the best lower bound known for the case (the largest of the CP-SAT
runs' bounds). ``optimum`` gives the share of cases each CP-SAT run proved (``proven_fraction``:
a run at the longest limit, hinted or not). ``pareto`` lists the methods that no other method
beats on both mean efficiency and median ms.

Checks (a failure is ``CheckFailed``, a bug): every method's schedule keeps separation and
drills every task once (``leftover_methods.schedule_problems``); no makespan is below a proven
optimum of its case or below any CP-SAT lower bound; two proofs on one case agree.

``cost_exponents`` are the slopes b of ms = a n^b against the leftover task count n
(``training/scale.growth_exponent``) over every case of every rung run: ``spia`` (one SPIA run,
the SBS), ``rollout`` (unbounded) and ``cpsat_first_proof`` (the ms of the shortest unhinted
CP-SAT limit that proved the case; cases never proven are left out and counted in
``cost_exponent_cases``).

The SBS's training cases and the held-out cases run on a ``training.backends`` backend, one
chunk of cases of one (rung, profile) per task; results go back in case order, so only the ms
depend on the backend or the number of workers (CP-SAT runs under deterministic limits with one
worker; a loaded machine can still cut one short: ``leftover_optimum``). With a parts folder
each SBS and each finished chunk is kept (``frontier_parts``), and a resumed run reuses them:
its result is the uninterrupted run's, ms included (they are the stored ones).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from assemblyzoo.progress import progress_bar


@dataclass(frozen=True, slots=True)
class FrontierArgs:
    """Configuration of one frontier benchmark (its CLI options of the same names)."""

    rungs: tuple[str, ...] = ("S", "M")
    """ladder rungs (``ladder.RUNGS``: S, M, L, XL)"""
    profiles: tuple[str, ...] = ("ch5-1",)
    """failure profile sets (seed B Table 5.1)"""
    cases: int = 10
    """held-out cases per rung and profile"""
    seed: int = 0
    """the dataset seed of every case"""
    train_cases: int = 50
    """cases the SBS of each rung and profile is chosen on (after the held-out ones)"""
    cpsat_limits: tuple[float, ...] = (1.0, 10.0)
    """s of CP-SAT per case, one run (hinted and unhinted) per limit"""
    rollout_budgets: tuple[int, ...] = (64,)
    """completion budgets of the bounded rollouts (the unbounded one always runs)"""
    policy_files: tuple[str, ...] = ()
    """per-decision policy files (``train per-decision``), one method each"""
    chunk: int = 1
    """held-out cases per backend task (no number but the ms depends on it)"""

    def __post_init__(self) -> None:
        from assemblyzoo.envs.wing.failures import CH5_PROFILE_NAMES
        from assemblyzoo.envs.wing.ladder import RUNGS

        for name in ("cases", "train_cases", "chunk"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        for rung in self.rungs:
            if rung not in RUNGS:
                raise ValueError(f"unknown rung {rung!r}; choose from {', '.join(RUNGS)}")
        for profile in self.profiles:
            if profile not in CH5_PROFILE_NAMES:
                raise ValueError(f"unknown Ch. 5 profile {profile!r}; choose from "
                                 f"{', '.join(CH5_PROFILE_NAMES)}")
        if not self.rungs or not self.profiles:
            raise ValueError("give at least one rung and one profile")
        for name in ("rungs", "profiles"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise ValueError(f"{name}: each once, got {', '.join(values)}")
        self.methods()  # limits, budgets, names

    def methods(self) -> list[Any]:
        from assemblyzoo.training.leftover_methods import methods_for

        return methods_for(self.cpsat_limits, self.rollout_budgets, self.policy_files)


@dataclass(frozen=True, slots=True)
class Score:
    """One method on one case, without its schedule (what a worker sends back)."""

    efficiency: float
    makespan: float  # s, eq. 5.1
    ms: float
    lower_bound: float | None  # s
    proven: bool | None


@dataclass(frozen=True, slots=True)
class CaseRow:
    """Every method on one held-out case."""

    case: int  # index c of the dataset seed
    seed: int  # its failure instance, case_seed(seed, c)
    tasks: int  # leftover tasks, len(case.cities)
    scores: dict[str, Score]


def read_policies(files: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Each policy file's document by method name (``policy:<stem>``); a missing or invalid
    file is a one-line ``UsageError`` naming it (before any work)."""
    import json
    from pathlib import Path

    from assemblyzoo.errors import UsageError
    from assemblyzoo.policies.per_decision_files import policy_from_dict

    out = {}
    for f in files:
        path = Path(f)
        if not path.is_file():
            raise UsageError(f"--policy {f}: no such file")
        try:
            doc = json.loads(path.read_text())
            policy_from_dict(doc)
        except (ValueError, UnicodeDecodeError) as exc:
            raise UsageError(f"--policy {f}: not a per-decision policy file ({exc})",
                             hint="write it with `assemblyzoo train per-decision`") from None
        name = f"policy:{path.stem}"
        if name in out:
            raise UsageError(f"--policy {f}: another file has the stem {path.stem!r}",
                             hint="rename one: each policy's method is named policy:<stem>")
        out[name] = doc
    return out


def _context(rung: str, sbs: int, policies: dict[str, dict[str, Any]]) -> Any:
    from assemblyzoo.training.leftover_methods import method_context

    return method_context(rung, sbs, policies)


def _warm_up(methods: Sequence[Any], ctx: Any, profile: str) -> None:
    """Run every kind once on a small mock-wing case, so that no timing includes compiling
    or loading the numba kernels (a fresh process) or importing CP-SAT."""
    from dataclasses import replace

    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.training.leftover_methods import method_context

    case = rung_case("S", profile, 0)
    small = method_context("S", ctx.sbs, ctx.policies)
    seen: set[str] = set()
    for m in methods:
        if m.kind in seen and m.kind != "policy":
            continue
        seen.add(m.kind)
        if m.kind == "vbs":
            continue  # the fixed runs warm it
        quick = replace(m, budget=0.2) if m.kind.startswith("cpsat") else (
            replace(m, budget=2) if m.kind == "rollout" else m)
        quick.run(case, small)


def _held_out_chunk(task: tuple[str, str, int, int, tuple[Any, ...], dict[str, Any], int, int]
                    ) -> list[CaseRow]:
    """Every method on held-out cases LO..HI-1 of one rung and profile, each schedule checked
    (``schedule_problems``); the scores without the schedules."""
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.errors import CheckFailed
    from assemblyzoo.training.datasets.spia_dataset import case_seed
    from assemblyzoo.training.leftover_methods import run_methods, schedule_problems

    rung, profile, seed, sbs, methods, policies, lo, hi = task
    ctx = _context(rung, sbs, policies)
    _warm_up(methods, ctx, profile)
    rows = []
    for c in range(lo, hi):
        instance = case_seed(seed, c)
        case = rung_case(rung, profile, instance)
        results = run_methods(case, methods, ctx)
        for name, r in results.items():
            problems = schedule_problems(case, r.schedule)
            if problems:
                raise CheckFailed(f"{name} on rung {rung} {profile} case {c}: "
                                  + "; ".join(problems))
        rows.append(CaseRow(c, instance, len(case.cities), {
            k: Score(r.efficiency, r.makespan, r.ms, r.lower_bound, r.proven)
            for k, r in results.items()}))
    return rows


def _chunks(lo: int, hi: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, hi)) for a in range(lo, hi, size)]


def rung_single_best(args: FrontierArgs, backend: Any, progress: bool = False,
                     parts: Any = None) -> dict[tuple[str, str], Any]:
    """The SBS (``SingleBest``) of every (rung, profile) on its training cases, by
    ``training/single_best.single_best`` (the one SBS of every command); with ``parts`` (a
    ``frontier_parts.FrontierParts``) each is read from, or else written to, the folder."""
    from assemblyzoo.training.single_best import TrainingCases, single_best

    out = {}
    with progress_bar(total=len(args.rungs) * len(args.profiles) * args.train_cases,
                      enabled=progress, desc="frontier SBS training cases", unit="cases") as bar:
        for r in args.rungs:
            for p in args.profiles:
                stored = None if parts is None else parts.read_sbs(r, p)
                if stored is None:
                    cases = TrainingCases(args.seed, args.cases, args.train_cases, r)
                    stored = single_best(p, cases, backend)
                    if parts is not None:
                        parts.write_sbs(r, p, stored)
                out[(r, p)] = stored
                bar.update(args.train_cases)
                bar.set_postfix_str(f"rung {r} {p}")
    return out


def run_benchmark(args: FrontierArgs, progress: bool = False, backend: Any = None,
                  parts: str | Path | None = None, resume: bool = False) -> dict[str, Any]:
    """The JSON-ready result (module docstring) on ``backend`` (default: this process).

    ``parts``: a folder that keeps the manifest, each SBS and each finished chunk
    (``frontier_parts``); ``resume=True`` refuses another run's manifest
    (``ResumeMismatchError``), reuses the intact parts (``meta.resumed_parts``) and recomputes
    the bad ones (``meta.recomputed_parts``); the result is the uninterrupted run's."""
    from assemblyzoo.provenance import provenance
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.experiments.frontier_parts import FrontierParts

    clock = time.perf_counter()
    backend = backend or LocalBackend(1)
    methods = tuple(args.methods())
    policies = read_policies(args.policy_files)
    store = None if parts is None else FrontierParts.open(parts, args, resume)
    sbs = rung_single_best(args, backend, progress, store)
    keys = list(sbs)
    tasks = [(r, p, args.seed, sbs[(r, p)].heuristic, methods, policies, lo, hi)
             for r, p in keys for lo, hi in _chunks(0, args.cases, args.chunk)]
    names = [m.name for m in methods]
    done: dict[int, list[CaseRow]] = {}
    for i, t in enumerate(tasks):
        stored = None if store is None else store.read_rows(t[0], t[1], t[6], t[7], names)
        if stored is not None:
            done[i] = stored
    todo = [i for i in range(len(tasks)) if i not in done]
    with progress_bar(total=len(keys) * args.cases, enabled=progress,
                      desc="frontier held-out cases", unit="cases") as bar:
        bar.update(sum(len(rows) for rows in done.values()))
        for j, rows in backend.imap_unordered(_held_out_chunk, [tasks[i] for i in todo]):
            i = todo[j]
            done[i] = rows
            if store is not None:
                store.write_rows(tasks[i][0], tasks[i][1], tasks[i][6], tasks[i][7], rows)
            bar.update(len(rows))
            bar.set_postfix_str(f"rung {tasks[i][0]} {tasks[i][1]} cases {rows[0].case}.."
                                f"{rows[-1].case}")
    blocks = {(r, p): [row for i, t in enumerate(tasks) if t[:2] == (r, p) for row in done[i]]
              for r, p in keys}
    result = assemble(blocks, sbs, methods, args.seed)
    result["meta"] = {
        "args": _jsonable(asdict(args)), **provenance(),
        "backend": backend.name, "workers": backend.workers,
        "methods": [m.name for m in methods],
        "seconds": time.perf_counter() - clock, "warnings": _policy_warnings(policies, args),
        "parts": None if store is None else str(store.folder),
        "resumed_parts": len(tasks) - len(todo),
        "recomputed_parts": [] if store is None else store.recomputed}
    return result


def assemble(blocks: dict[tuple[str, str], list[CaseRow]], sbs: dict[tuple[str, str], Any],
             methods: Sequence[Any], seed: int) -> dict[str, Any]:
    """The result's ``rungs`` (one ``rung_result`` per (rung, profile) of ``blocks``, in its
    order) and the cost exponents over every row of them all (without ``meta``)."""
    from assemblyzoo.training.experiments.frontier_stats import rung_result
    from assemblyzoo.training.scale import growth_exponent

    rungs: dict[str, dict[str, Any]] = {}
    for (r, p), rows in blocks.items():
        rungs.setdefault(r, {})[p] = rung_result(r, p, rows, methods, sbs[(r, p)], seed)
    every = [row for rows in blocks.values() for row in rows]
    exponents, counts = _cost_exponents(every, methods, growth_exponent)
    return {"benchmark": "frontier", "rungs": rungs, "cost_exponents": exponents,
            "cost_exponent_cases": counts}


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, tuple | list):
        return [_jsonable(x) for x in v]
    return v


def _policy_warnings(policies: dict[str, dict[str, Any]], args: FrontierArgs) -> list[str]:
    """A policy trained on another profile or rung than one it runs on (it still runs: a
    frontier measures how it carries over)."""
    from assemblyzoo.policies.per_decision_files import policy_from_dict

    out = []
    for name, doc in policies.items():
        origin = policy_from_dict(doc).origin
        for r in args.rungs:
            for p in args.profiles:
                why = None if origin is None else origin.mismatch(p, r)
                if why:
                    out.append(f"{name} on rung {r} {p}: {why}")
    return out


def _cost_exponents(rows: Sequence[CaseRow], methods: Sequence[Any], fit: Any
                    ) -> tuple[dict[str, float | None], dict[str, int]]:
    """The fitted slopes of log ms on log tasks (module docstring) and their case counts."""
    cpsat = sorted((m for m in methods if m.kind == "cpsat"), key=lambda m: float(m.budget))
    first: list[tuple[int, float]] = []
    never = 0
    for row in rows:
        proof = next((row.scores[m.name].ms for m in cpsat if row.scores[m.name].proven), None)
        if proof is None:
            never += bool(cpsat)
        else:
            first.append((row.tasks, proof))
    n = [row.tasks for row in rows]
    exps = {"spia": fit(n, [row.scores["sbs"].ms for row in rows]),
            "rollout": fit(n, [row.scores["rollout"].ms for row in rows]),
            "cpsat_first_proof": fit([a for a, _ in first], [b for _, b in first])
            if first else None}
    return exps, {"spia": len(rows), "rollout": len(rows), "cpsat_first_proof": len(first),
                  "cpsat_never_proven": never}


def format_table(result: dict[str, Any]) -> str:
    """One table per rung and profile (method, efficiency ± CI, ms, gap, proven, Pareto),
    then the cost exponents."""
    from assemblyzoo.training.experiments.frontier_stats import table_lines

    lines: list[str] = []
    for rung, by_profile in result["rungs"].items():
        for profile, block in by_profile.items():
            lines += table_lines(rung, profile, block) + [""]
    e, c = result["cost_exponents"], result["cost_exponent_cases"]

    def f(v: float | None) -> str:
        return "–" if v is None else f"{v:.2f}"

    lines.append(f"cost exponents (ms ~ tasks^b over {c['spia']} cases): SPIA (SBS) "
                 f"{f(e['spia'])}, rollout {f(e['rollout'])}, CP-SAT to first proof "
                 f"{f(e['cpsat_first_proof'])} ({c['cpsat_first_proof']} cases proven, "
                 f"{c['cpsat_never_proven']} never proven, left out)")
    lines += [f"warning: {w}" for w in result["meta"]["warnings"]]
    return "\n".join(lines)
