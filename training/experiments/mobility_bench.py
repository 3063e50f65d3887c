"""``assemblyzoo bench mobility``: seed B §4.5 (Figs. 4.4-4.7), base placement and mobility.

Per failure profile ``ch4-k``: N cases (thesis 300) scheduled by the Ch. 3 two-stage method;
the bottom 15 % by efficiency (thesis 45) are re-planned by (ii) the stationary placement
search, (iii) CitySplit without mobility, (iv) CitySplit with the rail robots 2 and 4 mobile,
(v) CitySplit with every robot mobile — one re-optimisation event, as in the thesis' table —
and, for Fig. 4.4's top plot, the same iterated over the next first-to-finish robots
(``*_iterated``). (v) is read two ways (envs/wing/mobility.py): mobile robots starting at the
nominal bases (``citysplit_all``, §4.5.1 as written) and starting at the bases of the
placement search (``citysplit_mobile_preplaced``, §4.4.2's "the same base placement effect").
DECISION: each reading's gain and cases gaining are against (iii) at the nominal bases, as
§4.5.1 counts "the cases where there was a difference between efficiency in (iii) and (v)";
keys without a suffix are the nominal reading, ``*_preplaced`` the pre-placed one, and the
pre-placed reading's part over (ii) alone (moves during execution) is reported beside it.
What limits the first event is decomposed per profile (envs/wing/mobility_limits.py). Cost
balance: eqs. 4.4-4.6 (envs/wing/cost_model.py), for both readings. Times are wall-clock and
reported, never used as budgets.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from assemblyzoo.progress import progress_bar
from assemblyzoo.seeding import child_sequences

METHODS = ("baseline", "placement", "citysplit", "citysplit_one_rail", "citysplit_all",
           "citysplit_iterated", "citysplit_all_iterated", "citysplit_mobile_preplaced")
READINGS = {"": "citysplit_all", "_preplaced": "citysplit_mobile_preplaced"}  # key suffix: method
THESIS = {"citysplit_gain_over_baseline": 0.015, "mobility_gain_over_citysplit": 0.02,
          "cases_gaining_of_45": 12, "mobility_over_placement_all_cases": 0.01}
EPS_NOM_THESIS = 0.985  # Table 3.2, used when ch4-1 is not run


def _profile_run(plan: Any, profile: str, cases: int, bottom: float, rng: np.random.Generator,
                 increments: int, events: int, bar: Any, reach_fn: Any = None
                 ) -> tuple[dict[str, Any], dict]:
    from assemblyzoo.envs.wing import mobility as mob
    from assemblyzoo.envs.wing.failures import sample_failures
    from assemblyzoo.envs.wing.mobility_limits import event_decomposition
    from assemblyzoo.envs.wing.schedule import run_two_stage
    from assemblyzoo.planners.scheduling.base_placement import candidate_offsets
    from assemblyzoo.planners.scheduling.separation import separation_violations

    cell = plan.cell
    failures = [sample_failures(profile, cell.n_robots, rng) for _ in range(cases)]
    base_all = np.array([run_two_stage(plan, f).efficiency for f in failures])
    n_low = max(1, int(round(bottom * cases)))
    low = np.argsort(base_all, kind="stable")[:n_low]
    eff: dict[str, list[float]] = {m: [] for m in METHODS}
    place_s: list[float] = []
    violations = 0
    keep: dict = {}
    limits: dict[str, list[dict]] = {"nominal": [], "preplaced": []}
    offsets = candidate_offsets(increments)
    all_rob = tuple(range(cell.n_robots))
    for i in low:
        state = mob.leftover_state(plan, failures[i], reach_fn=reach_fn)
        t = time.perf_counter()
        p_state, _ = mob.placement_case(plan, failures[i], offsets, reach_fn)
        place_s.append(time.perf_counter() - t)
        runs = {
            "baseline": state, "placement": p_state,
            "citysplit": mob.run_citysplit(state, (), 1, offsets),
            "citysplit_one_rail": mob.run_citysplit(state, mob.ONE_RAIL, 1, offsets),
            "citysplit_all": mob.run_citysplit(state, all_rob, 1, offsets),
            "citysplit_iterated": mob.run_citysplit(state, (), events, offsets),
            "citysplit_all_iterated": mob.run_citysplit(state, all_rob, events, offsets),
            # mobile robots pre-placed by the search (mob.run_mobile_preplaced, reusing it)
            "citysplit_mobile_preplaced": mob.run_citysplit(p_state, all_rob, 1, offsets),
        }
        for reading, start in (("nominal", state), ("preplaced", p_state)):
            d = event_decomposition(start, offsets)
            if d is not None:
                limits[reading].append(d)
        scheds = {m: mob.schedule_of(s, m) for m, s in runs.items()}
        for m, s in scheds.items():
            eff[m].append(s.efficiency)
            violations += int(separation_violations(s.timelines, cell.separation_threshold) > 0)
        gain = scheds["citysplit_all"].efficiency - scheds["citysplit"].efficiency
        if not keep or gain > keep["gain"]:
            keep = {"gain": gain, "case": int(i), "states": runs}
        bar.update()
    e = {m: np.array(v) for m, v in eff.items()}
    row: dict[str, Any] = {m: float(v.mean()) for m, v in e.items()}
    row.update({
        "cases": cases, "bottom_cases": n_low,
        "baseline_all_cases": float(base_all.mean()),
        "cases_gaining_from_one_rail": int((e["citysplit_one_rail"] > e["citysplit"]
                                            + 1e-12).sum()),
        "citysplit_gain_over_baseline": float((e["citysplit"] - e["baseline"]).mean()),
        "cases_citysplit_below_baseline": int((e["citysplit"] < e["baseline"] - 1e-12).sum()),
    })
    for suffix, method in READINGS.items():
        row.update(_reading(e, method, suffix))
    row.update({
        "cases_gaining_over_placement_preplaced": int(
            (e["citysplit_mobile_preplaced"] > e["placement"] + 1e-12).sum()),
        "cases_below_placement_preplaced": int(
            (e["citysplit_mobile_preplaced"] < e["placement"] - 1e-12).sum()),
        "first_event_decomposition": {r: _limits(v) for r, v in limits.items()},
        "placement_search_s_mean": float(np.mean(place_s)),
        "placement_search_s_max": float(np.max(place_s)),
        "schedules_with_separation_violations": violations,
        "bottom_efficiencies": {m: [float(x) for x in v] for m, v in e.items()},
    })
    return row, keep


def _reading(e: dict[str, np.ndarray], method: str, suffix: str) -> dict[str, Any]:
    """Gains of one mobility reading over (iii) CitySplit alone, as seed B §4.5.1 counts them:
    a case gains when (v) differs from (iii); Fig. 4.5's bars are means over those cases."""
    gain = e[method] - e["citysplit"]
    gaining = gain > 1e-12
    on = (lambda v: float(v[gaining].mean())) if gaining.any() else (lambda v: 0.0)
    return {
        f"cases_gaining_from_mobility{suffix}": int(gaining.sum()),
        f"cases_below_citysplit{suffix}": int((gain < -1e-12).sum()),
        f"mobility_gain_on_gaining_cases{suffix}": on(gain),
        f"mobility_gain_over_citysplit{suffix}": float(gain.mean()),
        f"citysplit_gain_on_gaining_cases{suffix}": on(e["citysplit"] - e["baseline"]),
        f"mobility_over_placement_all_cases{suffix}": float((e[method] - e["placement"]).mean()),
        f"gaining_cases{suffix}": {m: float(v[gaining].mean()) if gaining.any() else None
                                   for m, v in e.items()},
    }


