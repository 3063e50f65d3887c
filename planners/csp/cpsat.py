"""Exact minimum-regrasp oracle with OR-Tools CP-SAT (docs/chair-cell.md#cp-sat-oracle; seed A
§IV-C optimality).

Model: one integer variable per CSP variable over its unary-allowed values; one
``add_allowed_assignments`` table per collision constraint (pairwise tables); per CSP
variable an element-constrained grasp label; one keep-boolean per potential transfer,
enforcing that at least one of its alternatives' labels agree (a boolean per alternative);
minimise the number of transfers not kept (regrasps). Wall-clock limits are a CLI matter: the
oracle also takes a deterministic time limit and a fixed worker count for reproducibility.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ortools.sat.python import cp_model

from assemblyzoo.planners.csp.model import CSP


@dataclass(frozen=True, slots=True)
class CpSatResult:
    """``status``: "optimal", "feasible" (limit hit; ``bound`` is the proven lower bound),
    "unsat" or "unknown"."""

    status: str
    regrasps: int | None
    bound: int | None
    assignment: NDArray[np.int64] | None
    wall_seconds: float
    branches: int
    conflicts: int


def cpsat_min_regrasps(csp: CSP, *, time_limit: float | None = 60.0,
                       deterministic_limit: float | None = None, workers: int = 1,
                       seed: int = 0, hint: NDArray[np.int64] | None = None) -> CpSatResult:
    """Solve the minimum-regrasp CSP exactly (or to a proven bound within the limits)."""
    model = cp_model.CpModel()
    xs = []
    for v in range(csp.n_vars):
        vals = np.flatnonzero(csp.unary[v])
        if len(vals) == 0:
            return CpSatResult("unsat", None, None, None, 0.0, 0, 0)
        xs.append(model.new_int_var_from_domain(cp_model.Domain.from_values(vals.tolist()),
                                                f"x{v}"))
    for i, j in csp.edges:
        allowed = csp.allowed(i, j)
        allowed &= csp.unary[i][:, None] & csp.unary[j][None, :]
        pairs = np.argwhere(allowed)
        model.add_allowed_assignments([xs[i], xs[j]], pairs.tolist())
    labels: dict[int, cp_model.IntVar] = {}

    def label(v: int) -> cp_model.IntVar:
        if v not in labels:
            lab = csp.labels[v]
            lv = model.new_int_var(int(lab.min()), int(lab.max()), f"g{v}")
            model.add_element(xs[v], lab.tolist(), lv)
            labels[v] = lv
        return labels[v]

    keeps = []
    for e, t in enumerate(csp.transfers):
        keep = model.new_bool_var(f"keep{e}")
        alts = []
        for k, (x, y) in enumerate(t.alternatives):
            c = model.new_bool_var(f"keep{e}_{k}")
            model.add(label(x) == label(y)).only_enforce_if(c)
            alts.append(c)
        model.add_bool_or(alts).only_enforce_if(keep)
        keeps.append(keep)
    model.minimize(len(keeps) - sum(keeps))
    if hint is not None:
        for v, a in enumerate(np.asarray(hint).tolist()):
            model.add_hint(xs[v], int(a))
    solver = cp_model.CpSolver()
    if time_limit is not None:
        solver.parameters.max_time_in_seconds = float(time_limit)
    if deterministic_limit is not None:
        solver.parameters.max_deterministic_time = float(deterministic_limit)
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = int(seed)
    status = solver.solve(model)
    names = {cp_model.OPTIMAL: "optimal", cp_model.FEASIBLE: "feasible",
             cp_model.INFEASIBLE: "unsat"}
    name = names.get(status, "unknown")
    plan = None
    regrasps = bound = None
    if name in ("optimal", "feasible"):
        plan = np.array([solver.value(x) for x in xs], dtype=np.int64)
        regrasps = int(round(solver.objective_value))
        bound = int(np.ceil(solver.best_objective_bound - 1e-9))
    return CpSatResult(name, regrasps, bound, plan, float(solver.wall_time),
                       int(solver.num_branches), int(solver.num_conflicts))
