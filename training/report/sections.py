"""The report's sections, built from the main job's ``results.json`` (plain data in)."""

from __future__ import annotations

from typing import Any

from assemblyzoo.policies.single_best import SingleBest
from assemblyzoo.training.main_job_summary import format_per_decision
from assemblyzoo.training.report.document import Bullets, Figure, Pre, Section, Table

SELECTOR_LABELS = {
    "sbs": "SBS: single best heuristic (training)", "vbs": "VBS: per-case oracle",
    "random": "random heuristic", "kmeans": "k-means clusters (thesis II)",
    "axis_aligned": "axis-aligned partition (thesis I)",
    "kmeans_relative": "k-means, relative modes", "axis_relative": "axis-aligned, relative modes",
    "forest": "extra-trees on relative efficiency (learned)",
    "forest_extended": "extra-trees, Table 5.3 + extended case features (learned)",
    "best_of_2": "best of 2 runs (portfolio, not a selector)",
    "best_of_3": "best of 3 runs (portfolio, not a selector)",
}
THESIS_SELECTOR = {"sbs": "sbs", "vbs": "vbs", "kmeans": "kmeans", "axis_aligned": "axis_aligned"}


def _pct(v: float | None, digits: int = 1) -> str:
    return "–" if v is None or v != v else f"{100 * v:.{digits}f}"


def summary(result: dict[str, Any]) -> Section:
    h, c, s = result["headline"], result["config"], result["seconds"]
    sel = result["selection"]
    return Section("Summary", [
        f"Seed B (Tereshchuk 2020) Ch. 5 reproduced on {c['cases']} seeded leftover cases of "
        f"failure profile {c['profile']} (cell: {c['cell']}; seed {c['seed']}); "
        f"{sel['n_train']} training and {sel['n_test']} held-out test cases. Efficiencies are "
        f"eq. 5.3 efficiencies of the leftover stage, in %.",
        Bullets((
            f"Table 5.4: the SPIA top heuristic (id {h['top_heuristic_id']}, "
            f"M{h['top_heuristic_id'] + 1}) averages {_pct(h['spia_top_mean'])} % against the "
            f"baseline's {_pct(h['baseline_mean'])} % (SPIA over all 32 heuristics: "
            f"{_pct(h['spia_avg_mean'])} %).",
            f"Table 5.6 (held out): SBS {_pct(h['test_sbs'], 2)} %; k-means "
            f"{_pct(h['test_kmeans'], 2)} % (closed gap {_pct(h['closed_gap_kmeans'])} %), "
            f"axis-aligned {_pct(h['test_axis_aligned'], 2)} % (closed gap "
            f"{_pct(h['closed_gap_axis_aligned'])} %), learned ({h['learned_selector']}) "
            f"{_pct(h['test_learned'], 2)} % (closed gap {_pct(h['closed_gap_learned'])} %)"
            + (f"; learned on extended features {_pct(h['test_learned_extended'], 2)} % "
               f"(closed gap {_pct(h['closed_gap_learned_extended'])} %)"
               if h.get("test_learned_extended") is not None else "")
            + f"; VBS oracle {_pct(h['test_vbs'], 2)} %.",
            *(f"{line} (efficiency %, ± its 95 % interval; ms per case on one core; gap: "
              f"points below the CP-SAT schedule on the cases CP-SAT solved)."
              for line in format_per_decision(h.get("per_decision") or {})),
            f"Run time {s['total']:.1f} s on backend {c['backend']} with {c['workers']} workers "
            f"(preset {c.get('preset', 'quick')}; dataset {s['dataset']:.1f} s, selection "
            f"{s['selection']:.1f} s, per-decision {s.get('per_decision', 0.0):.1f} s)"
            + (f"; resumed: {', '.join(result['resumed_stages'])} reused from the "
               f"interrupted run." if result.get("resumed_stages") else "."),
        )),
    ])