def _limits(rows: list[dict]) -> dict[str, Any]:
    """Shares of the longest robot's remaining work at the first event, by the first Alg. 1
    test r_i' fails buying it (mobility_limits.event_decomposition), pooled over the cases."""
    from assemblyzoo.envs.wing.mobility_limits import DECOMPOSITION_KEYS, RELATIONS

    work = {k: float(sum(r[k] for r in rows)) for k in DECOMPOSITION_KEYS}
    total = sum(work.values())
    return {
        "events": len(rows),
        "work_share": {k: v / total if total > 0 else 0.0 for k, v in work.items()},
        "longest_remaining_s_mean": total / len(rows) if rows else 0.0,
        "idle_s_mean": float(np.mean([r["idle_s"] for r in rows])) if rows else 0.0,
        "relation": {k: sum(r["relation"] == k for r in rows) for k in RELATIONS},
    }


def _costs(per: dict[str, Any], eps_nom: float) -> float:
    from assemblyzoo.envs.wing import cost_model as cm

    params = cm.CostParams()
    rail = cm.rail_cost(params.t_m, params)
    for row in per.values():
        for suffix in READINGS:
            n = row[f"cases_gaining_from_mobility{suffix}"]
            gain = row[f"mobility_gain_on_gaining_cases{suffix}"]
            rec = cm.recovered_efficiency_value(params.t_m, 0.0, gain, n, row["cases"], params)
            row[f"recovered_value_usd{suffix}"] = rec
            row[f"recovered_value_usd_bottom_share{suffix}"] = cm.recovered_efficiency_value(
                params.t_m, 0.0, gain, n, row["bottom_cases"], params)
            row[f"rail_pays_for_itself{suffix}"] = cm.rail_is_cost_effective(rec, params.t_m,
                                                                              params)
            row[f"break_even_months{suffix}"] = cm.break_even_months(gain, n / row["cases"],
                                                                     params)
        row["lost_value_usd"] = cm.lost_efficiency_cost(params.t_m, eps_nom, row["baseline"],
                                                        params)
    return rail


