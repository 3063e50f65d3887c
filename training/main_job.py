"""The main job (``assemblyzoo run``, issue 9): seed B Ch. 5 end to end on its embedded default.

Stages, each behind a progress bar:

1. ``dataset`` — ``cases`` seeded Profile ``ch5-1`` leftover cases; on each, the Table 5.4
   baseline and the 32 SPIA heuristics (``spia_dataset`` rows on the chosen backend, every
   finished chunk written at once to ``<out>/dataset.parquet.parts/``).
2. ``selection`` — the 80 / 20 split, STLSQ sparsity sweep, k-means / axis-aligned / learned
   selectors against SBS, VBS and random on the held-out cases (``selection_bench``).
3. ``fidelity`` — on seed B's wing: the same number of cases of the other Table 5.1 profile,
   and Tables 5.4-5.5 of both profiles beside the thesis with 95 % intervals, the longest
   robot's makespan decomposition and the CP-SAT ceiling (``experiments/fidelity.py``).
4. ``per_decision`` — on seed B's wing: the rollout expert and the DAgger per-decision policy
   against SBS and VBS on held-out cases, with the learning curve and a Gantt chart of one
   case (``experiments/per_decision_bench.py``).
5. ``example`` — one representative held-out case scheduled by the baseline and by the
   heuristic the learned selector picks for it (Gantt chart and top view).
6. ``report`` — ``results.json``, ``report.md``, ``report.html`` and the PNG figures.

``resume=True`` keeps what an interrupted run finished: the dataset's finished chunks and
the selection stage's result (``stages/selection.json``), provided the run's configuration
(``manifest.json``) is the same. Every number is a function of (profile, cases, seed, cell):
the backend and the worker count change only the time taken.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

#: the smaller forest grid of the main job (the selection bench tunes over five entries)
MAIN_FOREST_GRID: tuple[dict[str, Any], ...] = (
    {"portfolio_size": 8, "min_samples_leaf": 10},
    {"portfolio_size": 32, "min_samples_leaf": 10},
)
#: the learned selector of the headline and the example case: chosen in advance (the strongest
#: in ``bench selection``'s CV), never by its score on the test cases it is reported on
LEARNED_SELECTOR = "forest"
#: the failure profiles of seed B Table 5.1
PROFILES: tuple[str, ...] = ("ch5-1", "ch5-2")


@dataclass(frozen=True, slots=True)
class MainJobArgs:
    """Configuration of one main-job run."""

    profile: str = "ch5-1"
    """failure profile set of the cases (seed B Table 5.1: ch5-1, ch5-2)"""
    cases: int = 400
    """leftover cases; 20 % are held out (seed B uses 1000)"""
    seed: int = 0
    """one seed for the cases, the split and every selector"""
    cell: str = "mock"
    """``mock`` (seed B's wing, Fig. 3.8) or a generated wing, e.g. ``pairs=4,density=1.5``"""
    out: str = "runs/main"
    """run folder"""
    backend: str = "local"
    """``local`` processes or ``ray``"""
    workers: int = 2
    """local processes, or CPUs of a fresh local Ray cluster"""
    address: str | None = None
    """address of a running Ray cluster (``--backend ray``)"""
    folds: int = 3
    """k of the selection stage's k-fold CV"""
    resume: bool = False
    """continue an interrupted run in ``out``"""
    render: bool = True
    """MuJoCo picture of the cell in the report"""
    progress: bool = False
    """tqdm bars"""
    bench_sources: tuple[str, ...] = ()
    """benchmark JSON files or folders to show in the report (default: ``out``'s parent)"""
    per_decision_rl_steps: int = 40_000
    """MaskablePPO timesteps of the per-decision stage, per profile"""
    per_decision_optimum_cases: int = 5
    """held-out cases of the per-decision stage also solved by CP-SAT, per profile"""
    per_decision_optimum_limit: float = 10.0
    """CP-SAT seconds per case there"""

    def identity(self) -> dict[str, Any]:
        """What the results depend on (a resumed run must match it)."""
        return {k: getattr(self, k) for k in ("profile", "cases", "seed", "cell", "folds")}


def _check_manifest(args: MainJobArgs, out: Path) -> None:
    path = out / "manifest.json"
    if args.resume and path.exists():
        old = json.loads(path.read_text())
        if old != args.identity():
            raise ValueError(f"{out} holds a run of {old}, not {args.identity()}; drop --resume "
                             f"or pass another --out")
    elif not args.resume:
        stale = out / "stages" / "selection.json"
        stale.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(args.identity(), indent=2) + "\n")