def table_5_4(result: dict[str, Any]) -> Section:
    t = result["table_5_4"]
    th = t.get("thesis") or {}
    rows = []
    labels = {"baseline": "baseline (Ch. 3 leftover scheduler)",
              "spia_avg": "SPIA, mean of the 32 heuristics",
              "spia_top": f"SPIA top heuristic (id {t['methods']['spia_top']['heuristic_id']})"}
    for key, label in labels.items():
        m, ref = t["methods"][key], th.get(key)
        rows.append((label, _pct(m["efficiency_min"]), _pct(m["efficiency_mean"]),
                     _pct(m["efficiency_max"]),
                     *((f"{v:.1f}" for v in ref) if ref else ("–", "–", "–"))))
    top_rank = t["ranking"][:5]
    return Section("Table 5.4: baseline vs SPIA", [
        Table(("method", "min %", "mean %", "max %", "thesis min", "thesis mean",
               "thesis max"),
              tuple(rows), f"Efficiency (%) over all {result['config']['cases']} cases; the "
                           f"thesis's values (1000 cases) beside."),
        Bullets((
            f"Top heuristic id {t['methods']['spia_top']['heuristic_id']} (thesis: id "
            f"{th.get('top_heuristic_id', '–')} = M28 = [2, 2, 2, 2]); the five best ids: "
            f"{top_rank}.",
            f"Tool changes per case, mean: baseline {t['tool_changes_mean']['baseline']:.2f}, "
            f"top heuristic {t['tool_changes_mean']['spia_top']:.2f}; leftover tasks per case "
            f"{t['tasks_per_case_mean']:.1f}.",
            f"Separation violations (baseline and every heuristic, every case): "
            f"{t['separation_violations']}.",
        )),
        Figure("figures/efficiency.png",
               "Left: per-case efficiency per method; red: the thesis's min-mean-max "
               "(Table 5.4). Right: mean efficiency of every heuristic."),
    ])


def table_5_5(result: dict[str, Any]) -> Section:
    sel = result["selection"]
    th = {float(r[0]): r for r in (sel.get("thesis") or {}).get("sparsity", [])}
    rows = []
    for r in sel["sparsity"]:
        t = th.get(float(r["lambda"]))
        rows.append((f"{r['lambda']:g}", f"{r['r2_mean']:.3f}",
                     ", ".join(f"c{m}" for m in r["modes"]) or "none",
                     f"{t[1]:.3f}" if t else "", ", ".join(f"c{m}" for m in t[2]) if t else ""))
    return Section("Table 5.5: sparsity of the efficiency models", [
        Table(("λ", "mean R²", "dominant modes", "thesis R²", "thesis modes"), tuple(rows),
              f"STLSQ (pysindy) per heuristic on {sel['n_train']} training cases; λ in % "
              f"efficiency per unit normalised feature."),
        f"Chosen λ = {sel['lambda']:g}, dominant modes "
        f"{', '.join(f'c{m}' for m in sel['modes'])}; modes each clustering selector uses: "
        + "; ".join(f"{k} {', '.join(f'c{m}' for m in v)}"
                    for k, v in sel["selector_modes"].items()) + ".",
    ])


def fidelity(result: dict[str, Any]) -> Section | None:
    """Tables 5.4 and 5.5 of both profiles beside the thesis, and why we differ."""
    fid = result.get("fidelity")
    if not fid:
        return None
    rows54, rows55 = [], []
    labels = {"baseline": "baseline", "spia_avg": "SPIA (avg.)", "spia_top": "SPIA (top)"}
    for p, r in fid["profiles"].items():
        th = r["thesis"]
        for key, label in labels.items():
            m = r["table_5_4"][key]
            name = label + (f", id {m['heuristic_id']}" if key == "spia_top" else "")
            rows54.append((p, name, _pct(m["efficiency_min"]), _pct(m["efficiency_mean"]),
                           f"{_pct(m['ci95_low'])}-{_pct(m['ci95_high'])}",
                           _pct(m["efficiency_max"]), *(f"{v:.1f}" for v in th[key])))
        v = r["vbs"]
        rows54.append((p, "VBS (per-case best of 32)", _pct(v["efficiency_min"]),
                       _pct(v["efficiency_mean"]),
                       f"{_pct(v['ci95_low'])}-{_pct(v['ci95_high'])}",
                       _pct(v["efficiency_max"]), "–", "78.7" if p == "ch5-1" else "77.9", "–"))
        if r.get("ceiling"):
            c = r["ceiling"]
            rows54.append((p, f"ceiling (CP-SAT, {c['cases']} cases)",
                           _pct(c["efficiency_min"]), _pct(c["efficiency_mean"]), "–",
                           _pct(c["efficiency_max"]), "–", "–", "–"))
        q = r["table_5_5"]
        rows55.append((p, f"{q['r2_mean']:.3f}", f"{q['r2_pooled']:.3f}",
                       f"{th['r2_lambda_0']:.3f}"))
    first = next(iter(fid["profiles"].values()))
    return Section("Seed B fidelity: Tables 5.4 and 5.5 beside the thesis", [
        Table(("profile", "method", "min %", "mean %", "95 % CI of the mean", "max %",
               "thesis min", "thesis mean", "thesis max"), tuple(rows54),
              f"{first['cases']} cases per profile, tool layout {first['tool_layout']}; "
              f"thesis VBS from Table 5.6 (test cases)."),
        "Why we differ (Table 5.4): " + fid["why"]["table_5_4"],
        Table(("profile", "mean per-heuristic R² (λ = 0)", "pooled R² (λ = 0)",
               "thesis Avg. R²"), tuple(rows55), "Table 5.5's first row, both definitions."),
        "Why we differ (Table 5.5): " + fid["why"]["table_5_5"],
    ])