@dataclass(frozen=True, slots=True)
class MobilityBenchArgs:
    """The parameters of ``bench mobility`` (its CLI options of the same names)."""

    profiles: tuple[str, ...] = ("ch4-1", "ch4-2", "ch4-3", "ch4-4", "ch4-5")
    cases: int = 300
    seed: int = 0
    coas: tuple[int, ...] = (1,)
    bottom: float = 0.15
    increments: int = 5
    events: int = 3
    plots: str = ""
    reach_map: bool = False


def run_benchmark(args: MobilityBenchArgs, progress: bool = False) -> dict[str, Any]:
    """Run the experiment; JSON-ready result (keys of issue 8)."""
    profiles, cases, seed, coas = list(args.profiles), args.cases, args.seed, list(args.coas)
    bottom, increments, events = args.bottom, args.increments, args.events
    plots, reach_map = args.plots, args.reach_map
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.two_stage import nominal_plan

    if cases < 1:
        raise ValueError(f"--cases must be >= 1, got {cases}")
    t_start = time.perf_counter()
    seqs = child_sequences(seed, len(coas) * len(profiles))
    n_low = max(1, int(round(bottom * cases)))
    bar = progress_bar(total=n_low * len(profiles) * len(coas), enabled=progress, desc="mobility")
    per_coa: dict[str, Any] = {}
    example: dict = {}
    for ci, coa in enumerate(coas):
        plan = nominal_plan(wing_cell(coa))
        reach_fn = None
        if reach_map:
            from assemblyzoo.envs.wing.reach import mujoco_reach_fn

            reach_fn = mujoco_reach_fn(plan.cell)
        per: dict[str, Any] = {}
        for pi, prof in enumerate(profiles):
            rng = np.random.default_rng(seqs[ci * len(profiles) + pi])
            per[prof], keep = _profile_run(plan, prof, cases, bottom, rng, increments, events,
                                           bar, reach_fn)
            if ci == 0 and (not example or keep["gain"] >= example["gain"]):
                example = {**keep, "profile": prof, "plan": plan}
        eps_nom = per["ch4-1"]["baseline_all_cases"] if "ch4-1" in per else EPS_NOM_THESIS
        rail = _costs(per, eps_nom)
        per_coa[str(coa)] = {"per_profile": per, "eps_nom": eps_nom}
    bar.close()
    first = per_coa[str(coas[0])]
    result: dict[str, Any] = {
        "benchmark": "mobility", "profiles": profiles, "cases": cases, "seed": seed,
        "coas": coas, "bottom_share": bottom, "placement_increments": increments,
        "ability": "mujoco reach map" if reach_map else "reach disc",
        "per_profile": first["per_profile"], "eps_nom": first["eps_nom"],
        "rail_cost_usd": rail, "experiment_s": time.perf_counter() - t_start,
        "thesis": THESIS,
        "note": "per_profile.<p>.<method> is the mean efficiency of the bottom cases; "
                "recovered_value_usd is eq. 4.6 with n_cases = all generated cases; keys "
                "ending in _preplaced are the reading with mobile robots starting at the "
                "placement search's bases (method citysplit_mobile_preplaced), gains against "
                "citysplit as for citysplit_all.",
    }
    if len(coas) > 1:
        result["per_coa"] = per_coa
    if plots and example:
        result["example_case"] = {"profile": example["profile"], "case": example["case"],
                                  "mobility_gain": example["gain"]}
        result["plots"] = _plots(result, example, Path(plots))
    return result