def dataset_stage(args: MainJobArgs, out: Path) -> pd.DataFrame:
    """Stage 1: the SPIA dataset on the chosen backend (resumable)."""
    from assemblyzoo.training.backends import make_backend
    from assemblyzoo.training.backends.dataset import chunk_function, generate_dataset

    path = out / "dataset.parquet"
    if args.resume and path.exists():
        frame = pd.read_parquet(path)
        if len(frame) == args.cases:
            return frame
    backend = make_backend(args.backend, args.workers, args.address)
    try:
        with tqdm(total=args.cases, disable=not args.progress, desc="cases", unit="case") as bar:
            return generate_dataset(args.profile, args.cases, args.seed, path, backend,
                                    resume=args.resume, progress=bar.update,
                                    chunk_fn=chunk_function(args.cell))
    finally:
        backend.close()


def fidelity_stage(args: MainJobArgs, out: Path, frame: pd.DataFrame) -> dict[str, Any] | None:
    """Stage 3: Tables 5.4-5.5 of both profiles beside the thesis (seed B's wing only; the
    other profile's dataset is written, resumably, to ``dataset_<profile>.parquet``)."""
    from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT
    from assemblyzoo.training.backends import make_backend
    from assemblyzoo.training.backends.dataset import generate_dataset
    from assemblyzoo.training.experiments.fidelity import fidelity_tables

    if args.cell != "mock" or args.profile not in PROFILES:
        return None
    frames = {args.profile: frame}
    for other in (p for p in PROFILES if p != args.profile):
        path = out / f"dataset_{other}.parquet"
        if args.resume and path.exists() and len(pd.read_parquet(path)) == args.cases:
            frames[other] = pd.read_parquet(path)
            continue
        backend = make_backend(args.backend, args.workers, args.address)
        try:
            frames[other] = generate_dataset(other, args.cases, args.seed, path, backend,
                                             resume=args.resume)
        finally:
            backend.close()
    return fidelity_tables(dict(sorted(frames.items())), args.seed, DEFAULT_TOOL_LAYOUT)


