"""The summaries, checks and Pareto set of ``bench frontier`` (``frontier_bench.py``): one
(rung, profile) block from its per-case scores, and its printed table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from assemblyzoo.errors import CheckFailed
from assemblyzoo.training.experiments.per_decision_bench import Z95
from assemblyzoo.training.leftover_methods import TOLERANCE_S

CPSAT_KINDS = ("cpsat", "cpsat-hinted")


def pareto_set(points: Mapping[str, tuple[float, float]]) -> list[str]:
    """The names (in ``points`` order) of the (efficiency, ms) points no other point beats:
    B beats A when eff_B >= eff_A and ms_B <= ms_A with one of them strict."""
    out = []
    for a, (ea, ta) in points.items():
        if not any(eb >= ea and tb <= ta and (eb > ea or tb < ta)
                   for b, (eb, tb) in points.items() if b != a):
            out.append(a)
    return out


def check_bounds(where: str, rows: Sequence[Any], methods: Sequence[Any]) -> None:
    """``CheckFailed`` if a method's makespan is below a proven optimum or a lower bound of
    its case, or two proofs of one case disagree: any of them is a bug."""
    cpsat = [m.name for m in methods if m.kind in CPSAT_KINDS]
    for row in rows:
        proofs = {k: row.scores[k].makespan for k in cpsat if row.scores[k].proven}
        if proofs and max(proofs.values()) - min(proofs.values()) > TOLERANCE_S:
            raise CheckFailed(f"{where} case {row.case}: CP-SAT proved different optima "
                              + ", ".join(f"{k} {v:.3f} s" for k, v in proofs.items()))
        floor = [(row.scores[k].lower_bound, f"the lower bound of {k}") for k in cpsat]
        floor += [(v, f"the optimum {k} proved") for k, v in proofs.items()]
        for name, s in row.scores.items():
            for value, what in floor:
                if value is not None and s.makespan < value - TOLERANCE_S:
                    raise CheckFailed(
                        f"{where} case {row.case} (instance {row.seed}): {name}'s makespan "
                        f"{s.makespan:.3f} s is below {what}, {value:.3f} s")


def rung_result(rung: str, profile: str, rows: Sequence[Any], methods: Sequence[Any],
                sbs: Any, seed: int) -> dict[str, Any]:
    """The JSON-ready block of one rung and profile (``frontier_bench`` docstring), after
    :func:`check_bounds`."""
    from assemblyzoo.envs.wing.ladder import RUNGS

    check_bounds(f"rung {rung} {profile}", rows, methods)
    cpsat = [m for m in methods if m.kind in CPSAT_KINDS]
    bounds = [max(float(row.scores[m.name].lower_bound) for m in cpsat) if cpsat else None
              for row in rows]
    block: dict[str, Any] = {}
    for m in methods:
        eff = [row.scores[m.name].efficiency for row in rows]
        ms = [row.scores[m.name].ms for row in rows]
        gaps = [1.0 - b / row.scores[m.name].makespan for row, b in zip(rows, bounds, strict=True)
                if b is not None and row.scores[m.name].makespan > 0]
        n = len(eff)
        block[m.name] = {
            "efficiency_mean": float(np.mean(eff)),
            "efficiency_ci95": Z95 * float(np.std(eff, ddof=1)) / n ** 0.5 if n > 1 else None,
            "ms_per_case_median": float(np.median(ms)),
            "gap_to_bound_mean": float(np.mean(gaps)) if gaps else None}
    longest = max((float(m.budget) for m in cpsat), default=None)
    at_longest = [m.name for m in cpsat if float(m.budget) == longest]
    optimum = {
        "limit_s": longest,
        "proven_fraction": float(np.mean([any(row.scores[k].proven for k in at_longest)
                                          for row in rows])) if cpsat else None,
        "proven_fraction_by_method": {m.name: float(np.mean([bool(row.scores[m.name].proven)
                                                             for row in rows])) for m in cpsat},
        "proven_any_fraction": float(np.mean([any(row.scores[m.name].proven for m in cpsat)
                                              for row in rows])) if cpsat else None,
    }
    pareto = pareto_set({k: (v["efficiency_mean"], v["ms_per_case_median"])
                         for k, v in block.items()})
    return {"robots": RUNGS[rung].robots, "cases": len(rows),
            "tasks_mean": float(np.mean([row.tasks for row in rows])),
            "sbs": sbs.to_dict(), "methods": block, "optimum": optimum, "pareto": pareto,
            "per_case": {"case": [row.case for row in rows],
                         "instance_seed": [row.seed for row in rows],
                         "tasks": [row.tasks for row in rows],
                         "efficiency": {m.name: [row.scores[m.name].efficiency for row in rows]
                                        for m in methods},
                         "ms": {m.name: [row.scores[m.name].ms for row in rows]
                                for m in methods}},
            "seed": seed}


def table_lines(rung: str, profile: str, block: dict[str, Any]) -> list[str]:
    """The printed table of one block: method, efficiency % ± CI, median ms per case, mean gap
    to the best bound, proven share (CP-SAT), ``*`` on the Pareto set."""
    from assemblyzoo.policies.single_best import SingleBest

    opt = block["optimum"]
    head = (f"Rung {rung} ({block['robots']} robots, {block['tasks_mean']:.1f} tasks mean), "
            f"{profile}: {block['cases']} held-out cases of seed {block['seed']}; "
            f"{SingleBest.from_dict(block['sbs']).describe()}")
    lines = [head, f"{'method':<22}{'eff. %':>8}{'± ci':>7}{'ms/case':>11}{'gap %':>8}"
                   f"{'proven':>8}  pareto"]
    by_method = opt["proven_fraction_by_method"]
    for name, m in block["methods"].items():
        ci = m["efficiency_ci95"]
        gap = m["gap_to_bound_mean"]
        proven = by_method.get(name)
        lines.append(f"{name:<22}{100 * m['efficiency_mean']:>8.1f}"
                     + (f"{100 * ci:>7.1f}" if ci is not None else f"{'–':>7}")
                     + f"{m['ms_per_case_median']:>11.1f}"
                     + (f"{100 * gap:>8.1f}" if gap is not None else f"{'–':>8}")
                     + (f"{100 * proven:>7.0f}%" if proven is not None else f"{'':>8}")
                     + ("  *" if name in block["pareto"] else ""))
    if opt["proven_fraction"] is not None:
        lines.append(f"optimum: proven on {100 * opt['proven_fraction']:.0f} % of the cases at "
                     f"{opt['limit_s']:g} s, on {100 * opt['proven_any_fraction']:.0f} % by "
                     f"some CP-SAT run")
    return lines