def _per_decision_rows(methods: dict[str, Any], gaps: dict[str, Any], n: int
                       ) -> tuple[tuple[str, ...], ...]:
    """One row per method, its mean, 95 % interval, ms per case and closed gap, all over the
    same ``n`` cases (``optimum`` only in the table of its own cases, issue 26)."""
    rows = []
    for k, m in methods.items():
        if m is None:
            rows.append((k, "not trained", "–", "–", "–"))
            continue
        half = 1.959964 * m["efficiency_std"] / max(1, n - 1) ** 0.5
        gap, ms = gaps.get(k), m["ms_per_case_median"]
        rows.append((k, f"{100 * m['efficiency_mean']:.1f}",
                     f"{100 * (m['efficiency_mean'] - half):.1f}-"
                     f"{100 * (m['efficiency_mean'] + half):.1f}",
                     "–" if ms is None else f"{ms:.1f}",
                     "–" if gap is None else f"{100 * gap:.0f}"))
    return tuple(rows)


PER_DECISION_HEADER = ("method", "mean %", "95 % CI", "ms per case", "closed gap vs VBS %")


def per_decision(result: dict[str, Any]) -> Section | None:
    """Per-decision selection, both profiles: every method's held-out efficiency with a 95 %
    interval on every held-out case, then every method on the optimum's cases (each table
    over its own cases), the oracle's proven fraction and gaps, training time and samples."""
    stage = result.get("per_decision")
    if not stage:
        return None
    parts: list[Any] = []
    for profile, pd_ in stage["profiles"].items():
        c = pd_["config"]
        everywhere = {k: m for k, m in pd_["methods"].items() if k != "optimum"}
        tr, opt = pd_["training"], pd_.get("optimum")
        sbs = pd_.get("sbs")
        chosen = (f"chosen on {SingleBest.from_dict(sbs).cases_text()}" if sbs
                  else "on the training cases")
        parts.append(Table(
            PER_DECISION_HEADER, _per_decision_rows(everywhere, pd_["closed_gap_vs_vbs"],
                                                    c["cases"]),
            f"{profile}: all {c['cases']} held-out cases, trained on {c['train_cases']} "
            f"others; SBS = id {pd_['sbs_heuristic']} ({chosen}), base of the rollout and "
            f"of the learned policies."))
        if opt and "methods" in opt:
            parts.append(Table(
                PER_DECISION_HEADER, _per_decision_rows(opt["methods"],
                                                        opt["closed_gap_vs_vbs"],
                                                        opt["cases"]),
                f"{profile}: every method on the {opt['cases']} held-out cases CP-SAT ran on "
                f"({c['optimum_limit']:.0f} s each); means and closed gaps over those cases "
                f"only."))
        rl = tr.get("rl") or {}
        ei = c.get("expert_iterations", 0)
        text = (f"{profile}: the learned policy ({c.get('learner', 'extra-trees')} on outcome "
                f"features, {c['dagger_iterations']} DAgger iterations on one-step rollout "
                f"values, then {ei} expert iteration{'' if ei == 1 else 's'}) trained in "
                f"{tr['seconds']:.1f} s on {tr['rows']} rows")
        curve = pd_.get("learning_curve") or []
        experts = [p for p in curve if p.get("expert_efficiency_mean") is not None]
        if experts:
            text += ("; held-out efficiency per iteration, the policy (its expert): " + ", ".join(
                f"{p['iteration']} {100 * p['efficiency_mean']:.1f}"
                + (f" ({100 * p['expert_efficiency_mean']:.1f})"
                   if p.get("expert_efficiency_mean") is not None else "") for p in curve))
        if rl:
            text += (f"; MaskablePPO ({rl['steps']} steps, warm-started by cloning it on "
                     f"{rl.get('bc_samples', 0)} decisions) in {rl['seconds']:.1f} s")
        if opt:
            text += (f". CP-SAT proved the optimum on {100 * opt['proven_fraction']:.0f} % of "
                     f"its cases (mean gap to its bound {100 * opt['gap_mean']:.2f} %); mean "
                     "gap to that bound: " + ", ".join(
                         f"{k} {100 * v:.1f} %" for k, v in opt["method_gap_mean"].items()))
        parts += [text + ".", Figure(f"figures/per_decision_curve_{profile}.png",
                                     f"{profile}: held-out efficiency per iteration, and of each "
                                     "expert iteration's expert.")]
    parts.append(Figure("figures/per_decision_gantt.png",
                        f"The first held-out {stage['gantt_profile']} case under SBS, VBS, "
                        "rollout, the learned policies and the CP-SAT schedule."))
    return Section("Per-decision selection", parts)


