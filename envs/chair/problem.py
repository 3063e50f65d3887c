"""The chair cell's grasp-planning CSP (seed A §III, §V-A) and the block tasks (§V-B).

:func:`build_problem` turns an :class:`~assemblyzoo.envs.chair.types.AssemblyTask` into a
:class:`~assemblyzoo.planners.csp.model.CSP`: one variable per input assembly per operation,
values from :mod:`~assemblyzoo.envs.chair.grasps`, collision tables from
:mod:`~assemblyzoo.envs.chair.tables`, one :class:`~assemblyzoo.planners.csp.model.Transfer`
per arrow of seed A Fig. 4a whose alternatives are the input assemblies of the earlier
operation (seed A §II-A). :func:`assign_robots` gives a plan robot identities afterwards.

The chair's geometry, racks and obstacles (which make one side-part regrasp necessary) are
:func:`~assemblyzoo.envs.chair.tasks.chair_task`; the scene that is rendered is the one
that is planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import SamplingParams, VariableValues
from assemblyzoo.envs.chair.tables import Precompute, load_or_compute
from assemblyzoo.planners.csp.model import CSP, Transfer, make_csp, satisfied_transfers


def task_for(name: str) -> cg.AssemblyTask:
    """``chair``, ``stairs-N`` or ``grid-N``: :func:`geometry.task_by_name
    <assemblyzoo.envs.chair.tasks.task_by_name>`."""
    return cg.task_by_name(name)


@dataclass(frozen=True, slots=True)
class GraspProblem:
    """A task, its sampled values and collision tables, and the CSP of seed A §III."""

    task: cg.AssemblyTask
    params: SamplingParams
    values: tuple[VariableValues, ...]  # per CSP variable
    csp: CSP
    precompute_seconds: float
    from_cache: bool
    key: str

    @property
    def grasps_per_part(self) -> int:
        return 4 * self.params.per_edge

    def variable_name(self, v: int) -> str:
        return self.csp.names[v]


def transfers_of(task: cg.AssemblyTask, var_of: dict[tuple[int, str], int]) -> list[Transfer]:
    """One potential transfer per sequential pair o -> o' (seed A §II-A, Fig. 4a arrows)."""
    index = {op.name: k for k, op in enumerate(task.operations)}
    out = []
    for src, dst, assembly in task.transfers():
        o, o2 = index[src], index[dst]
        receiver = var_of[(o2, assembly)]
        alts = tuple((var_of[(o, a)], receiver) for a in task.operations[o].inputs)
        out.append(Transfer(f"{src}->{dst}", alts))
    return out


def problem_from_precompute(task: cg.AssemblyTask, params: SamplingParams,
                            pre: Precompute) -> GraspProblem:
    """Assemble the CSP from a precompute (values + tables)."""
    var_of = {(v.op_index, v.assembly): k for k, v in enumerate(pre.values)}
    g = 4 * params.per_edge
    sizes = [len(v.configs) for v in pre.values]
    empty = [f"{task.operations[v.op_index].name}:{v.assembly}" for v in pre.values
             if len(v.configs) == 0]
    if empty:
        raise ValueError(f"{task.name}: no collision-free grasp for {', '.join(empty)}; "
                         "sample more (SamplingParams.base_tries, per_edge) or move obstacles")
    cons = [(i, j, t) for (i, j), t in zip(pre.pairs, pre.tables, strict=True)]
    names = [f"{task.operations[v.op_index].name}:{v.assembly}" for v in pre.values]
    csp = make_csp(sizes, cons, labels=[v.labels(g) for v in pre.values],
                   groups=[v.op_index for v in pre.values],
                   transfers=transfers_of(task, var_of), names=names)
    return GraspProblem(task, params, pre.values, csp, pre.seconds, pre.from_cache, pre.key)


def build_problem(task: cg.AssemblyTask | str = "chair", params: SamplingParams | None = None,
                  *, use_cache: bool = True, progress: bool = False) -> GraspProblem:
    """The grasp-planning CSP of a task (precompute cached on disk, see tables.py)."""
    task = task_for(task) if isinstance(task, str) else task
    params = SamplingParams() if params is None else params
    pre = load_or_compute(task, params, use_cache=use_cache, progress=progress)
    return problem_from_precompute(task, params, pre)


def execution_order(task: cg.AssemblyTask) -> list[int]:
    """Operations in execution order: each assembly operation right after the grasps of its
    new parts (so a robot holds a part only while it waits for its operation)."""
    index = {op.name: k for k, op in enumerate(task.operations)}
    order: list[int] = []
    for k, op in enumerate(task.operations):
        if len(op.parts) > 1:
            order += [index[f"grasp_{a}"] for a in op.inputs if f"grasp_{a}" in index]
            order.append(k)
    order += [k for k in range(len(task.operations)) if k not in order]
    return order


def assign_robots(problem: GraspProblem, plan: NDArray[np.int64], n_robots: int
                  ) -> NDArray[np.int64]:
    """(n_vars,) robot index of each variable; a kept transfer keeps its robot (seed A §II-A).

    Kept transfers chain variables into tracks (one robot holding one grasp); tracks are
    intervals of :func:`execution_order` and are coloured greedily by start (optimal for
    interval graphs). Raises ValueError when more than ``n_robots`` tracks overlap.
    """
    csp = problem.csp
    succ: dict[int, int] = {}
    for e, k in satisfied_transfers(csp, plan):
        x, y = csp.transfers[e].alternatives[k]
        succ[x] = y
    has_pred = set(succ.values())
    pos = {o: t for t, o in enumerate(execution_order(problem.task))}
    tracks = []
    for v in range(csp.n_vars):
        if v in has_pred:
            continue
        chain = [v]
        while chain[-1] in succ:
            chain.append(succ[chain[-1]])
        ops = [pos[csp.groups[u]] for u in chain]
        tracks.append((min(ops), max(ops), chain))
    tracks.sort(key=lambda t: (t[0], t[2][0]))
    free_at = [-1] * n_robots  # last execution step each robot is busy
    robot = np.full(csp.n_vars, -1, dtype=np.int64)
    for start, end, chain in tracks:
        r = next((r for r in range(n_robots) if free_at[r] < start), None)
        if r is None:
            raise ValueError(f"plan needs more than {n_robots} robots at step {start}")
        free_at[r] = end
        robot[chain] = r
    return robot