def _plots(result: dict[str, Any], example: dict, folder: Path) -> list[str]:
    """Figs. 4.4 (per profile), 4.5, 4.6 and 4.7 (the case of largest mobility gain)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from assemblyzoo.envs.wing import mobility as mob

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    per = result["per_profile"]
    for p, r in per.items():  # Fig. 4.4
        fig, ax = plt.subplots(figsize=(8, 4))
        order = np.argsort(r["bottom_efficiencies"]["baseline"], kind="stable")
        for m in METHODS:
            v = np.array(r["bottom_efficiencies"][m])[order]
            ax.plot(v, "k-" if m == "baseline" else ".-", label=m, lw=1)
        ax.set(xlabel="case (bottom, by baseline)", ylabel="efficiency (eq. 3.4)",
               title=f"Fig. 4.4-like: {p}")
        ax.legend(fontsize=7)
        out.append(str(folder / f"fig4_4_{p}.png"))
        fig.savefig(out[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
    names = list(per)
    fig, ax = plt.subplots(figsize=(8, 4))  # Fig. 4.5, both readings
    w = 0.2
    pos = np.arange(len(names))
    for j, (lab, key, f) in enumerate([
            ("CitySplit", "gaining_cases", lambda g: g["citysplit"] - g["baseline"]),
            ("CitySplit + mobility", "gaining_cases",
             lambda g: g["citysplit_all"] - g["baseline"]),
            ("difference", "gaining_cases", lambda g: g["citysplit_all"] - g["citysplit"]),
            ("difference, pre-placed", "gaining_cases_preplaced",
             lambda g: g["citysplit_mobile_preplaced"] - g["citysplit"])]):
        vals = [f(per[p][key]) if per[p][key]["baseline"] is not None else 0.0 for p in names]
        ax.bar(pos + (j - 1.5) * w, vals, w, label=lab)
    ax.set(xticks=pos, xticklabels=names, ylabel="efficiency gain (gaining cases)",
           title="Fig. 4.5-like")
    ax.legend(fontsize=8)
    out.append(str(folder / "fig4_5.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))  # Fig. 4.6
    ax.bar(pos - 0.2, [per[p]["recovered_value_usd"] / 1e6 for p in names], 0.4,
           label="recovered (4.6)")
    ax.bar(pos + 0.2, [per[p]["recovered_value_usd_preplaced"] / 1e6 for p in names], 0.4,
           label="recovered (4.6), pre-placed")
    ax.axhline(result["rail_cost_usd"] / 1e6, color="r", label="rail cost (4.4)")
    ax.set(xticks=pos, xticklabels=names, ylabel="USD M over 12 months", title="Fig. 4.6-like")
    ax.legend(fontsize=8)
    out.append(str(folder / "fig4_6.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    fig, axes = plt.subplots(2, 1, figsize=(8, 8))  # Fig. 4.7
    plan = example["plan"]
    for ax, key in zip(axes, ("baseline", "citysplit_all"), strict=True):
        state = example["states"][key]
        sched = mob.schedule_of(state, key)
        for k, tl in enumerate(sched.timelines):
            task = tl.task[(tl.kind == 0) & (tl.task >= 100_000)] - 100_000
            c = sched.cities.sites
            ax.scatter(c.x[task], c.y[task], s=12, color=f"C{k}", label=plan.cell.robots[k].name)
            b = state.bases[k]
            ax.add_patch(plt.Circle(b, plan.cell.robots[k].reach, color=f"C{k}", fill=False,
                                    lw=0.8))
            ax.plot(*b, "s", color=f"C{k}")
        ax.set(aspect="equal", xlim=(-6, 34), ylim=(-8, 18),
               title=f"Fig. 4.7-like, {example['profile']} case {example['case']}: {key} "
                     f"(efficiency {sched.efficiency:.2%})")
        ax.legend(fontsize=7, loc="upper right")
    out.append(str(folder / "fig4_7.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def format_table(result: dict[str, Any]) -> str:
    short = {"citysplit_mobile_preplaced": "cs_mob_preplac"}
    lines = [f"Seed B §4.5 mobility benchmark: {result['cases']} cases/profile, bottom "
             f"{result['bottom_share']:.0%}, seed {result['seed']}, COA {result['coas'][0]}",
             f"{'profile':<8}" + "".join(f"{short.get(m, m)[:14]:>15}" for m in METHODS)
             + f"{'gain/n':>8}{'rec. $M':>10}{'pays':>6}{'place s':>9}"]
    for p, r in result["per_profile"].items():
        lines.append(f"{p:<8}" + "".join(f"{r[m]:>15.2%}" for m in METHODS)
                     + f"{r['cases_gaining_from_mobility']:>4}/{r['bottom_cases']:<3}"
                     + f"{r['recovered_value_usd'] / 1e6:>10.2f}"
                     + f"{str(r['rail_pays_for_itself']):>6}"
                     + f"{r['placement_search_s_mean']:>9.2f}")
    lines.append("gains over (iii) CitySplit alone, mean over the bottom cases [on the cases "
                 "gaining] n gaining; thesis CitySplit +1.5 %, mobility +2 % on 12 of 45")
    lines.append(f"{'profile':<8}{'CitySplit':>10}{'mobility, nominal start':>32}"
                 f"{'mobility, pre-placed':>32}{'pre-placed over placement':>28}")
    for p, r in result["per_profile"].items():
        cells = [f"{r['mobility_gain_over_citysplit' + x]:+.2%} "
                 f"[{r['mobility_gain_on_gaining_cases' + x]:+.2%}] "
                 f"{r['cases_gaining_from_mobility' + x]:>3}/{r['bottom_cases']}"
                 for x in READINGS]
        lines.append(f"{p:<8}{r['citysplit_gain_over_baseline']:>+10.2%}"
                     + "".join(f"{c:>32}" for c in cells)
                     + f"{r['mobility_over_placement_all_cases_preplaced']:>+18.2%} "
                     + f"{r['cases_gaining_over_placement_preplaced']:>3}/{r['bottom_cases']}")
    lines.append("first event, longest robot's remaining work by the first Alg. 1 test r_i' "
                 "fails buying it (nominal start | pre-placed)")
    for p, r in result["per_profile"].items():
        parts = []
        for reading in ("nominal", "preplaced"):
            sh = r["first_event_decomposition"][reading]["work_share"]
            parts.append(" ".join(f"{k} {v:.0%}" for k, v in sh.items()))
        lines.append(f"{p:<8}" + " | ".join(parts))
    lines.append(f"rail cost (eq. 4.4, 12 months): ${result['rail_cost_usd'] / 1e6:.2f}M; "
                 f"experiment {result['experiment_s']:.0f} s")
    return "\n".join(lines)
