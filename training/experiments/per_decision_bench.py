"""``assemblyzoo bench per-decision``: per-decision heuristic selection against the per-case
oracle of fixed heuristics (issue 14), on held-out leftover cases of seed B Ch. 5.

Cases ``0 .. cases-1`` of ``case_seed(seed, ·)`` are held out; the training cases are the
next ``train_cases`` indices (or from ``first_train_case`` on), so no held-out seed is ever
trained on. On the training cases
the SBS (best mean of the 32 fixed heuristics) is found and the learned per-decision policy
(``policies/per_decision.py``) is trained by DAgger on one-step rollout values with the SBS as
base. On every held-out case: the Table 5.4 baseline, the SBS, the VBS (per-case best of the
32), the fortified one-step rollout with the SBS as base (``planners/scheduling/rollout.py``),
and the learned policy; on the first ``optimum_cases`` cases also the CP-SAT optimum of the
case (``leftover_oracle``) when it is available. ``closed_gap_vs_vbs`` is
(method - SBS) / (VBS - SBS) on mean efficiency; times are per case, on one core.

Every mean is over one set of cases, and methods are compared only on the same cases (issue
26): ``methods`` and ``closed_gap_vs_vbs`` cover every held-out case and the methods run on
all of them; the optimum, run on the first ``optimum_cases`` only, is reported in the
``optimum`` block beside every other method on those same cases (``optimum.methods``,
``optimum.closed_gap_vs_vbs``, ``optimum.method_efficiency_mean``), never beside means over
all of them. ``sbs`` is the SBS record (``policies/single_best.py``): the id and the training
cases it was chosen on, as ``train per-decision`` and ``evaluate --policy sbs`` compute it.

Every phase runs on a ``training.backends`` backend: the SBS efficiencies and each DAgger
iteration's labels (``training/per_decision_train.py``, the same policy whatever the workers),
the learning curve, the MaskablePPO trainings (one task per profile, torch on one thread) and
the held-out cases (``chunk`` per task). ``run_profiles`` runs several profiles' benches with
their phases side by side (the main job's two profiles); results are put back in case order,
so no number depends on the backend or the number of workers.
"""

from __future__ import annotations

import io
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from assemblyzoo.progress import progress_bar
from assemblyzoo.training.experiments.per_decision_table import (
    METHODS,
    SUBSET_METHODS,
    _on_cases,
    _optimum_summary,
)
from assemblyzoo.training.experiments.per_decision_table import Z95 as Z95
from assemblyzoo.training.experiments.per_decision_table import format_table as format_table