def table_5_6(result: dict[str, Any]) -> Section:
    sel = result["selection"]
    th = (sel.get("thesis") or {}).get("test", {})
    rows = []
    for name in sel["test"]:
        cv = sel["cv"][name]
        ref = th.get(THESIS_SELECTOR.get(name, ""))
        rows.append((SELECTOR_LABELS.get(name, name), _pct(sel["test"][name], 2),
                     _pct(sel["closed_gap"][name]), _pct(sel["pick_rate"][name]),
                     _pct(cv["mean_efficiency"], 2), _pct(cv["closed_gap_pooled"]),
                     f"{ref:.2f}" if ref else ""))
    figs = []
    captions = {"kmeans": "k-means selector (thesis Fig. 5.6a)",
                "axis_aligned": "axis-aligned selector (thesis Fig. 5.6b)",
                "forest": "learned selector over its two most important features"}
    for name, file in sel.get("plots", {}).items():
        figs.append(Figure(f"figures/{file}", f"Selector map: {captions.get(name, name)}; "
                                              f"circles train, crosses test.", "third"))
    return Section("Table 5.6: heuristic selection on held-out cases", [
        Table(("selector", "test eff. %", "closed gap %", "pick rate %", "CV eff. %",
               "CV gap %", "thesis eff. %"), tuple(rows),
              f"{sel['n_test']} test cases; closed gap = (selector − SBS) / (VBS − SBS); pick "
              f"rate = share of cases where the pick is a per-case best; CV = "
              f"{result['config']['folds']}-fold over all cases. SBS = id "
              f"{sel['sbs_heuristic']}."),
        *figs,
    ])


def example(result: dict[str, Any]) -> Section:
    ex = result["example"]
    k = ex["heuristic_id"]
    return Section("One case: baseline vs the chosen heuristic", [
        f"Held-out case {ex['case']} (failure seed {ex['seed']}), the test case whose baseline "
        f"efficiency is nearest the test median. The {ex['selector']} selector picks heuristic "
        f"id {k} (M{k + 1}): efficiency {_pct(ex['chosen_efficiency'])} % against the "
        f"baseline's {_pct(ex['baseline_efficiency'])} % (best of the 32 on this case: "
        f"{_pct(ex['vbs_efficiency'])} %).",
        Figure("figures/gantt.png", "Leftover-stage Gantt chart, baseline (top) and the chosen "
                                    "heuristic (bottom): drilling coloured by tool, tool "
                                    "changes red, waits hatched."),
        Figure("figures/allocation.png", "Top view of the task allocation (as thesis Fig. "
                                         "3.6): who drills each leftover city."),
    ])


