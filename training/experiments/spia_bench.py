"""``assemblyzoo bench spia``: seed B Table 5.4 (§5.5.3) — baseline vs SPIA average vs SPIA top.

The cases and every heuristic's efficiency come from the SPIA dataset generator (all 32
heuristics and the baseline on every case). ``ms_all_heuristics_median`` times all 32 SPIA
runs on one case in this process (one core), over the first ``--timing-cases`` cases.
``--backend ray [--address ADDR]`` generates the dataset as Ray tasks (the same frame for the
same seed) and times the cases as Ray tasks too, each case inside the worker that runs it.

``--tool-layout`` picks the wing's tool layout (``geometry.TOOL_LAYOUTS``). Beside Table 5.4
the result holds Table 5.5's fit quality at lambda = 0 both ways (``r2_mean``: the mean of the
32 per-heuristic R^2; ``r2_pooled``: R^2 over all (case, heuristic) cells), the decomposition
of the longest robot's makespan (drilling, waits, tool changes) for the baseline and the top
heuristic, and the ceiling no schedule can pass on the first ``--ceiling-cases`` cases
(``leftover_oracle.relaxed_bound``: optimal assignment, tool changes counted, separation
ignored).

``--start-tool`` and ``--relegation`` pick the Ch. 5 case model's start-tool rule and
relegation setting (``envs/wing/spia_case.py``, docs/wing-cell.md#start-tools); every case of
the bench (dataset, timing, decomposition, ceiling) is generated with them (``CaseOptions``).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.envs.wing.geometry import DEFAULT_TOOL_LAYOUT
from assemblyzoo.policies.features import efficiency_columns
from assemblyzoo.progress import progress_bar

#: the Ch. 5 case model's defaults (``spia_case.DEFAULT_START_TOOL``, ``DEFAULT_RELEGATION``;
#: a test checks they agree, so that building the parser needs no numpy stack)
DEFAULT_START_TOOL = "draw"
DEFAULT_RELEGATION = "on"


@dataclass(frozen=True, slots=True)
class CaseOptions:
    """How the bench's Ch. 5 cases are generated (``spia_case.generate_case``'s parameters of
    the same names; seed B §5.3.1, §5.5.1); picklable, so a backend task carries it."""

    tool_layout: str = DEFAULT_TOOL_LAYOUT
    start_tool: str = DEFAULT_START_TOOL
    relegation: str = DEFAULT_RELEGATION

    def case(self, profile: str, seed: int) -> Any:
        """The leftover case of failure instance ``seed`` under these options."""
        from assemblyzoo.envs.wing.spia_case import generate_case

        return generate_case(profile, seed, tool_layout=self.tool_layout,
                             start_tool=self.start_tool, relegation=self.relegation)


def as_options(options: CaseOptions | str) -> CaseOptions:
    """``options``, or for a tool layout name (the older signature of the functions below)
    that layout with the default start tool and relegation."""
    return CaseOptions(tool_layout=options) if isinstance(options, str) else options


def case_row(profile: str, seed: int, case: int, options: CaseOptions) -> dict[str, object]:
    """One dataset row (``spia_dataset.columns()``) of case ``case`` under ``options``: the
    same numbers as ``spia_dataset.case_row`` for the same case (a test checks it on the
    defaults), with the case generated per ``options``."""
    from assemblyzoo.envs.wing.spia_case import baseline_schedule
    from assemblyzoo.training.datasets.spia_dataset import case_seed, leftover_row

    s = case_seed(seed, case)
    lc = options.case(profile, s)
    return leftover_row(case, s, profile, lc, baseline_schedule(lc))


def bench_chunk(args: tuple[str, int, int, int], options: CaseOptions) -> Any:
    """The rows of cases LO..HI-1 of ``args`` = (profile, seed, LO, HI) under ``options``."""
    import pandas as pd

    from assemblyzoo.training.datasets.spia_dataset import columns

    profile, seed, lo, hi = args
    return pd.DataFrame([case_row(profile, seed, c, options) for c in range(lo, hi)],
                        columns=columns())

#: seed B Table 5.4 (min / avg / max efficiency, %), top heuristic M28 = id 27
THESIS = {
    "ch5-1": {"baseline": (40.2, 58.4, 78.6), "spia_avg": (52.1, 70.9, 86.1),
              "spia_top": (53.8, 75.3, 92.5)},
    "ch5-2": {"baseline": (34.0, 55.7, 76.7), "spia_avg": (47.4, 70.0, 84.6),
              "spia_top": (46.8, 74.5, 92.1)},
}
THESIS_TOP_ID = 27
#: seed B Table 5.5, "Avg. R^2" at lambda = 0
THESIS_R2 = {"ch5-1": 0.541, "ch5-2": 0.720}


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"efficiency_min": float(values.min()), "efficiency_mean": float(values.mean()),
            "efficiency_max": float(values.max())}


def time_all_heuristics(profile: str, seed: int, cases: int,
                        options: CaseOptions | str = DEFAULT_TOOL_LAYOUT
                        ) -> tuple[list[float], list[float]]:
    """(wall ms, CPU ms) to run all 32 heuristics on each of ``cases`` cases, in this process
    (CPU time is the fair single-core figure when other processes share the machine)."""
    return time_chunk((profile, seed, 0, cases), options)


TimingTask = tuple[str, int, int, int]  # (profile, seed, first case, one past the last case)


def time_chunk(task: TimingTask, options: CaseOptions | str = DEFAULT_TOOL_LAYOUT
               ) -> tuple[list[float], list[float]]:
    """``time_all_heuristics`` on cases lo..hi-1, in the process that runs the task."""
    from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    profile, seed, lo, hi = task
    options = as_options(options)
    wall, cpu = [], []
    spia(options.case(profile, case_seed(seed, 0)).problem, 0)  # compile / load caches
    for c in range(lo, hi):
        problem = options.case(profile, case_seed(seed, c)).problem
        t, p = time.perf_counter(), time.process_time()
        for k in range(N_HEURISTICS):
            spia(problem, k)
        wall.append(1e3 * (time.perf_counter() - t))
        cpu.append(1e3 * (time.process_time() - p))
    return wall, cpu


def _time_on(backend: Any, profile: str, seed: int, cases: int,
             options: CaseOptions | str = DEFAULT_TOOL_LAYOUT) -> tuple[list[float], list[float]]:
    """The timing cases as backend tasks of ``CHUNK`` cases (run after the dataset, so each
    case has a core of its own when the cluster is otherwise idle), in case order."""
    from assemblyzoo.training.datasets.spia_dataset import CHUNK

    tasks = [(profile, seed, lo, min(lo + CHUNK, cases)) for lo in range(0, cases, CHUNK)]
    got: list[tuple[list[float], list[float]] | None] = [None] * len(tasks)
    fn = functools.partial(time_chunk, options=options)
    for i, res in backend.imap_unordered(fn, tasks):
        got[i] = res
    wall = [v for r in got if r is not None for v in r[0]]
    cpu = [v for r in got if r is not None for v in r[1]]
    return wall, cpu


def makespan_decomposition(profile: str, seed: int, cases: int, heuristic_id: int,
                           options: CaseOptions | str = DEFAULT_TOOL_LAYOUT) -> dict[str, dict]:
    """Mean over ``cases`` cases of the longest robot's makespan split into drilling, waits
    and tool changes (s), for the baseline and SPIA with ``heuristic_id``; ``ideal_s`` is
    eq. 5.2's t_min."""
    from assemblyzoo.envs.wing.spia_case import baseline_schedule
    from assemblyzoo.planners.scheduling.metrics import ideal_tool_changes
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    options = as_options(options)
    rows: dict[str, list[list[float]]] = {"baseline": [], "spia_top": []}
    for c in range(cases):
        case = options.case(profile, case_seed(seed, c))
        p = case.problem
        n_ideal = ideal_tool_changes(p.cities.tool, int(p.ability.any(axis=1).sum()))
        ideal = (float(p.cities.service_time.sum()) + p.tool_change_time * n_ideal) / p.n_robots
        for key, res in (("baseline", baseline_schedule(case)),
                         ("spia_top", spia(p, heuristic_id))):
            j = int(np.argmax(res.makespan))
            tl = res.timelines[j]
            d = tl.end - tl.start
            rows[key].append([float(res.makespan[j]), float(d[tl.kind == TASK].sum()),
                              float(d[tl.kind == WAIT].sum()),
                              float(d[tl.kind == TOOL_CHANGE].sum()), ideal,
                              float(res.tool_changes.sum())])
    names = ("makespan_s", "drilling_s", "waits_s", "tool_changes_s", "ideal_s",
             "tool_changes_all_robots")
    return {key: dict(zip(names, np.mean(v, axis=0).tolist(), strict=True))
            for key, v in rows.items()}