@dataclass(frozen=True, slots=True)
class PerDecisionArgs:
    """Configuration of one per-decision benchmark."""

    profile: str = "ch5-1"
    """failure profile set (seed B Table 5.1)"""
    cases: int = 200
    """held-out cases"""
    seed: int = 0
    """the dataset seed of every case"""
    train_cases: int = 200
    """cases the SBS is chosen on and the policy is trained on (disjoint from the held-out)"""
    dagger_iterations: int = 3
    """DAgger iterations (the first rolls in with the expert)"""
    optimum_cases: int = 0
    """held-out cases on which the CP-SAT optimum is also computed"""
    optimum_limit: float = 30.0
    """s of CP-SAT per case"""
    curve: bool = False
    """also score the policy on the held-out cases after every DAgger iteration"""
    rl_steps: int = 100_000
    """MaskablePPO timesteps on wing_auction_v0 (0: no learned_rl), warm-started from the
    DAgger policy (``training/per_decision_rl.py``)"""
    chunk: int = 2
    """cases per backend task (training labels and held-out cases); small, so that a few
    cases still keep every worker busy (no number depends on it)"""
    rung: str = "S"
    """the size-ladder rung of every case (``envs/wing/ladder.py``; S: the mock wing)"""
    learner: str = "extra-trees"
    """the policy's regressor (``train per-decision --learner``)"""
    expert_iterations: int = 0
    """expert iterations after DAgger's (``train per-decision --expert-iterations``); with
    ``curve``, each iteration's expert (the fortified rollout over it) is scored too"""
    validation_cases: int = 0
    """cases after the training ones that pick the best iterate (``train per-decision
    --validation-cases``; 0: the last iterate)"""
    first_train_case: int | None = None
    """index of the first training case (None: ``cases``, right after the held-out ones);
    a later start keeps more cases of the rung held out for ``bench frontier --policy``"""

    def train_start(self) -> int:
        """The first training case's index (never inside the held-out 0..cases-1)."""
        return self.cases if self.first_train_case is None else self.first_train_case

    def __post_init__(self) -> None:
        for name in ("cases", "train_cases", "chunk"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.train_start() < self.cases:
            raise ValueError(f"first_train_case {self.first_train_case} is inside the held-out "
                             f"cases 0..{self.cases - 1}")


@dataclass(slots=True)
class _Trained:
    """One profile after its training phase (SBS, DAgger policy, curve)."""

    sbs: int
    sbs_record: dict[str, Any]
    policy_doc: dict[str, Any]
    summary: dict[str, Any]
    curve: list[dict[str, float]] = field(default_factory=list)
    rl: dict[str, Any] | None = None


def _efficiency(case: Any, result: Any) -> float:
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    return efficiency_eq_5_3(case, result.makespan, result.tool_changes)


def _held_case(args: PerDecisionArgs, c: int) -> Any:
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    return rung_case(args.rung, args.profile, case_seed(args.seed, c))


def _curve_chunk(task: tuple[PerDecisionArgs, dict[str, Any], int, int, bool]
                 ) -> list[tuple[float, float | None]]:
    """Held-out efficiencies of cases LO..HI-1 under an iterate (the learning curve) and,
    when ``with_expert``, under its expert (the fortified rollout over it; else None)."""
    from assemblyzoo.policies.expert_iteration import fortified_rollout
    from assemblyzoo.policies.per_decision_files import policy_from_dict

    args, doc, lo, hi, with_expert = task
    policy = policy_from_dict(doc)
    out: list[tuple[float, float | None]] = []
    for case in (_held_case(args, c) for c in range(lo, hi)):
        expert = (_efficiency(case, fortified_rollout(case.problem, policy)[0])
                  if with_expert else None)
        out.append((_efficiency(case, policy.play(case.problem)[0]), expert))
    return out


def _load_model(data: bytes | None) -> Any:
    if data is None:
        return None
    from sb3_contrib import MaskablePPO

    return MaskablePPO.load(io.BytesIO(data), device="cpu")


def _rl_task(task: tuple[PerDecisionArgs, int, dict[str, Any]]) -> dict[str, Any]:
    """MaskablePPO of one profile, warm-started from its DAgger policy, on one torch thread
    (so that tasks side by side do not share cores); the models come back as SB3 zip bytes."""
    import torch

    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.policies.per_decision_files import policy_from_dict
    from assemblyzoo.training.datasets.spia_dataset import case_seed
    from assemblyzoo.training.per_decision_rl import PerDecisionRLArgs
    from assemblyzoo.training.per_decision_rl import train as train_rl

    args, sbs, doc = task
    torch.set_num_threads(1)
    seeds = [case_seed(args.seed, args.train_start() + c) for c in range(args.train_cases)]
    model, cloned, summary = train_rl(
        PerDecisionRLArgs(profile=args.profile, steps=args.rl_steps, seed=args.seed),
        seeds, policy_from_dict(doc), [rung_case(args.rung, args.profile, s)
                                       for s in seeds],
        base=sbs)

    def zipped(m: Any) -> bytes | None:
        if m is None:
            return None
        buf = io.BytesIO()
        m.save(buf)
        return buf.getvalue()

    return {"model": zipped(model), "cloned": zipped(cloned), "summary": summary}


def _held_out_chunk(task: tuple[PerDecisionArgs, int, dict[str, Any], dict[str, Any] | None,
                                int, int]) -> list[dict[str, Any]]:
    """Every method on held-out cases LO..HI-1: per case ``eff`` and ``ms`` by method, the
    optimum's row on the first ``optimum_cases`` cases, and for case 0 the schedules of the
    report's Gantt chart (``example``)."""
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.policies.per_decision_files import policy_from_dict
    from assemblyzoo.training.leftover_methods import Method, method_context, run_methods

    args, sbs, doc, rl, lo, hi = task
    learned: dict[str, Any] = {"learned_il": policy_from_dict(doc)}
    methods = [Method("baseline", "baseline"), Method("sbs", "sbs"), Method("vbs", "vbs"),
               Method("rollout", "rollout"), Method("learned_il", "policy")]
    cloned = None
    if rl is not None:
        import torch

        torch.set_num_threads(1)
        learned["learned_rl"], cloned = _load_model(rl["model"]), _load_model(rl["cloned"])
        methods.append(Method("learned_rl", "sb3"))
    if cloned is not None:
        learned["learned_rl_warm_start"] = cloned
    context = method_context(args.rung, sbs, learned)  # the rung's plan for the baseline
    rows = []
    for c in range(lo, hi):
        case = _held_case(args, c)
        p = case.problem
        done = run_methods(case, methods, context)  # the method table (issue 22)
        eff = {k: r.efficiency for k, r in done.items()}
        ms = {k: r.ms for k, r in done.items()}
        if cloned is not None:  # its efficiency only: the clone PPO starts from
            eff["learned_rl_warm_start"] = Method("learned_rl_warm_start", "sb3").run(
                case, context).efficiency
        learners = ("sbs", "rollout", "learned_il", "learned_rl")
        results: dict[str, Any] = {k: done[k].schedule for k in learners if k in done}
        row: dict[str, Any] = {"case": c, "eff": eff, "ms": ms}
        if c == 0:  # the VBS's id for the report (the table's vbs gives its schedule)
            best = int(np.argmax(_all_fixed(case)))
            row["example"] = {"case": case, "vbs": spia(p, best), "vbs_heuristic": best,
                              **results}
        if c < args.optimum_cases:
            opt = _optimum(case, args.optimum_limit, results, done["vbs"].efficiency)
            if c == 0:
                row["example"]["optimum"] = opt["result"]
            row["optimum"] = {k: v for k, v in opt.items() if k != "result"}
            eff["optimum"], ms["optimum"] = opt["efficiency"], opt["ms"]
        rows.append(row)
    return rows


def _all_fixed(case: Any) -> list[float]:
    """Eq. 5.3 efficiency of every fixed heuristic on ``case`` (the VBS is their best)."""
    from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
    from assemblyzoo.planners.scheduling.spia import spia

    return [_efficiency(case, spia(case.problem, k)) for k in range(N_HEURISTICS)]


def _chunks(n: int, size: int) -> list[tuple[int, int]]:
    return [(lo, min(lo + size, n)) for lo in range(0, n, size)]


def _train(args: PerDecisionArgs, backend: Any, progress: bool) -> _Trained:
    """The SBS and the DAgger policy on ``backend``, and the learning curve when asked."""
    from assemblyzoo.training.per_decision_train import PerDecisionTrainArgs, train_per_decision

    curve: list[dict[str, float]] = []
    curve_s = [0.0]  # time spent scoring the curve, not training

    def score(it: int, policy: Any, n_rows: int) -> None:
        if not args.curve:
            return
        t = time.perf_counter()
        doc = policy.to_dict()
        # the experts of the last DAgger policy (the first expert iteration's labeller) and
        # of every expert iteration's policy; earlier DAgger iterates' would only cost time
        with_expert = bool(args.expert_iterations) and it >= args.dagger_iterations - 1
        tasks = [(args, doc, lo, hi, with_expert) for lo, hi in _chunks(args.cases, args.chunk)]
        done = dict(backend.imap_unordered(_curve_chunk, tasks))
        e = [v for i in range(len(tasks)) for v in done[i]]
        point: dict[str, Any] = {
            "iteration": it + 1, "rows": n_rows,
            "kind": "expert" if it >= args.dagger_iterations else "dagger",
            "efficiency_mean": float(np.mean([a for a, _ in e]))}
        if with_expert:
            point["expert_efficiency_mean"] = float(np.mean([b for _, b in e if b is not None]))
        curve.append(point)
        curve_s[0] += time.perf_counter() - t

    job = PerDecisionTrainArgs(profile=args.profile, cases=args.train_cases,
                               first_case=args.train_start(), seed=args.seed,
                               iterations=args.dagger_iterations, chunk=args.chunk,
                               rung=args.rung, learner=args.learner,
                               expert_iterations=args.expert_iterations,
                               validation_cases=args.validation_cases)
    total = args.train_cases * (args.dagger_iterations + args.expert_iterations + 1)
    with progress_bar(total=total, enabled=progress,
                      desc=f"per-decision {args.profile} labels", unit="cases") as bar:
        policy, summary = train_per_decision(job, backend, progress=bar.update,
                                             on_iteration=score)
    summary["seconds"] -= curve_s[0]
    return _Trained(summary["sbs_heuristic"], summary["sbs"], policy.to_dict(), summary, curve)


@dataclass(frozen=True, slots=True)
class ProfileRun:
    """One run of :func:`run_profiles`: its JSON-ready ``result`` (module docstring), the
    first held-out case's schedules per method (``example``: the case and each method's
    ``SpiaResult``, objects for the report's Gantt chart, not JSON) and the policy."""

    result: dict[str, Any]
    example: dict[str, Any]
    policy_doc: dict[str, Any]
    """the trained per-decision policy's file document (``policy.to_dict()``)"""


def run_profiles(runs: Sequence[PerDecisionArgs], backend: Any = None, progress: bool = False
                 ) -> list[ProfileRun]:
    """Each of ``runs`` (module docstring), their phases side by side on ``backend``
    (default: this process)."""
    from assemblyzoo.training.backends import LocalBackend

    backend = backend or LocalBackend(1)
    trained = [_train(a, backend, progress) for a in runs]
    rl_runs = [i for i, a in enumerate(runs) if a.rl_steps > 0]
    with progress_bar(total=len(rl_runs), enabled=progress, desc="per-decision MaskablePPO",
                      unit="profiles") as bar:
        for i, out in backend.imap_unordered(
                _rl_task, [(runs[i], trained[i].sbs, trained[i].policy_doc) for i in rl_runs]):
            trained[rl_runs[i]].rl = out
            bar.update()
    tasks = [(r, lo, hi) for r, a in enumerate(runs) for lo, hi in _chunks(a.cases, a.chunk)]
    rows: dict[int, list[dict[str, Any]]] = {}
    with progress_bar(total=sum(a.cases for a in runs), enabled=progress,
                      desc="per-decision held-out cases", unit="cases") as bar:
        items = [(runs[r], trained[r].sbs, trained[r].policy_doc, _models(trained[r].rl), lo, hi)
                 for r, lo, hi in tasks]
        for i, chunk in backend.imap_unordered(_held_out_chunk, items):
            rows[i] = chunk
            bar.update(len(chunk))
    results = []
    for r, (args, t) in enumerate(zip(runs, trained, strict=True)):
        ordered = [row for i, (rr, _, _) in enumerate(tasks) if rr == r for row in rows[i]]
        results.append(ProfileRun(_result(args, t, ordered),
                                  next(row["example"] for row in ordered if "example" in row),
                                  t.policy_doc))
    return results


def _models(rl: dict[str, Any] | None) -> dict[str, Any] | None:
    """The SB3 zips of an ``_rl_task``'s result (what the held-out tasks need of it)."""
    return None if rl is None else {k: rl[k] for k in ("model", "cloned")}


def run_benchmark(args: PerDecisionArgs, progress: bool = False, backend: Any = None
                  ) -> dict[str, Any]:
    """The JSON-ready result of one profile (module docstring), on ``backend``."""
    return run_profiles([args], backend, progress)[0].result


def _result(args: PerDecisionArgs, trained: _Trained, rows: list[dict[str, Any]]
            ) -> dict[str, Any]:
    everywhere = [k for k in METHODS if k not in SUBSET_METHODS]
    held = _on_cases(rows, everywhere)
    methods: dict[str, Any] = held["methods"]
    methods.setdefault("learned_rl", None)  # None: --rl-steps 0
    oracle = [r["optimum"] for r in rows if "optimum" in r]
    same = [r for r in rows if "optimum" in r]
    rl = trained.rl["summary"] if trained.rl is not None else None
    eff = {k: [r["eff"][k] for r in rows if k in r["eff"]] for k in METHODS}
    return {
        "benchmark": "per-decision", "config": asdict(args), "sbs_heuristic": trained.sbs,
        "sbs": trained.sbs_record, "cases": len(rows),
        "methods": methods,
        "closed_gap_vs_vbs": held["closed_gap_vs_vbs"],
        "optimum": _optimum_summary(oracle, same) if oracle else None,
        "training": {"seconds": trained.summary["seconds"], "rows": trained.summary["rows"],
                     "rows_per_iteration": trained.summary["rows_per_iteration"],
                     "validation": trained.summary.get("validation"),
                     "cases": args.train_cases, "first_case": args.train_start(), "rl": rl},
        "ms_one_spia_run_median": methods["sbs"]["ms_per_case_median"],
        "learning_curve": trained.curve,
        "efficiency_per_case": {k: [float(x) for x in v] for k, v in eff.items() if v},
    }


def _optimum(case: Any, limit: float, results: dict[str, Any], vbs: float
             ) -> dict[str, Any]:
    """The CP-SAT optimum of one case and every method's gap to its bound (relative, on the
    makespan: 1 - bound / makespan)."""
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3
    from assemblyzoo.planners.scheduling.leftover_oracle import leftover_optimum, orders_of

    best = min(results.values(), key=lambda r: float(r.makespan.max()))
    t = time.perf_counter()
    opt = leftover_optimum(case.problem, time_limit=limit, hint=orders_of(best.timelines))
    dt = 1e3 * (time.perf_counter() - t)
    bound = float(opt.lower_bound)
    gaps = {k: 1.0 - bound / float(r.makespan.max()) for k, r in results.items()}
    top = float(opt.makespan.max())
    gaps["optimum"] = 1.0 - bound / top if top > 0 else 0.0
    return {"efficiency": efficiency_eq_5_3(case, opt.makespan, opt.tool_changes),
            "proven": bool(opt.proven), "ms": dt, "gaps": gaps, "vbs": vbs,
            "result": opt}