def cell_render(result: dict[str, Any], rendered: str | None) -> Section:
    if rendered is None:
        return Section("The cell", [f"No MuJoCo picture: {result.get('render_error')}"])
    cell = result["config"]["cell"]
    what = ("The mock wing cell (seed B Fig. 3.10)" if cell == "mock"
            else f"The generated wing {cell}")
    return Section("The cell", [Figure("figures/cell.png",
                                       f"{what}: 15 % scale MuJoCo scene, IRB-120 arms at "
                                       f"their home pose.")])


def benches(tables: list[tuple[str, str]]) -> Section | None:
    """Other benchmarks' tables, as their own text format (``assemblyzoo report --from``)."""
    if not tables:
        return None
    blocks: list[Any] = ["Tables of the other benchmarks found beside this run."]
    for source, text in tables:
        blocks += [f"From {source}:", Pre(text)]
    return Section("Other benchmarks", blocks)


def reproduce(result: dict[str, Any]) -> Section:
    c = result["config"]
    cmd = (f"assemblyzoo run --preset {c.get('preset', 'quick')} --cases {c['cases']} "
           f"--profile {c['profile']} --seed {c['seed']} --cell {c['cell']} --out {c['out']}")
    sizes = (("per_decision_cases", "--per-decision-cases"),
             ("per_decision_train_cases", "--per-decision-train-cases"),
             ("per_decision_rl_steps", "--rl-steps"),
             ("per_decision_expert_iterations", "--expert-iterations"),
             ("per_decision_optimum_cases", "--optimum-cases"),
             ("per_decision_optimum_limit", "--optimum-limit"))
    cmd += "".join(f" {opt} {c[key]:g}" for key, opt in sizes if key in c)
    rows = tuple((k, f"{v:.1f}") for k, v in result["seconds"].items())
    prov = result.get("assemblyzoo") or {}
    made = (f"Made by assemblyzoo {prov.get('version', '?')}"
            + (f" at commit {prov['commit']}." if prov.get("commit") else
               " (not from a git checkout)."))
    return Section("Reproduce", [Pre(cmd), made, Table(("stage", "seconds"), rows),
                                 "Files: results.json (every number here), dataset.parquet "
                                 "(one row per case), figures/*.png."])


#: the frontier section's rows: the named methods (the 32 fixed ones only where Pareto-optimal)
FRONTIER_HEADER = ("method", "efficiency % (95 % CI)", "ms per case (median)",
                   "gap to best bound %", "Pareto")


def frontier(result: dict[str, Any]) -> Section | None:
    """Every leftover method on one quality-time frontier, rungs S and M of the size ladder
    (``bench frontier``, issue 22): a table and a figure per rung."""
    stage = result.get("frontier")
    if not stage:
        return None
    parts: list[Any] = []
    for rung, by_profile in stage["rungs"].items():
        for profile, block in by_profile.items():
            pareto = set(block["pareto"])
            rows = tuple(
                (name, f"{_pct(m['efficiency_mean'])} ± {_pct(m['efficiency_ci95'])}",
                 f"{m['ms_per_case_median']:.1f}", _pct(m["gap_to_bound_mean"]),
                 "yes" if name in pareto else "")
                for name, m in block["methods"].items()
                if not name.startswith("fixed-") or name in pareto)
            opt = block["optimum"]
            parts.append(Table(FRONTIER_HEADER, rows,
                               f"Rung {rung} ({block['robots']} robots, {block['tasks_mean']:.1f}"
                               f" leftover tasks per case), {profile}: {block['cases']} "
                               f"held-out cases; CP-SAT at {opt['limit_s']:g} s proved "
                               f"{100 * opt['proven_fraction']:.0f} % of them."))
        parts.append(Figure(f"figures/frontier_{rung}.png",
                            f"Rung {rung}: efficiency against ms per case (log), every method "
                            "a point, the Pareto front drawn."))
    exps = stage.get("cost_exponents") or {}
    parts.append("Fitted cost exponents (ms per case against leftover tasks): " + ", ".join(
        f"{k} {v:.2f}" if isinstance(v, int | float) else f"{k} –" for k, v in exps.items())
        + ". `assemblyzoo bench frontier` runs the full sizes (README).")
    return Section("Size ladder: every method on one frontier", parts)
