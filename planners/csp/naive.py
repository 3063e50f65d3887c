"""The naive CSP solution of seed A §IV, and an exhaustive reference for tests.

Naive (seed A §IV): impose transfer constraints on every potential transfer and solve the
connected CSP with backtracking (MRV + FC); on failure remove one transfer (each in turn),
then two, ... The first solution found has the fewest regrasps. DECISION: a potential
transfer with several alternatives (which input carries the assembly) needs one alternative
chosen to be a binary constraint; the naive method enumerates the choices, each a CSP.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.csp.backtracking import backtracking_search
from assemblyzoo.planners.csp.model import (
    CSP,
    BitIndex,
    SearchStats,
    TransferChoice,
    regrasp_count,
)


@dataclass(frozen=True, slots=True)
class NaiveResult:
    """``status``: "optimal" (plan with the fewest regrasps), "unsat", or "budget"."""

    status: str
    assignment: NDArray[np.int64] | None
    regrasps: int | None
    imposed: tuple[TransferChoice, ...]
    stats: SearchStats


def naive_csp(csp: CSP, *, budget: int | None = None, rng: np.random.Generator | None = None
              ) -> NaiveResult:
    """Seed A §IV naive CSP: the full constraint graph first, then fewer transfers.

    ``budget`` caps backtracking assignments over all the CSPs tried. Complete and optimal
    when it finishes (seed A §V-A: the one that exceeded its one-hour limit).
    """
    index = BitIndex(csp)
    stats = SearchStats()
    n_t = len(csp.transfers)
    for removed in range(n_t + 1):
        for dropped in itertools.combinations(range(n_t), removed):
            keep = [e for e in range(n_t) if e not in dropped]
            alts = [range(len(csp.transfers[e].alternatives)) for e in keep]
            for ks in itertools.product(*alts):
                choices = tuple(zip(keep, ks, strict=True))
                left = None if budget is None else budget - stats.assignments
                if left is not None and left <= 0:
                    return NaiveResult("budget", None, None, (), stats)
                res = backtracking_search(csp, rng=rng, budget=left,
                                          index=index.with_transfers(choices))
                stats.add(res.stats)
                if res.solved:
                    plan = res.assignment
                    assert plan is not None
                    return NaiveResult("optimal", plan, regrasp_count(csp, plan), choices,
                                       stats)
                if res.status == "budget":
                    return NaiveResult("budget", None, None, (), stats)
    return NaiveResult("unsat", None, None, (), stats)


def exhaustive_min_regrasps(csp: CSP, max_assignments: int = 200_000
                            ) -> tuple[int | None, NDArray[np.int64] | None]:
    """Reference oracle for tests: (fewest regrasps, a plan) over every assignment, or
    (None, None) when no assignment satisfies the collision constraints."""
    total = int(np.prod([float(d) for d in csp.domain_sizes]))
    if total > max_assignments:
        raise ValueError(f"{total} assignments exceed max_assignments={max_assignments}")
    allowed = {(i, j): csp.allowed(i, j) for i, j in csp.edges}
    best, plan = None, None
    for values in itertools.product(*(range(d) for d in csp.domain_sizes)):
        if not all(csp.unary[v][a] for v, a in enumerate(values)):
            continue
        if not all(t[values[i], values[j]] for (i, j), t in allowed.items()):
            continue
        r = regrasp_count(csp, values)
        if best is None or r < best:
            best, plan = r, np.array(values, dtype=np.int64)
    return best, plan