def ceiling(profile: str, seed: int, cases: int, options: CaseOptions | str = DEFAULT_TOOL_LAYOUT
            ) -> dict[str, Any]:
    """Eq. 5.3 at ``leftover_oracle.relaxed_bound``'s proven lower bound on the makespan, on
    the first ``cases`` cases: no schedule of a case scores above it."""
    from assemblyzoo.planners.scheduling.leftover_oracle import relaxed_bound
    from assemblyzoo.planners.scheduling.metrics import ideal_tool_changes
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    options = as_options(options)
    eff, proven = [], 0
    for c in range(cases):
        p = options.case(profile, case_seed(seed, c)).problem
        b = relaxed_bound(p)
        n_ideal = ideal_tool_changes(p.cities.tool, int(p.ability.any(axis=1).sum()))
        eff.append((float(p.cities.service_time.sum()) + p.tool_change_time * n_ideal)
                   / (p.n_robots * b.lower_bound))
        proven += int(b.proven)
    return {"cases": cases, "efficiency_mean": float(np.mean(eff)),
            "efficiency_min": float(np.min(eff)), "efficiency_max": float(np.max(eff)),
            "proven_fraction": proven / cases, "per_case": [float(v) for v in eff]}


def fit_quality(frame: Any) -> dict[str, float]:
    """Table 5.5 at lambda = 0 on the seven Table 5.3 variables, both R^2 definitions."""
    from assemblyzoo.envs.wing.features import FEATURES
    from assemblyzoo.policies.sparse_regression import SparseEfficiencyModel

    eff = frame[efficiency_columns()].to_numpy()
    model = SparseEfficiencyModel(threshold=0.0).fit(frame[list(FEATURES)].to_numpy(), eff)
    return {"r2_mean": float(model.r2_.mean()), "r2_pooled": float(model.r2_pooled_)}


