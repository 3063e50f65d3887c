"""The main job's headline: the few numbers a user reads first, for the terminal summary
and the report's Summary (Tables 5.4 and 5.6 and the per-decision result, issue 24 item 4)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from assemblyzoo.policies.features import efficiency_columns

if TYPE_CHECKING:
    import pandas as pd

#: the learned selector of the headline and the example case: chosen in advance (the strongest
#: in ``bench selection``'s CV), never by its score on the test cases it is reported on
LEARNED_SELECTOR = "forest"


def learned_selector(selection: dict[str, Any]) -> str:
    """The learned selector the headline reports (``LEARNED_SELECTOR``; k-means if the
    selection stage has none)."""
    return LEARNED_SELECTOR if LEARNED_SELECTOR in selection["test"] else "kmeans"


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
            "closed_gap_learned_extended": sel["closed_gap"].get("forest_extended"),
            "per_decision": per_decision_headline(result.get("per_decision"))}


#: the per-decision methods of the headline, in the order they are printed
HEADLINE_METHODS: dict[str, str] = {
    "baseline": "baseline", "sbs": "SBS", "vbs": "VBS", "rollout": "rollout",
    "learned_il": "learned", "learned_rl": "PPO", "optimum": "CP-SAT"}


def per_decision_headline(stage: dict[str, Any] | None) -> dict[str, Any] | None:
    """Per profile: each method's held-out mean efficiency with its 95 % interval, median ms
    per case, and its gap to the optimum (points of efficiency below the CP-SAT schedule on
    the cases CP-SAT solved, both means over those same cases). The CP-SAT row's own mean
    is over its cases only (``cases`` says how many; issue 26)."""
    if not stage:
        return None
    out: dict[str, Any] = {}
    for profile, r in stage["profiles"].items():
        opt = r.get("optimum") or {}
        same = opt.get("method_efficiency_mean", {})
        rows = {}
        for k in HEADLINE_METHODS:
            m = (opt.get("methods") or {}).get(k) if k == "optimum" else r["methods"].get(k)
            if m is None:
                continue
            gap = (same["optimum"] - same[k]) if k in same and "optimum" in same else None
            rows[k] = {"efficiency_mean": m["efficiency_mean"],
                       "efficiency_ci95": m.get("efficiency_ci95"),
                       "ms_per_case_median": m["ms_per_case_median"],
                       "gap_to_optimum": gap,
                       "cases": opt.get("cases") if k == "optimum" else r["config"]["cases"]}
        out[profile] = {"methods": rows, "held_out_cases": r["config"]["cases"],
                        "sbs_heuristic": r["sbs_heuristic"],
                        "optimum_cases": opt.get("cases", 0),
                        "optimum_proven_fraction": opt.get("proven_fraction")}
    return out


def format_per_decision(head: dict[str, Any]) -> list[str]:
    """One line per profile of the per-decision headline (for the terminal)."""
    lines = []
    for profile, h in head.items():
        parts = []
        for k, m in h["methods"].items():
            ci = m["efficiency_ci95"]
            label = HEADLINE_METHODS[k] + (f" (id {h['sbs_heuristic']})" if k == "sbs" else
                                           f" (its {m['cases']} cases)" if k == "optimum"
                                           else "")
            text = (f"{label} {100 * m['efficiency_mean']:.1f}"
                    + (f" ± {100 * ci:.1f}" if ci is not None else "") + " %")
            if m["ms_per_case_median"] is not None:
                text += f", {m['ms_per_case_median']:.0f} ms"
            if m["gap_to_optimum"] is not None and k != "optimum":
                text += f", gap {100 * m['gap_to_optimum']:.1f}"
            parts.append(text)
        proven = h["optimum_proven_fraction"]
        lines.append(f"Per-decision {profile} ({h['held_out_cases']} held-out cases; CP-SAT on "
                     f"{h['optimum_cases']}" + (f", {100 * proven:.0f} % proven" if proven
                                                 is not None else "")
                     + "): " + "; ".join(parts))
    return lines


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
        *format_per_decision(h.get("per_decision") or {}),
        f"report: {Path(c['out']) / 'report.html'}",
    ])


def table_5_4(frame: pd.DataFrame, profile: str) -> dict[str, Any]:
    """Seed B Table 5.4 on every case: baseline, SPIA over all 32 heuristics, top heuristic."""
    from assemblyzoo.training.experiments.spia_bench import THESIS, THESIS_TOP_ID

    eff = frame[efficiency_columns()].to_numpy()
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
