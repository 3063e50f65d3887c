"""Seed B Tables 5.4 and 5.5 beside the thesis, both profiles, with what explains the gap.

``fidelity_tables`` takes one SPIA dataset per profile (``spia_dataset`` rows, every case's
baseline and 32 heuristic efficiencies) and returns, per profile: Table 5.4 (min / mean / max
and the mean's 95 % confidence interval, normal approximation), the top heuristic and the VBS;
Table 5.5 at lambda = 0 with both R^2 definitions (``spia_bench.fit_quality``); the
decomposition of the longest robot's makespan (``spia_bench.makespan_decomposition``) and
the ceiling no schedule can pass (``spia_bench.ceiling``). ``why_we_differ`` turns those
measurements into the report's short paragraphs; every number in them is measured.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from assemblyzoo.policies.features import efficiency_columns

Z95 = 1.959964  # two-sided 95 % normal quantile


def _stats(values: np.ndarray) -> dict[str, float]:
    half = Z95 * float(values.std(ddof=1)) / np.sqrt(len(values)) if len(values) > 1 else 0.0
    mean = float(values.mean())
    return {"efficiency_min": float(values.min()), "efficiency_mean": mean,
            "efficiency_max": float(values.max()), "ci95_low": mean - half,
            "ci95_high": mean + half}


def profile_tables(frame: pd.DataFrame, profile: str, seed: int, tool_layout: str,
                   decomposition_cases: int = 200, ceiling_cases: int = 100) -> dict[str, Any]:
    """The fidelity figures of one profile's dataset (cases ``case_seed(seed, 0..n-1)``)."""
    from assemblyzoo.training.experiments.spia_bench import (
        THESIS,
        THESIS_R2,
        ceiling,
        fit_quality,
        makespan_decomposition,
    )

    eff = frame[efficiency_columns()].to_numpy()
    mean = eff.mean(axis=0)
    top = int(np.argmax(mean))
    n = len(frame)
    return {
        "profile": profile, "cases": n, "tool_layout": tool_layout,
        "table_5_4": {"baseline": _stats(frame["baseline_efficiency"].to_numpy()),
                      "spia_avg": _stats(eff.mean(axis=1)),
                      "spia_top": {**_stats(eff[:, top]), "heuristic_id": top}},
        "vbs": _stats(eff.max(axis=1)),
        "table_5_5": fit_quality(frame),
        "decomposition": makespan_decomposition(profile, seed, min(decomposition_cases, n),
                                                top, tool_layout),
        "ceiling": ceiling(profile, seed, min(ceiling_cases, n), tool_layout)
        if ceiling_cases > 0 else None,
        "tool_changes_mean": {"baseline": float(frame["baseline_tool_changes"].mean()),
                              "spia_top": float(frame[f"tool_changes_{top:02d}"].mean())},
        "tasks_per_case_mean": float(frame["n_tasks"].mean()),
        "thesis": {**THESIS[profile], "r2_lambda_0": THESIS_R2[profile], "top_heuristic_id": 27},
    }


def _profile_task(task: tuple[pd.DataFrame, str, int, str, int, int]) -> dict[str, Any]:
    return profile_tables(*task)


def fidelity_tables(frames: dict[str, pd.DataFrame], seed: int, tool_layout: str,
                    decomposition_cases: int = 200, ceiling_cases: int = 100,
                    backend: Any = None) -> dict[str, Any]:
    """``profile_tables`` of every profile's frame, one task per profile on ``backend``
    (default: this process), and the paragraphs explaining them."""
    from assemblyzoo.training.backends import LocalBackend

    backend = backend or LocalBackend(1)
    names = list(frames)
    tasks = [(frames[p], p, seed, tool_layout, decomposition_cases, ceiling_cases)
             for p in names]
    done = dict(backend.imap_unordered(_profile_task, tasks))
    per = {p: done[i] for i, p in enumerate(names)}
    return {"profiles": per, "why": why_we_differ(per)}


def why_we_differ(per: dict[str, dict[str, Any]]) -> dict[str, str]:
    """One paragraph per table, built from the measured figures of every profile."""
    t54, t55 = [], []
    for p, r in per.items():
        t, th, d = r["table_5_4"], r["thesis"], r["decomposition"]
        base, top = t["baseline"], t["spia_top"]
        parts = [f"{p}: baseline {100 * base['efficiency_mean']:.1f} % (95 % CI "
                 f"{100 * base['ci95_low']:.1f}-{100 * base['ci95_high']:.1f}; thesis "
                 f"{th['baseline'][1]:.1f}), SPIA top {100 * top['efficiency_mean']:.1f} % "
                 f"(thesis {th['spia_top'][1]:.1f})."]
        for key, label in (("baseline", "baseline"), ("spia_top", "SPIA top")):
            m = d[key]
            parts.append(f"The {label}'s longest robot runs {m['makespan_s']:.0f} s against "
                         f"t_min = {m['ideal_s']:.0f} s: {m['drilling_s']:.0f} s drilling "
                         f"({m['drilling_s'] - m['ideal_s']:+.0f} s over an even share), "
                         f"{m['tool_changes_s']:.0f} s of tool changes, {m['waits_s']:.0f} s "
                         f"of waits.")
        c = r.get("ceiling")
        if c:
            gap_to_thesis = 100 * c["efficiency_mean"] - th["spia_top"][1]
            parts.append(
                f"No schedule can beat the optimal assignment with tool changes counted and "
                f"separation ignored: {100 * c['efficiency_mean']:.1f} % on our first "
                f"{c['cases']} cases (proven on {100 * c['proven_fraction']:.0f} %); the "
                f"thesis's SPIA top lies {abs(gap_to_thesis):.1f} points "
                + ("below it, so what separates us from the thesis is SPIA's allocation on "
                   "our cases, not a case model that cannot reach its figure."
                   if gap_to_thesis > 0 else
                   "above it: our case model cannot reach the thesis's figure."))
        t54.append(" ".join(parts))
        q = r["table_5_5"]
        t55.append(f"{p}: at lambda = 0 the mean of the 32 per-heuristic R^2 is "
                   f"{q['r2_mean']:.3f}, the R^2 pooled over all (case, heuristic) cells "
                   f"{q['r2_pooled']:.3f}; the thesis's Avg. R^2 is {th['r2_lambda_0']:.3f}.")
    closer = sum(abs(r["table_5_5"]["r2_pooled"] - r["thesis"]["r2_lambda_0"])
                 < abs(r["table_5_5"]["r2_mean"] - r["thesis"]["r2_lambda_0"])
                 for r in per.values())
    t55.append(
        f"The pooled figure is the closer one on {closer} of {len(per)} profiles. Pooling "
        "credits the models with the spread between the heuristics' mean efficiencies (each "
        "model has its own bias), which per-heuristic R^2 removes; the per-heuristic figure "
        "measures only what the seven case variables say about one heuristic across cases. "
        "The thesis's \"Avg. R^2\" reads as the mean of per-heuristic fits, but its values "
        "are nearer our pooled ones.")
    return {"table_5_4": " ".join(t54), "table_5_5": " ".join(t55)}
