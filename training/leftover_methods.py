"""One table of the leftover-stage methods of seed B Ch. 5, each run the same way on a case.

Every method takes a tool-typed leftover case (``envs/wing/spia_case.LeftoverCase``, any rung
of ``envs/wing/ladder.py``) and returns a :class:`MethodResult`: its schedule, the eq. 5.3
efficiency of that schedule (seed B §5.3, ``efficiency_eq_5_3``), its eq. 5.1 makespan, the
wall time it took (this process, one core) and, for CP-SAT, the lower bound and whether it
proved the optimum. The entries (:func:`methods_for`):

- ``baseline``: Table 5.4's baseline, the Ch. 3 leftover scheduler with tool changes
  (``spia_case.baseline_schedule`` on the rung's plan);
- ``fixed-<k>``: SPIA (seed B Alg. 2) with heuristic id k throughout, k = 0..31 (Table 5.2);
- ``sbs``: the single best heuristic of the rung's training cases (seed B §5.4.2,
  ``policies/single_best.SingleBest``; the id comes in the :class:`MethodContext`);
- ``vbs``: the per-case best of the 32 fixed heuristics (§5.4.2's virtual best solver); its
  time is that of all 32 runs;
- ``rollout`` and ``rollout@<N>``: the fortified one-step rollout over SPIA's decisions with
  the SBS as base (``planners/scheduling/rollout.py``), unbounded or with at most N
  base-policy completions;
- ``policy:<stem>``: a learned per-decision policy file (``policies/per_decision.py``);
- ``sb3``: a MaskablePPO model of ``wing_auction_v0`` (an SB3 zip, loaded), playing its
  greedy masked choice at every decision (``training/per_decision_rl.play``); the context
  holds the model under the method's name;
- ``cpsat@<T>s`` and ``cpsat-hinted@<T>s``: the CP-SAT leftover oracle
  (``planners/scheduling/leftover_oracle.leftover_optimum``, one worker) within T s, unhinted
  or hinted with the SBS schedule; the hinted run's time includes the SBS run that makes its
  hint, and it is never worse than that hint (checked on every run, ``CheckFailed``).
  DECISION: the hint is the SBS's timelines, which the oracle keeps with their own times where
  they fit its half-second ticks (they do on rungs S and M), not their task orders alone
  (``orders_of``): those are re-timed as early as separation allows, with the robots'
  conflicts ordered anew, and can come out worse than SPIA's own schedule (rung M, ch5-1,
  held-out case 3 of seed 0: 4633.5 s against the SBS's 3919 s), so the oracle's result could
  be too.

Methods read the case only through the planners' own entry points (no city arrays here), so
one table serves every rung.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.errors import CheckFailed
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.timeline import TASK, Timeline

__all__ = ["KINDS", "LeftoverSchedule", "Method", "MethodContext", "MethodResult", "cpsat_name",
           "method_context", "methods_for", "rollout_name", "run_methods", "schedule_problems"]

#: the kinds of method, in the order :func:`methods_for` lists them
KINDS: tuple[str, ...] = ("baseline", "fixed", "sbs", "vbs", "rollout", "policy", "sb3",
                          "cpsat", "cpsat-hinted")
#: s: a makespan may exceed a bound or a hint by float rounding only
TOLERANCE_S = 1e-6


@dataclass(frozen=True, slots=True)
class LeftoverSchedule:
    """A leftover-stage schedule, shaped like ``SpiaResult`` (``efficiency_eq_5_3`` takes its
    ``makespan`` and ``tool_changes`` as they are)."""

    timelines: tuple[Timeline, ...]  # per robot; task ids index the case's tasks
    makespan: NDArray[np.float64]  # (R,) s from t0, each robot's leftover makespan
    tool_changes: NDArray[np.int64]  # (R,)


@dataclass(frozen=True, slots=True)
class MethodResult:
    """One method on one case."""

    name: str
    efficiency: float  # seed B eq. 5.3 of ``schedule`` (§5.3)
    makespan: float  # s, eq. 5.1: the longest robot's leftover makespan
    ms: float  # wall ms of the method on this case (this process, one core)
    lower_bound: float | None  # s, CP-SAT's bound on the makespan; None for the others
    proven: bool | None  # CP-SAT proved ``makespan`` optimal; None for the others
    schedule: LeftoverSchedule


@dataclass(frozen=True)
class MethodContext:
    """What the methods need beyond the case: the SBS id of the rung's training cases (seed B
    §5.4.2), the rung's nominal plan for the baseline (None: the mock wing's, by COA) and the
    learned policies by method name (``policy:<stem>``; ``sb3`` entries: the loaded model)."""

    sbs: int
    plan: Any = None  # envs/wing/two_stage.NominalPlan | None
    policies: Mapping[str, Any] = field(default_factory=dict)  # name -> PerDecisionPolicy


@dataclass(frozen=True, slots=True)
class Method:
    """One entry of the table: a name, a kind (``KINDS``) and its budget (CP-SAT: s of wall
    clock; rollout: base-policy completions, None unbounded; fixed: None). ``heuristic`` is the
    id of a ``fixed`` entry, ``source`` the file of a ``policy`` entry."""

    name: str
    kind: str
    budget: float | int | None = None
    heuristic: int | None = None
    source: str | None = None

    def run(self, case: Any, context: MethodContext) -> MethodResult:
        """The method on ``case`` (a ``LeftoverCase``), timed with ``time.perf_counter``."""
        runner = _RUNNERS[self.kind]
        t = time.perf_counter()
        schedule, bound, proven = runner(self, case, context)
        ms = 1e3 * (time.perf_counter() - t)
        return MethodResult(self.name, _efficiency(case, schedule),
                            float(schedule.makespan.max()) if len(schedule.makespan) else 0.0,
                            ms, bound, proven, schedule)


def rollout_name(budget: int | None) -> str:
    """``rollout`` (unbounded) or ``rollout@<N>``."""
    return "rollout" if budget is None else f"rollout@{int(budget)}"


def cpsat_name(limit: float, hinted: bool = False) -> str:
    """``cpsat@<T>s`` or ``cpsat-hinted@<T>s`` (T as ``%g``)."""
    return f"cpsat{'-hinted' if hinted else ''}@{float(limit):g}s"


def methods_for(cpsat_limits: Sequence[float] = (), rollout_budgets: Sequence[int] = (),
                policy_files: Sequence[str | Path] = ()) -> list[Method]:
    """The table: baseline, fixed-0..31, sbs, vbs, rollout, rollout@N per budget,
    policy:<stem> per file, cpsat@Ts and cpsat-hinted@Ts per limit. ``ValueError`` for a limit
    <= 0, a budget < 1 or two entries of one name (two files of one stem, a repeated limit)."""
    out = [Method("baseline", "baseline")]
    out += [Method(f"fixed-{k}", "fixed", heuristic=k) for k in range(N_HEURISTICS)]
    out += [Method("sbs", "sbs"), Method("vbs", "vbs"), Method(rollout_name(None), "rollout")]
    for n in rollout_budgets:
        if int(n) != n or n < 1:
            raise ValueError(f"a rollout budget is an integer >= 1 completions, got {n!r}")
        out.append(Method(rollout_name(int(n)), "rollout", int(n)))
    out += [Method(f"policy:{Path(f).stem}", "policy", source=str(f)) for f in policy_files]
    for hinted in (False, True):
        for t in cpsat_limits:
            if not float(t) > 0 or not np.isfinite(t):
                raise ValueError(f"a CP-SAT limit is a number of seconds > 0, got {t!r}")
            out.append(Method(cpsat_name(t, hinted), "cpsat-hinted" if hinted else "cpsat",
                              float(t)))
    names = [m.name for m in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"two methods would be named {', '.join(twice)}: give each limit, "
                         f"budget and policy file stem once")
    return out


def run_methods(case: Any, methods: Sequence[Method], context: MethodContext
                ) -> dict[str, MethodResult]:
    """Every method of ``methods`` on ``case``, in order, by name."""
    return {m.name: m.run(case, context) for m in methods}


def method_context(rung: Any, sbs: int, policies: Mapping[str, Any] | None = None
                   ) -> MethodContext:
    """The context of a rung (``ladder.Rung`` or its name): its Ch. 5 plan for the baseline
    (``large_cell.large_ch5_plan``; None on the mock wing), ``sbs`` and ``policies`` (method
    name -> ``PerDecisionPolicy`` or its document, ``PerDecisionPolicy.to_dict``)."""
    from assemblyzoo.envs.wing.ladder import cell_of
    from assemblyzoo.envs.wing.large_cell import large_ch5_plan
    from assemblyzoo.policies.per_decision_files import policy_from_dict

    r = cell_of(rung)
    plan = None if r.cell is None else large_ch5_plan(r.cell.pairs, r.cell.density)
    loaded = {k: policy_from_dict(v) if isinstance(v, dict) else v
              for k, v in (policies or {}).items()}
    return MethodContext(int(sbs), plan, loaded)


def schedule_problems(case: Any, schedule: LeftoverSchedule) -> list[str]:
    """What is wrong with a method's schedule of ``case`` (empty: nothing): separation
    (``separation_violations`` at the case's threshold, seed B §3.2.2) and coverage (every
    task 0..len(case.cities)-1 drilled exactly once over all robots' TASK intervals)."""
    from assemblyzoo.planners.scheduling.separation import separation_violations

    out = []
    bad = separation_violations(schedule.timelines, case.problem.threshold)
    if bad:
        out.append(f"{bad} pairs of intervals closer than the separation threshold")
    drilled = np.concatenate([t.task[t.kind == TASK] for t in schedule.timelines]
                             ) if schedule.timelines else np.empty(0, np.int64)
    counts = np.bincount(drilled[drilled >= 0], minlength=len(case.cities))
    if len(counts) > len(case.cities) or (drilled < 0).any():
        out.append("task ids outside the case's tasks")
    missed, twice = np.flatnonzero(counts == 0), np.flatnonzero(counts > 1)
    if len(missed):
        out.append(f"{len(missed)} tasks never drilled (first {int(missed[0])})")
    if len(twice):
        out.append(f"{len(twice)} tasks drilled more than once (first {int(twice[0])})")
    return out


# -- the runners: (method, case, context) -> (schedule, lower bound, proven) -------------------

Outcome = tuple[LeftoverSchedule, float | None, bool | None]


def _efficiency(case: Any, schedule: LeftoverSchedule) -> float:
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    return float(efficiency_eq_5_3(case, schedule.makespan, schedule.tool_changes))


def _of(result: Any) -> LeftoverSchedule:
    """A SpiaResult-like result (SPIA, baseline, oracle) as a schedule."""
    return LeftoverSchedule(tuple(result.timelines), np.asarray(result.makespan, np.float64),
                            np.asarray(result.tool_changes, np.int64))


def _spia(case: Any, heuristic: int) -> LeftoverSchedule:
    from assemblyzoo.planners.scheduling.spia import spia

    return _of(spia(case.problem, int(heuristic)))


def _baseline(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    from assemblyzoo.envs.wing.spia_case import baseline_schedule

    return _of(baseline_schedule(case, ctx.plan)), None, None


def _fixed(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    return _spia(case, int(m.heuristic or 0)), None, None


def _sbs(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    return _spia(case, ctx.sbs), None, None


def _vbs(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    """The best eq. 5.3 efficiency of the 32 (ties to the lowest id, as ``np.argmax``)."""
    runs = [_spia(case, k) for k in range(N_HEURISTICS)]
    return runs[int(np.argmax([_efficiency(case, s) for s in runs]))], None, None


def _rollout(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    from assemblyzoo.planners.scheduling.rollout import RolloutParams, rollout

    budget = None if m.budget is None else int(m.budget)
    return _of(rollout(case.problem, RolloutParams(base=ctx.sbs, budget=budget)).result), \
        None, None


def _policy(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    if m.name not in ctx.policies:
        raise KeyError(f"{m.name}: no policy of that name in the context (method_context's "
                       f"policies)")
    return _of(ctx.policies[m.name].play(case.problem)[0]), None, None


def _sb3(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    from assemblyzoo.training.per_decision_rl import play

    if m.name not in ctx.policies:
        raise KeyError(f"{m.name}: no SB3 model of that name in the context")
    return _of(play(ctx.policies[m.name], case)[0]), None, None


def _cpsat(m: Method, case: Any, ctx: MethodContext) -> Outcome:
    from assemblyzoo.planners.scheduling.leftover_oracle import leftover_optimum

    hint: tuple[Timeline, ...] | None = None
    hint_ms = np.inf
    if m.kind == "cpsat-hinted":
        base = _spia(case, ctx.sbs)
        hint, hint_ms = base.timelines, float(base.makespan.max())
    opt = leftover_optimum(case.problem, time_limit=float(m.budget or 0.0), workers=1,
                           hint=hint)
    if float(opt.makespan.max()) > hint_ms + TOLERANCE_S:
        raise CheckFailed(f"{m.name} on case seed {case.seed}: makespan "
                          f"{float(opt.makespan.max()):.3f} s, worse than its SBS hint's "
                          f"{hint_ms:.3f} s (leftover_optimum is never worse than its hint)")
    return _of(opt), float(opt.lower_bound), bool(opt.proven)


_RUNNERS: dict[str, Callable[[Method, Any, MethodContext], Outcome]] = {
    "baseline": _baseline, "fixed": _fixed, "sbs": _sbs, "vbs": _vbs, "rollout": _rollout,
    "policy": _policy, "sb3": _sb3, "cpsat": _cpsat, "cpsat-hinted": _cpsat,
}