@dataclass(frozen=True, slots=True)
class SpiaBenchArgs:
    """The parameters of ``bench spia`` (its CLI options of the same names)."""

    profile: str = "ch5-1"
    cases: int = 1000
    seed: int = 0
    workers: int = 2
    timing_cases: int = 50
    tool_layout: str = DEFAULT_TOOL_LAYOUT
    ceiling_cases: int = 200
    start_tool: str = DEFAULT_START_TOOL
    relegation: str = DEFAULT_RELEGATION

    @property
    def options(self) -> CaseOptions:
        return CaseOptions(self.tool_layout, self.start_tool, self.relegation)


def run_benchmark(args: SpiaBenchArgs, progress: bool = False, backend: Any = None
                  ) -> dict[str, Any]:
    """The JSON-ready result. The dataset is ``backends.dataset.generate_dataset`` on
    ``backend`` (default: ``workers`` local processes; the frame is the same on any backend
    for the same seed). The timing runs in this process on the local backend and as backend
    tasks on any other, timing each case inside the worker that runs it."""
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.backends.dataset import generate_dataset

    profile, cases, seed, workers = args.profile, args.cases, args.seed, args.workers
    timing_cases, tool_layout, ceiling_cases = (args.timing_cases, args.tool_layout,
                                                args.ceiling_cases)
    options = args.options
    backend = backend or LocalBackend(workers)
    t0 = time.perf_counter()
    with progress_bar(total=cases, enabled=progress, desc="spia bench") as bar:
        frame = generate_dataset(profile, cases, seed, backend=backend, progress=bar.update,
                                 chunk_fn=functools.partial(bench_chunk, options=options))
    dataset_s = time.perf_counter() - t0
    eff = frame[efficiency_columns()].to_numpy()
    mean = eff.mean(axis=0)
    ranking = [int(k) for k in np.argsort(-mean, kind="stable")]
    top = ranking[0]
    n_timing = min(timing_cases, cases)
    if backend.name == "local":
        ms, cpu_ms = time_all_heuristics(profile, seed, n_timing, options)
    else:
        ms, cpu_ms = _time_on(backend, profile, seed, n_timing, options)
    return {
        "benchmark": "spia",
        "profile": profile,
        "cases": cases,
        "seed": seed,
        "methods": {
            "baseline": _stats(frame["baseline_efficiency"].to_numpy()),
            "spia_avg": _stats(eff.mean(axis=1)),
            "spia_top": {**_stats(eff[:, top]), "heuristic_id": top},
        },
        "ranking": ranking,
        "heuristic_mean_efficiency": [float(v) for v in mean],
        "ms_all_heuristics_median": float(np.median(ms)),
        "cpu_ms_all_heuristics_median": float(np.median(cpu_ms)),
        "separation_violations": int(frame["separation_violations"].sum()),
        "tool_changes_mean": {"baseline": float(frame["baseline_tool_changes"].mean()),
                              "spia_top": float(frame[f"tool_changes_{top:02d}"].mean())},
        "tasks_per_case_mean": float(frame["n_tasks"].mean()),
        "dataset_seconds": dataset_s,
        "workers": workers if backend.name == "local" else backend.workers,
        "thesis": {**THESIS[profile], "top_heuristic_id": THESIS_TOP_ID,
                   "r2_lambda_0": THESIS_R2[profile]},
        "tool_layout": tool_layout,
        "start_tool": options.start_tool,
        "relegation": options.relegation,
        **fit_quality(frame),
        "vbs_efficiency_mean": float(eff.max(axis=1).mean()),
        "decomposition": makespan_decomposition(profile, seed, cases, top, options),
        "ceiling": (ceiling(profile, seed, min(ceiling_cases, cases), options)
                    if ceiling_cases > 0 else None),
    }


