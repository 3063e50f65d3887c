"""The main job (``assemblyzoo run``, issue 9): seed B Ch. 5 end to end on its embedded default.

Stages, each with a progress bar on a terminal and a line when it starts and ends elsewhere
(``assemblyzoo.progress``):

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
the results of the selection, fidelity and per-decision stages (``stages/<name>.json``, with
their figures), provided the run's configuration (``manifest.json``) is the same. Every
number is a function of the configuration (``MainJobArgs.identity``): the backend and the
worker count change only the time taken.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from assemblyzoo.columns import CH5_PROFILE_NAMES
from assemblyzoo.progress import progress_bar
from assemblyzoo.training.main_job_args import PRESETS, MainJobArgs, preset_args
from assemblyzoo.training.main_job_summary import (
    format_summary,
    headline,
    learned_selector,
    table_5_4,
)

if TYPE_CHECKING:  # pandas is imported by the stages that use it: ``run --help`` stays light
    import pandas as pd

#: the smaller forest grid of the main job (the selection bench tunes over five entries)
MAIN_FOREST_GRID: tuple[dict[str, Any], ...] = (
    {"portfolio_size": 8, "min_samples_leaf": 10},
    {"portfolio_size": 32, "min_samples_leaf": 10},
)
#: the failure profiles of seed B Table 5.1
PROFILES: tuple[str, ...] = CH5_PROFILE_NAMES
#: the stages, in order (each prints a line when it starts and ends, docs/cli.md#progress)
STAGES: tuple[str, ...] = ("dataset", "selection", "fidelity", "per_decision", "frontier",
                           "example", "report")
#: the size-ladder rungs of the frontier stage (envs/wing/ladder.py)
FRONTIER_RUNGS: tuple[str, ...] = ("S", "M")


def _check_manifest(args: MainJobArgs, out: Path) -> None:
    path = out / "manifest.json"
    if args.resume and path.exists():
        old = json.loads(path.read_text())
        if old != args.identity():
            raise ValueError(f"{out} holds a run of {old}, not {args.identity()}; drop --resume "
                             f"or pass another --out")
    elif not args.resume:
        for name in SAVED_STAGES:
            _stage_path(out, name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(args.identity(), indent=2) + "\n")


def _backend(args: MainJobArgs) -> Any:
    from assemblyzoo.training.backends import make_backend

    return make_backend(args.backend, args.worker_count(), args.address)


def dataset_stage(args: MainJobArgs, out: Path, tick: Callable[[int], None]) -> pd.DataFrame:
    """Stage 1: the SPIA dataset on the chosen backend (resumable); ``tick(n)``: n more cases."""
    import pandas as pd

    from assemblyzoo.training.backends.dataset import chunk_function, generate_dataset

    path = out / "dataset.parquet"
    if args.resume and path.exists():
        frame = pd.read_parquet(path)
        if len(frame) == args.cases:
            tick(args.cases)
            return frame
    backend = _backend(args)
    try:
        return generate_dataset(args.profile, args.cases, args.seed, path, backend,
                                resume=args.resume, progress=tick,
                                chunk_fn=chunk_function(args.cell))
    finally:
        backend.close()


def fidelity_stage(args: MainJobArgs, out: Path, frame: pd.DataFrame,
                   tick: Callable[[int], None]) -> dict[str, Any] | None:
    """Stage 3: Tables 5.4-5.5 of both profiles beside the thesis (seed B's wing only; the
    other profile's dataset is written, resumably, to ``dataset_<profile>.parquet``)."""
    import pandas as pd

    from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT
    from assemblyzoo.training.backends.dataset import generate_dataset
    from assemblyzoo.training.experiments.fidelity import fidelity_tables

    if args.cell != "mock" or args.profile not in PROFILES:
        return None
    frames = {args.profile: frame}
    backend = _backend(args)
    try:
        for other in (p for p in PROFILES if p != args.profile):
            path = out / f"dataset_{other}.parquet"
            if args.resume and path.exists() and len(pd.read_parquet(path)) == args.cases:
                frames[other] = pd.read_parquet(path)
                tick(args.cases)
                continue
            frames[other] = generate_dataset(other, args.cases, args.seed, path, backend,
                                             resume=args.resume, progress=tick)
        return fidelity_tables(dict(sorted(frames.items())), args.seed, DEFAULT_TOOL_LAYOUT,
                               backend=backend)
    finally:
        backend.close()


def policy_path(out: Path, profile: str) -> Path:
    """Where the per-decision stage keeps its policy of ``profile`` (a ``train per-decision``
    file; the frontier stage plays it on every rung, ``evaluate --policy`` reads it)."""
    return out / "policies" / f"per-decision-{profile}.json"


def per_decision_stage(args: MainJobArgs, out: Path, figures: Path) -> dict[str, Any] | None:
    """Stage 4: per-decision selection (issue 14) on seed B's wing, for both failure profiles,
    their phases side by side on the backend (``per_decision_bench.run_profiles``):
    ``per_decision_cases`` held-out cases, ``per_decision_train_cases`` others trained on, the
    CP-SAT optimum on the first ``per_decision_optimum_cases`` held-out cases; the Gantt chart
    of the job's profile's first held-out case and the learning curves go to ``figures``, each
    profile's policy to ``policy_path``."""
    from assemblyzoo.jsonio import write_json_file
    from assemblyzoo.training.experiments.per_decision_bench import PerDecisionArgs, run_profiles
    from assemblyzoo.training.report import figures as fig

    if args.cell != "mock":
        return None
    order = sorted({args.profile, *PROFILES}, key=lambda p: p != args.profile)
    runs = [PerDecisionArgs(
        profile, args.per_decision_cases, args.seed, args.per_decision_train_cases, curve=True,
        optimum_cases=min(args.per_decision_optimum_cases, args.per_decision_cases),
        optimum_limit=args.per_decision_optimum_limit, rl_steps=args.per_decision_rl_steps,
        expert_iterations=args.per_decision_expert_iterations)
        for profile in order]
    backend = _backend(args)
    try:
        results = run_profiles(runs, backend, args.progress)
    finally:
        backend.close()
    profiles: dict[str, Any] = {}
    example = results[0].example
    for profile, run in zip(order, results, strict=True):
        result = {k: v for k, v in run.result.items() if k != "efficiency_per_case"}
        profiles[profile] = result
        path = policy_path(out, profile)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json_file(path, run.policy_doc)
        result["policy_file"] = str(path.relative_to(out))
        fig.learning_curve(result["learning_curve"], result["methods"],
                           figures / f"per_decision_curve_{profile}.png")
    case = example["case"]
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3, plan_for

    first = profiles[args.profile]
    panels = []
    for key, label in (("sbs", f"SBS (id {first['sbs_heuristic']})"),
                       ("vbs", f"VBS (id {example['vbs_heuristic']})"), ("rollout", "rollout"),
                       ("learned_il", "learned (DAgger, expert it.)"),
                       ("learned_rl", "learned (PPO)"),
                       ("optimum", "CP-SAT")):
        r = example.get(key)
        if r is None:
            continue
        panels.append((f"{label}: efficiency "
                       f"{100 * efficiency_eq_5_3(case, r.makespan, r.tool_changes):.1f} %, "
                       f"{int(r.tool_changes.sum())} tool changes", r.timelines))
    fig.gantt(plan_for(case.coa, case.tool_layout).cell, panels, case.problem.cities.tool,
              case.problem.t0, figures / "per_decision_gantt.png")
    return {"profiles": profiles, "gantt_profile": args.profile}


def frontier_stage(args: MainJobArgs, out: Path, figures: Path) -> dict[str, Any]:
    """Stage 5: every leftover method on one quality-time frontier on rungs S and M of the
    size ladder (``bench frontier``, issue 22) for the job's profile, on the backend, with
    the per-decision stage's policy (trained on rung S) played on both rungs (issue 23);
    ``frontier_<rung>.png`` go to ``figures``. The per-case rows stay out of the result."""
    from assemblyzoo.training.experiments.frontier_bench import FrontierArgs, run_benchmark
    from assemblyzoo.training.experiments.frontier_plot import plot_frontiers

    policy = policy_path(out, args.profile)
    fa = FrontierArgs(rungs=FRONTIER_RUNGS, profiles=(args.profile,), cases=args.frontier_cases,
                      seed=args.seed, train_cases=args.frontier_train_cases,
                      cpsat_limits=tuple(args.frontier_limits), rollout_budgets=(64,),
                      policy_files=(str(policy),) if policy.exists() else ())
    backend = _backend(args)
    try:
        result = run_benchmark(fa, args.progress, backend)
    finally:
        backend.close()
    plot_frontiers(result, figures)
    for by_profile in result["rungs"].values():
        for block in by_profile.values():
            block.pop("per_case", None)
    return result


def selection_stage(frame: pd.DataFrame, args: MainJobArgs, figures: Path) -> Any:
    """Stage 2: Tables 5.5-5.6 and the Fig. 5.6 maps (``selection_bench.select_and_score``:
    its result and the fitted selectors, which the example stage uses without refitting)."""
    from assemblyzoo.policies.features import validate_frame
    from assemblyzoo.training.experiments import selection_bench as sb

    x, y = validate_frame(frame, f"main job dataset ({args.profile})")
    params = sb.SelectionBenchArgs(profile=args.profile, seed=args.seed, folds=args.folds,
                                   plot=str(figures / "selector_map.png"),
                                   forest_grid=MAIN_FOREST_GRID)
    run = sb.select_and_score(x, y, params, extended=extended_features_of(frame, args.cell))
    run.result["plots"] = {k: Path(v).name for k, v in run.result["plots"].items()}
    return run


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


def example_stage(frame: pd.DataFrame, selection: dict[str, Any], args: MainJobArgs,
                  selector: Any = None) -> dict[str, Any]:
    """Stage 3: the held-out case whose baseline efficiency is nearest the test median, with
    the heuristic the learned selector picks for it: ``selector`` as the selection stage
    fitted it on the training cases; fitted here only when that stage was resumed from its
    saved result (the same split, seed and parameters, so the same selector)."""
    from assemblyzoo.policies.evaluation import make_selector, train_test_split_indices
    from assemblyzoo.policies.features import validate_frame

    x, y = validate_frame(frame, "main job dataset")
    train, test = train_test_split_indices(len(frame), random_state=args.seed)
    name = learned_selector(selection)
    if selector is None:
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


#: stages whose result is kept in ``stages/<name>.json`` and reused by ``resume``
SAVED_STAGES: tuple[str, ...] = ("selection", "fidelity", "per_decision", "frontier")


def _stage_path(out: Path, name: str) -> Path:
    return out / "stages" / f"{name}.json"


def _load_or_run(name: str, args: MainJobArgs, out: Path,
                 compute: Callable[[], dict[str, Any] | None]) -> dict[str, Any] | None:
    """A saved stage's result on ``resume`` (its figures are in the run folder already), else
    ``compute()``, saved atomically for a later resume."""
    path = _stage_path(out, name)
    if args.resume and path.exists():
        return json.loads(path.read_text())["result"]  # type: ignore[no-any-return]
    result = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    # wrapped, so that a report's bench scan does not take this stage for a bench result
    tmp.write_text(json.dumps({"stage": name, "result": result}, indent=2) + "\n")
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
        name for name, f in (("dataset", out / "dataset.parquet"),
                             *((n, _stage_path(out, n)) for n in SAVED_STAGES)) if f.exists()]
    seconds: dict[str, float] = {}

    @contextlib.contextmanager
    def stage(name: str, total: int | None = None, unit: str = "cases") -> Iterator[Any]:
        i = STAGES.index(name) + 1
        t = time.perf_counter()
        with progress_bar(total=total, enabled=args.progress, unit=unit,
                          desc=f"main job {i}/{len(STAGES)} {name}") as bar:
            yield bar
        seconds[name] = time.perf_counter() - t

    with stage("dataset", args.cases) as bar:
        frame = dataset_stage(args, out, bar.update)
    fitted: dict[str, Any] = {}  # the learned selector, when the selection stage ran here

    def selection_run() -> dict[str, Any]:
        run = selection_stage(frame, args, figures)
        fitted["selector"] = run.fitted[learned_selector(run.result)]
        return run.result  # type: ignore[no-any-return]

    with stage("selection"):
        selection = _load_or_run("selection", args, out, selection_run)
        assert selection is not None
    with stage("fidelity", args.cases) as bar:
        fidelity = _load_or_run("fidelity", args, out,
                                lambda: fidelity_stage(args, out, frame, bar.update))
    with stage("per_decision"):
        per_decision = _load_or_run("per_decision", args, out,
                                    lambda: per_decision_stage(args, out, figures))
    with stage("frontier"):
        frontier = _load_or_run("frontier", args, out, lambda: frontier_stage(args, out, figures))
    with stage("example"):
        example = example_stage(frame, selection, args, fitted.get("selector"))
    with stage("report"):
        config = {k: v for k, v in asdict(args).items() if k not in ("progress", "bench_sources")}
        config["workers"] = args.worker_count()
        result: dict[str, Any] = {
            "job": "main", "config": config,
            "table_5_4": table_5_4(frame, args.profile), "selection": selection,
            "example": example, "seconds": seconds, "resumed_stages": reused,
            "fidelity": fidelity, "per_decision": per_decision, "frontier": frontier,
        }
        result["headline"] = headline(result)
        rendered = draw_figures(result, frame, figures, render=args.render)
        tables = bench_tables(args.bench_sources or [out.parent])
    for name in reused:
        seconds[name] = float(seconds_before.get(name, seconds[name]))
    seconds["total"] = sum(seconds.values())
    from assemblyzoo.jsonio import write_json_file
    from assemblyzoo.provenance import stamp

    result = stamp(result)  # the package version and, in a git checkout, the commit
    write_documents(result, out, rendered, tables)
    write_json_file(out / "results.json", result)
    return result


__all__ = ["PRESETS", "STAGES", "MainJobArgs", "format_summary", "preset_args", "run_main_job"]
