"""``assemblyzoo bench per-decision``: per-decision heuristic selection against the per-case
oracle of fixed heuristics (issue 14), on held-out leftover cases of seed B Ch. 5.

Cases ``0 .. cases-1`` of ``case_seed(seed, ·)`` are held out; the training cases are the
next ``train_cases`` indices, so no held-out seed is ever trained on. On the training cases
the SBS (best mean of the 32 fixed heuristics) is found and the learned per-decision policy
(``policies/per_decision.py``) is trained by DAgger on one-step rollout values with the SBS as
base. On every held-out case: the Table 5.4 baseline, the SBS, the VBS (per-case best of the
32), the fortified one-step rollout with the SBS as base (``planners/scheduling/rollout.py``),
and the learned policy; on the first ``optimum_cases`` cases also the CP-SAT optimum of the
case (``leftover_oracle``) when it is available. ``closed_gap_vs_vbs`` is
(method - SBS) / (VBS - SBS) on mean efficiency; times are per case, in this process.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from tqdm import tqdm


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


def _efficiency(case: Any, result: Any) -> float:
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    return efficiency_eq_5_3(case, result.makespan, result.tool_changes)


def _summary(eff: list[float], ms: list[float]) -> dict[str, float]:
    return {"efficiency_mean": float(np.mean(eff)), "efficiency_std": float(np.std(eff)),
            "ms_per_case_median": float(np.median(ms)) if ms else None}  # type: ignore[dict-item]


def run_benchmark(args: PerDecisionArgs, progress: bool = False) -> dict[str, Any]:
    """The JSON-ready result (module docstring)."""
    from assemblyzoo.envs.wing.spia_case import baseline_schedule, generate_case
    from assemblyzoo.planners.scheduling.rollout import RolloutParams, rollout
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.policies.per_decision import PerDecisionPolicy, dagger, spia_process
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    if args.cases < 1 or args.train_cases < 1:
        raise ValueError("cases and train_cases must be >= 1")
    train = [generate_case(args.profile, case_seed(args.seed, args.cases + c))
             for c in range(args.train_cases)]
    t0 = time.perf_counter()
    train_eff = np.array([[_efficiency(c, spia(c.problem, k)) for k in range(32)]
                          for c in train])
    sbs = int(np.argmax(train_eff.mean(axis=0)))
    held = [generate_case(args.profile, case_seed(args.seed, c)) for c in range(args.cases)]
    curve: list[dict[str, float]] = []
    curve_s = 0.0  # time spent scoring the curve, not training

    def score(it: int, n_rows: int) -> None:
        nonlocal curve_s
        if not args.curve:
            return
        t = time.perf_counter()
        e = [_efficiency(c, policy.play(c.problem)[0]) for c in held]
        curve.append({"iteration": it + 1, "rows": n_rows, "efficiency_mean": float(np.mean(e))})
        curve_s += time.perf_counter() - t

    policy = PerDecisionPolicy(base=sbs)
    policy, rows, added = dagger(spia_process([c.problem for c in train], base=sbs),
                                 range(len(train)), policy, args.dagger_iterations, score)
    train_s = time.perf_counter() - t0 - curve_s
    rl_model, rl_cloned, rl_summary = None, None, None
    if args.rl_steps > 0:
        from assemblyzoo.training.per_decision_rl import PerDecisionRLArgs
        from assemblyzoo.training.per_decision_rl import train as train_rl

        rl_model, rl_cloned, rl_summary = train_rl(
            PerDecisionRLArgs(profile=args.profile, steps=args.rl_steps, seed=args.seed),
            [case_seed(args.seed, args.cases + c) for c in range(args.train_cases)],
            policy, train)

    eff: dict[str, list[float]] = {k: [] for k in ("baseline", "sbs", "vbs", "rollout",
                                                    "learned_il", "learned_rl",
                                                    "learned_rl_warm_start", "optimum")}
    ms: dict[str, list[float]] = {k: [] for k in eff}
    oracle: list[dict[str, float]] = []
    params = RolloutParams(base=sbs)
    example: dict[str, Any] = {}
    for c in tqdm(range(args.cases), disable=not progress, desc="held-out cases"):
        case = held[c]
        p = case.problem
        t = time.perf_counter()
        eff["baseline"].append(baseline_schedule(case).efficiency)
        ms["baseline"].append(1e3 * (time.perf_counter() - t))
        t = time.perf_counter()
        res = spia(p, sbs)
        ms["sbs"].append(1e3 * (time.perf_counter() - t))
        eff["sbs"].append(_efficiency(case, res))
        t = time.perf_counter()
        all32 = [_efficiency(case, spia(p, k)) for k in range(32)]
        ms["vbs"].append(1e3 * (time.perf_counter() - t))
        eff["vbs"].append(max(all32))
        t = time.perf_counter()
        ro = rollout(p, params)
        ms["rollout"].append(1e3 * (time.perf_counter() - t))
        eff["rollout"].append(_efficiency(case, ro.result))
        t = time.perf_counter()
        learned, _ = policy.play(p)
        ms["learned_il"].append(1e3 * (time.perf_counter() - t))
        eff["learned_il"].append(_efficiency(case, learned))
        results = {"sbs": res, "rollout": ro.result, "learned_il": learned}
        if rl_model is not None:
            from assemblyzoo.training.per_decision_rl import play as play_rl

            t = time.perf_counter()
            results["learned_rl"] = play_rl(rl_model, case)[0]
            ms["learned_rl"].append(1e3 * (time.perf_counter() - t))
            eff["learned_rl"].append(_efficiency(case, results["learned_rl"]))
            if rl_cloned is not None:
                eff["learned_rl_warm_start"].append(
                    _efficiency(case, play_rl(rl_cloned, case)[0]))
        if c == 0:
            example = {"case": case, "vbs": spia(p, int(np.argmax(all32))),
                       "vbs_heuristic": int(np.argmax(all32)), **results}
        if c < args.optimum_cases:
            oracle.append(_optimum(case, args.optimum_limit, results, all32))
            eff["optimum"].append(oracle[-1]["efficiency"])
            ms["optimum"].append(oracle[-1]["ms"])
            if c == 0:
                example["optimum"] = oracle[-1]["result"]
    methods: dict[str, Any] = {k: _summary(v, ms[k]) for k, v in eff.items() if v}
    methods.setdefault("learned_rl", None)  # None: --rl-steps 0
    mean = {k: v["efficiency_mean"] for k, v in methods.items() if v}
    spread = mean["vbs"] - mean["sbs"]
    return {
        "benchmark": "per-decision", "config": asdict(args), "sbs_heuristic": sbs,
        "methods": methods,
        "closed_gap_vs_vbs": {k: (v - mean["sbs"]) / spread if spread > 0 else None
                              for k, v in mean.items()},
        "optimum": _optimum_summary(oracle) if oracle else None,
        "training": {"seconds": train_s, "rows": len(rows.y), "rows_per_iteration": added,
                     "cases": args.train_cases, "rl": rl_summary},
        "ms_one_spia_run_median": methods["sbs"]["ms_per_case_median"],
        "learning_curve": curve,
        "efficiency_per_case": {k: [float(x) for x in v] for k, v in eff.items() if v},
        "_example": example,  # objects for the report's Gantt chart; not written to JSON
    }


def _optimum(case: Any, limit: float, results: dict[str, Any], all32: list[float]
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
            "proven": bool(opt.proven), "ms": dt, "gaps": gaps, "vbs": max(all32),
            "result": opt}


def _optimum_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    keys = rows[0]["gaps"].keys()
    return {"cases": len(rows), "proven_fraction": float(np.mean([r["proven"] for r in rows])),
            "gap_mean": float(np.mean([r["gaps"]["optimum"] for r in rows])),
            "method_gap_mean": {k: float(np.mean([r["gaps"][k] for r in rows])) for k in keys}}


def format_table(result: dict[str, Any]) -> str:
    c = result["config"]
    lines = [f"Per-decision selection, {c['profile']}: {c['cases']} held-out cases (seed "
             f"{c['seed']}), trained on {c['train_cases']}; SBS = id {result['sbs_heuristic']}",
             f"{'method':<22}{'eff. mean %':>12}{'std':>7}{'ms/case':>10}{'closed gap':>12}"]
    for k, m in result["methods"].items():
        if m is None:
            lines.append(f"{k:<22}{'(not trained)':>12}")
            continue
        gap = result["closed_gap_vs_vbs"].get(k)
        lines.append(f"{k:<22}{100 * m['efficiency_mean']:>12.1f}{100 * m['efficiency_std']:>7.1f}"
                     + (f"{m['ms_per_case_median']:>10.1f}" if m["ms_per_case_median"]
                        is not None else f"{'–':>10}")
                     + (f"{100 * gap:>11.0f}%" if gap is not None else ""))
    tr = result["training"]
    lines.append(f"training: {tr['seconds']:.1f} s, {tr['rows']} rows "
                 f"{tr['rows_per_iteration']}")
    if result["optimum"]:
        o = result["optimum"]
        lines.append(f"optimum on {o['cases']} cases: proven {100 * o['proven_fraction']:.0f} %, "
                     f"its gap to the bound {100 * o['gap_mean']:.2f} %; methods' gaps: "
                     + ", ".join(f"{k} {100 * v:.1f} %" for k, v in o["method_gap_mean"].items()))
    return "\n".join(lines)