def format_table(result: dict[str, Any]) -> str:
    th = result["thesis"]
    lines = [f"Seed B Table 5.4, profile {result['profile']}: {result['cases']} cases, seed "
             f"{result['seed']} (efficiency %, min / avg / max; thesis beside)",
             f"{'method':<12}{'min':>7}{'avg':>7}{'max':>7}   {'thesis':>20}"]
    for key in ("baseline", "spia_avg", "spia_top"):
        row = result["methods"][key]
        t = th[key]
        lines.append(f"{key:<12}{100 * row['efficiency_min']:>7.1f}"
                     f"{100 * row['efficiency_mean']:>7.1f}{100 * row['efficiency_max']:>7.1f}"
                     f"   {t[0]:>6.1f}{t[1]:>7.1f}{t[2]:>7.1f}")
    lines.append(f"top heuristic id {result['methods']['spia_top']['heuristic_id']} "
                 f"(thesis: {th['top_heuristic_id']} = M28); all 32 heuristics on one case: "
                 f"{result['ms_all_heuristics_median']:.1f} ms median wall, "
                 f"{result['cpu_ms_all_heuristics_median']:.1f} ms CPU; separation violations: "
                 f"{result['separation_violations']}; dataset {result['dataset_seconds']:.1f} s "
                 f"on {result['workers']} workers")
    vbs = 100 * result["vbs_efficiency_mean"]
    lines.append(f"tool layout {result['tool_layout']}; start tool "
                 f"{result.get('start_tool', DEFAULT_START_TOOL)}; relegation "
                 f"{result.get('relegation', DEFAULT_RELEGATION)}; VBS {vbs:.1f}; "
                 f"Table 5.5 at lambda = 0: "
                 f"mean per-heuristic R^2 {result['r2_mean']:.3f}, "
                 f"pooled R^2 {result['r2_pooled']:.3f} (thesis {th['r2_lambda_0']:.3f})")
    if result["ceiling"]:
        c = result["ceiling"]
        lines.append(f"ceiling (CP-SAT, separation ignored) on {c['cases']} cases: mean "
                     f"{100 * c['efficiency_mean']:.1f} %, proven on "
                     f"{100 * c['proven_fraction']:.0f} %")
    for key, d in result["decomposition"].items():
        lines.append(f"longest robot, {key}: makespan {d['makespan_s']:.0f} s = drilling "
                     f"{d['drilling_s']:.0f} + waits {d['waits_s']:.0f} + tool changes "
                     f"{d['tool_changes_s']:.0f} (ideal t_min {d['ideal_s']:.0f} s)")
    return "\n".join(lines)