def per_decision_stage(args: MainJobArgs, figures: Path) -> dict[str, Any] | None:
    """Stage 4: per-decision selection (issue 14) on seed B's wing, for both failure profiles:
    a fifth of the cases held out, the rest trained on, the CP-SAT optimum on the first
    ``per_decision_optimum_cases`` held-out cases; the Gantt chart of the job's profile's
    first held-out case and the learning curves go to ``figures``."""
    from assemblyzoo.training.experiments.per_decision_bench import (
        PerDecisionArgs,
        run_benchmark,
    )
    from assemblyzoo.training.report import figures as fig

    if args.cell != "mock":
        return None
    held = max(2, args.cases // 5)
    profiles: dict[str, Any] = {}
    example: dict[str, Any] = {}
    for profile in sorted({args.profile, "ch5-1", "ch5-2"}, key=lambda p: p != args.profile):
        result = run_benchmark(PerDecisionArgs(
            profile, held, args.seed, args.cases - held, curve=True,
            optimum_cases=min(args.per_decision_optimum_cases, held),
            optimum_limit=args.per_decision_optimum_limit,
            rl_steps=args.per_decision_rl_steps))
        ex = result.pop("_example")
        example = example or ex
        result.pop("efficiency_per_case", None)
        profiles[profile] = result
        fig.learning_curve(result["learning_curve"], result["methods"],
                           figures / f"per_decision_curve_{profile}.png")
    case = example["case"]
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3, plan_for

    first = profiles[args.profile]
    panels = []
    for key, label in (("sbs", f"SBS (id {first['sbs_heuristic']})"),
                       ("vbs", f"VBS (id {example['vbs_heuristic']})"), ("rollout", "rollout"),
                       ("learned_il", "learned (DAgger)"), ("learned_rl", "learned (PPO)"),
                       ("optimum", "CP-SAT")):
        r = example.get(key)
        if r is None:
            continue
        panels.append((f"{label}: efficiency "
                       f"{100 * efficiency_eq_5_3(case, r.makespan, r.tool_changes):.1f} %, "
                       f"{int(r.tool_changes.sum())} tool changes", r.timelines))
    fig.gantt(plan_for(case.coa, case.tool_layout).cell, panels, case.problem.tool,
              case.problem.t0, figures / "per_decision_gantt.png")
    return {"profiles": profiles, "gantt_profile": args.profile}


def table_5_4(frame: pd.DataFrame, profile: str) -> dict[str, Any]:
    """Seed B Table 5.4 on every case: baseline, SPIA over all 32 heuristics, top heuristic."""
    from assemblyzoo.training.experiments.spia_bench import THESIS, THESIS_TOP_ID

    eff = frame[[f"eff_{k:02d}" for k in range(32)]].to_numpy()
    mean = eff.mean(axis=0)
    top = int(np.argmax(mean))

    def stats(v: np.ndarray) -> dict[str, float]:
        return {"efficiency_min": float(v.min()), "efficiency_mean": float(v.mean()),
                "efficiency_max": float(v.max())}

    return {
        "methods": {"baseline": stats(frame["baseline_efficiency"].to_numpy()),
                    "spia_avg": stats(eff.mean(axis=1)),
                    "spia_top": {**stats(eff[:, top]), "heuristic_id": top}},
        "ranking": [int(k) for k in np.argsort(-mean, kind="stable")],
        "heuristic_mean_efficiency": [float(v) for v in mean],
        "tool_changes_mean": {"baseline": float(frame["baseline_tool_changes"].mean()),
                              "spia_top": float(frame[f"tool_changes_{top:02d}"].mean())},
        "tasks_per_case_mean": float(frame["n_tasks"].mean()),
        "separation_violations": int(frame["separation_violations"].sum()),
        "thesis": ({**THESIS[profile], "top_heuristic_id": THESIS_TOP_ID}
                   if profile in THESIS else None),
    }


def selection_stage(frame: pd.DataFrame, args: MainJobArgs, figures: Path) -> dict[str, Any]:
    """Stage 2: Tables 5.5-5.6 and the Fig. 5.6 maps (``selection_bench.run_benchmark``)."""
    from assemblyzoo.policies.features import validate_frame
    from assemblyzoo.training.experiments import selection_bench as sb

    x, y = validate_frame(frame, f"main job dataset ({args.profile})")
    params = sb.SelectionBenchArgs(profile=args.profile, seed=args.seed, folds=args.folds,
                                   plot=str(figures / "selector_map.png"),
                                   forest_grid=MAIN_FOREST_GRID)
    result = sb.run_benchmark(x, y, params, extended=extended_features_of(frame, args.cell))
    result["plots"] = {k: Path(v).name for k, v in result["plots"].items()}
    return result


def extended_features_of(frame: pd.DataFrame, cell: str) -> np.ndarray:
    """``policies.case_features``' variables beyond Table 5.3 for every row, each case
    regenerated from its seed on ``cell`` (the ``forest_extended`` selector's input)."""
    from assemblyzoo.policies.case_features import extended_features
    from assemblyzoo.training.datasets.spia_dataset import extended_features_for_frame

    if cell == "mock":
        return extended_features_for_frame(frame)
    from assemblyzoo.envs.wing.large_cell import LargeCellSpec, large_case

    spec = LargeCellSpec.parse(cell)
    return np.vstack([extended_features(large_case(spec.pairs, spec.density, str(p),
                                                   int(s)).problem)
                      for p, s in zip(frame["profile"], frame["seed"], strict=True)])


def learned_selector(selection: dict[str, Any]) -> str:
    """The learned selector the headline reports (``LEARNED_SELECTOR``; k-means if the
    selection stage has none)."""
    return LEARNED_SELECTOR if LEARNED_SELECTOR in selection["test"] else "kmeans"


def example_stage(frame: pd.DataFrame, selection: dict[str, Any], args: MainJobArgs
                  ) -> dict[str, Any]:
    """Stage 3: the held-out case whose baseline efficiency is nearest the test median, with
    the heuristic the learned selector (refitted on the training cases) picks for it."""
    from assemblyzoo.policies.evaluation import make_selector, train_test_split_indices
    from assemblyzoo.policies.features import validate_frame

    x, y = validate_frame(frame, "main job dataset")
    train, test = train_test_split_indices(len(frame), random_state=args.seed)
    name = learned_selector(selection)
    params = selection.get("forest_params", {}) if name == "forest" else {}
    selector = make_selector(name, args.seed, **params).fit(x[train], y[train])
    base = frame["baseline_efficiency"].to_numpy()[test]
    pos = int(np.argmin(np.abs(base - np.median(base))))
    i = int(test[pos])
    chosen = int(selector.select(x[i:i + 1])[0])
    picks = selector.select(x[test])
    return {"case": int(frame["case"].iloc[i]), "seed": int(frame["seed"].iloc[i]),
            "selector": name, "heuristic_id": chosen,
            "baseline_efficiency": float(frame["baseline_efficiency"].iloc[i]),
            "chosen_efficiency": float(y[i, chosen]), "vbs_efficiency": float(y[i].max()),
            "test_cases": [int(c) for c in test],
            "test_selector_efficiency": [float(v) for v in y[test, picks]]}


def _load_or_run_selection(frame: pd.DataFrame, args: MainJobArgs, out: Path,
                           figures: Path) -> dict[str, Any]:
    path = out / "stages" / "selection.json"
    if args.resume and path.exists():
        return dict(json.loads(path.read_text())["result"])
    result = selection_stage(frame, args, figures)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    # wrapped, so that a report's bench scan does not take this stage for a bench result
    tmp.write_text(json.dumps({"stage": "selection", "result": result}, indent=2) + "\n")
    tmp.replace(path)
    return result


def run_main_job(args: MainJobArgs) -> dict[str, Any]:
    """Run every stage; returns the JSON-ready result also written to ``results.json``."""
    from assemblyzoo.training.report import bench_tables, draw_figures, write_documents

    if args.cases < 10:
        raise ValueError(f"--cases must be >= 10 (the selectors need training and test "
                         f"cases), got {args.cases}")
    out = Path(args.out)
    _check_manifest(args, out)
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    before = out / "results.json"  # a resumed run reports the reused stages' first times
    seconds_before = (json.loads(before.read_text()).get("seconds", {})
                      if args.resume and before.exists() else {})
    reused = [] if not args.resume else [
        name for name, f in (("dataset", "dataset.parquet"), ("selection", "stages/selection.json"))
        if (out / f).exists()]
    seconds: dict[str, float] = {}
    bar = tqdm(total=6, disable=not args.progress, desc="main job", unit="stage")

    @contextlib.contextmanager
    def stage(name: str) -> Iterator[None]:
        bar.set_postfix_str(name)
        t = time.perf_counter()
        yield
        seconds[name] = time.perf_counter() - t
        bar.update()

    with stage("dataset"):
        frame = dataset_stage(args, out)
    with stage("selection"):
        selection = _load_or_run_selection(frame, args, out, figures)
    with stage("fidelity"):
        fidelity = fidelity_stage(args, out, frame)
    with stage("per_decision"):
        per_decision = per_decision_stage(args, figures)
    with stage("example"):
        example = example_stage(frame, selection, args)
    with stage("report"):
        result: dict[str, Any] = {
            "job": "main", "config": {k: v for k, v in asdict(args).items()
                                      if k not in ("progress", "bench_sources")},
            "table_5_4": table_5_4(frame, args.profile), "selection": selection,
            "example": example, "seconds": seconds, "resumed_stages": reused,
            "fidelity": fidelity, "per_decision": per_decision,
        }
        result["headline"] = headline(result)
        rendered = draw_figures(result, frame, figures, render=args.render)
        tables = bench_tables(args.bench_sources or [out.parent])
    bar.close()
    for name in reused:
        seconds[name] = float(seconds_before.get(name, seconds[name]))
    seconds["total"] = sum(seconds.values())
    from assemblyzoo.jsonio import write_json_file
    from assemblyzoo.provenance import stamp

    result = stamp(result)  # the package version and, in a git checkout, the commit
    write_documents(result, out, rendered, tables)
    write_json_file(out / "results.json", result)
    return result


def headline(result: dict[str, Any]) -> dict[str, Any]:
    """The few numbers a user reads first (efficiencies as fractions)."""
    t54, sel = result["table_5_4"]["methods"], result["selection"]
    name = learned_selector(sel)
    return {"baseline_mean": t54["baseline"]["efficiency_mean"],
            "spia_avg_mean": t54["spia_avg"]["efficiency_mean"],
            "spia_top_mean": t54["spia_top"]["efficiency_mean"],
            "top_heuristic_id": t54["spia_top"]["heuristic_id"],
            "test_sbs": sel["test"]["sbs"], "test_vbs": sel["test"]["vbs"],
            "test_kmeans": sel["test"]["kmeans"], "test_axis_aligned": sel["test"]["axis_aligned"],
            "learned_selector": name, "test_learned": sel["test"][name],
            "closed_gap_kmeans": sel["closed_gap"]["kmeans"],
            "closed_gap_axis_aligned": sel["closed_gap"]["axis_aligned"],
            "closed_gap_learned": sel["closed_gap"][name],
            "test_learned_extended": sel["test"].get("forest_extended"),
            "closed_gap_learned_extended": sel["closed_gap"].get("forest_extended")}


def format_summary(result: dict[str, Any]) -> str:
    """A few lines for the terminal."""
    h, c = result["headline"], result["config"]
    return "\n".join([
        f"main job: {c['cases']} {c['profile']} cases, seed {c['seed']}, cell {c['cell']}, "
        f"backend {c['backend']} x {c['workers']}: {result['seconds']['total']:.1f} s",
        f"Table 5.4 mean efficiency: baseline {h['baseline_mean']:.1%}, SPIA avg "
        f"{h['spia_avg_mean']:.1%}, SPIA top (id {h['top_heuristic_id']}) "
        f"{h['spia_top_mean']:.1%}",
        f"Table 5.6 held-out: SBS {h['test_sbs']:.2%}, k-means {h['test_kmeans']:.2%}, "
        f"axis-aligned {h['test_axis_aligned']:.2%}, {h['learned_selector']} "
        f"{h['test_learned']:.2%} (closed gap {h['closed_gap_learned']:.1%}), "
        + (f"forest_extended {h['test_learned_extended']:.2%} (closed gap "
           f"{h['closed_gap_learned_extended']:.1%}), "
           if h.get("test_learned_extended") is not None else "")
        + f"VBS {h['test_vbs']:.2%}",
        f"report: {Path(c['out']) / 'report.html'}",
    ])
