"""The summaries and tables of ``bench per-decision`` (docs/cli.md#benchmarks): a method's
efficiency mean, std and 95 % interval (``Z95``) and median ms per case, every method on one
set of cases with its closed gap (method - SBS) / (VBS - SBS) (``_on_cases``, issue 26), the
``optimum`` block over the optimum's own cases (``_optimum_summary``), the methods of the
result (``METHODS``, ``SUBSET_METHODS``) and ``format_table``, the bench's printed tables.
``training/experiments/per_decision_bench.py`` builds its result with them and re-exports
them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from assemblyzoo.policies.single_best import SingleBest

#: 95 % normal quantile of the intervals (the report's and the summary's)
Z95 = 1.959964


def _summary(eff: list[float], ms: list[float]) -> dict[str, float | None]:
    n = len(eff)
    std = float(np.std(eff))
    return {"efficiency_mean": float(np.mean(eff)), "efficiency_std": std,
            "efficiency_ci95": Z95 * float(np.std(eff, ddof=1)) / n ** 0.5 if n > 1 else None,
            "ms_per_case_median": float(np.median(ms)) if ms else None}


METHODS: tuple[str, ...] = ("baseline", "sbs", "vbs", "rollout", "learned_il", "learned_rl",
                            "learned_rl_warm_start", "optimum")
#: the methods run on a subset of the held-out cases only (reported on that subset)
SUBSET_METHODS: tuple[str, ...] = ("optimum",)


def _on_cases(rows: list[dict[str, Any]], methods: Sequence[str]) -> dict[str, Any]:
    """Every method of ``methods`` that ran on all of ``rows``: its summary over those cases
    and its closed gap (method - SBS) / (VBS - SBS) on them (one set of cases, issue 26)."""
    summaries = {k: _summary([r["eff"][k] for r in rows],
                             [r["ms"][k] for r in rows if k in r["ms"]])
                 for k in methods if rows and all(k in r["eff"] for r in rows)}
    mean = {k: float(v["efficiency_mean"] or 0.0) for k, v in summaries.items()}
    spread = mean["vbs"] - mean["sbs"]
    return {"methods": summaries,
            "closed_gap_vs_vbs": {k: (v - mean["sbs"]) / spread if spread > 0 else None
                                  for k, v in mean.items()}}


def _optimum_summary(oracle: list[dict[str, Any]], same: list[dict[str, Any]]
                     ) -> dict[str, Any]:
    """The optimum's cases (``same``: their rows): proven share, gaps to its bound, and every
    method on those same cases: ``methods`` (summaries), ``closed_gap_vs_vbs`` and
    ``method_efficiency_mean`` (the optimum's own row is a mean over them only, so it is
    compared with these, never with the means over every case)."""
    keys = oracle[0]["gaps"].keys()
    return {"cases": len(oracle), "case_indices": [int(r["case"]) for r in same],
            **_on_cases(same, METHODS),
            "proven_fraction": float(np.mean([r["proven"] for r in oracle])),
            "gap_mean": float(np.mean([r["gaps"]["optimum"] for r in oracle])),
            "method_gap_mean": {k: float(np.mean([r["gaps"][k] for r in oracle])) for k in keys},
            "method_efficiency_mean": {k: float(np.mean([r["eff"][k] for r in same]))
                                       for k in same[0]["eff"]}}


def _rows(methods: dict[str, Any], gaps: dict[str, Any]) -> list[str]:
    """One table line per method: mean and std %, median ms per case, closed gap."""
    lines = [f"{'method':<22}{'eff. mean %':>12}{'std':>7}{'ms/case':>10}{'closed gap':>12}"]
    for k, m in methods.items():
        if m is None:
            lines.append(f"{k:<22}{'(not trained)':>12}")
            continue
        gap = gaps.get(k)
        lines.append(f"{k:<22}{100 * m['efficiency_mean']:>12.1f}{100 * m['efficiency_std']:>7.1f}"
                     + (f"{m['ms_per_case_median']:>10.1f}" if m["ms_per_case_median"]
                        is not None else f"{'–':>10}")
                     + (f"{100 * gap:>11.0f}%" if gap is not None else ""))
    return lines


def format_table(result: dict[str, Any]) -> str:
    """The bench's tables: every method on every held-out case, then, with the optimum, every
    method on the optimum's cases (each table's means and gaps over its own cases)."""
    c = result["config"]
    sbs = result.get("sbs")
    why = (f"; {SingleBest.from_dict(sbs).describe()}" if sbs
           else f"; SBS = id {result['sbs_heuristic']}")
    lines = [f"Per-decision selection, {c['profile']}: {c['cases']} held-out cases (seed "
             f"{c['seed']}), trained on {c['train_cases']}{why}",
             f"on all {c['cases']} held-out cases:",
             *_rows(result["methods"], result["closed_gap_vs_vbs"])]
    tr = result["training"]
    lines.append(f"training: {tr['seconds']:.1f} s, {tr['rows']} rows "
                 f"{tr['rows_per_iteration']}")
    for p in result["learning_curve"]:
        expert = p.get("expert_efficiency_mean")
        lines.append(f"  iteration {p['iteration']} ({p.get('kind', 'dagger')}, {p['rows']} rows):"
                     f" policy {100 * p['efficiency_mean']:.2f} %"
                     + ("" if expert is None else f", its expert {100 * expert:.2f} %"))
    o = result["optimum"]
    if o:
        lines += [f"on the {o['cases']} optimum cases (held-out cases 0..{o['cases'] - 1}; "
                  f"means and closed gaps over those cases only):",
                  *_rows(o["methods"], o["closed_gap_vs_vbs"]),
                  f"optimum: proven {100 * o['proven_fraction']:.0f} %, its gap to the bound "
                  f"{100 * o['gap_mean']:.2f} %; methods' gaps: "
                  + ", ".join(f"{k} {100 * v:.1f} %" for k, v in o["method_gap_mean"].items())]
    return "\n".join(lines)
