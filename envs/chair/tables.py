"""Collision tables of a chair / block task from MuJoCo, cached on disk (seed A §III).

For every operation and every pair of its variables, the (d_i, d_j) table of value pairs whose
robots do not touch (robot-robot contacts only: the static scene and self-collision are each
value's own filter, :mod:`~assemblyzoo.envs.chair.grasps`). Robots are homogeneous, so the
pair is placed on youBots 0 and 1 with the others parked. A bounding-sphere test on every geom
pair skips the value pairs that cannot touch; the rest go through ``mj_collision``.

The whole precompute (values and tables) is cached as ``.npz`` (no pickle) under
``$ASSEMBLYZOO_CACHE`` or ``~/.cache/assemblyzoo/chair_tables``, keyed by a sha256 of the
task, the sampling parameters, the robot and cell MJCF, the source of the modules that
sample and check values, and :data:`CACHE_VERSION`.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs import scene_utils as su
from assemblyzoo.envs.chair import tasks as cg
from assemblyzoo.envs.chair.grasps import (
    SamplingParams,
    VariableValues,
    parked_qpos,
    sample_variable_values,
)
from assemblyzoo.envs.chair.scene import ChairScene, build_chair_scene, set_parts
from assemblyzoo.envs.collision import CollisionQuery
from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.seeding import child_sequences

CACHE_VERSION = "chair-tables-2"  # 2: values exclude self-collisions (issue 17)


def cache_dir() -> Path:
    """Where precomputed tables live: ``$ASSEMBLYZOO_CACHE`` or the user cache dir."""
    root = os.environ.get("ASSEMBLYZOO_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "assemblyzoo"
    return base / "chair_tables"


def cache_key(task: cg.AssemblyTask, params: SamplingParams, n_robots: int) -> str:
    """sha256 of everything the precompute depends on (dataclass reprs are deterministic)."""
    h = hashlib.sha256()
    h.update(CACHE_VERSION.encode())
    h.update(repr(task).encode())
    h.update(repr(params).encode())
    h.update(str(n_robots).encode())
    for rel in ("robots/youbot/youbot.xml", "common/cell.xml"):
        h.update(Path(su.asset_path(rel)).read_bytes())
    from assemblyzoo.envs import collision
    from assemblyzoo.envs.chair import grasps, kinematics, scene

    for module in (kinematics, scene, collision, grasps):  # code that shapes the values
        h.update(Path(str(module.__file__)).read_bytes())
    return h.hexdigest()[:24]


@dataclass(frozen=True, slots=True)
class Precompute:
    """Values per variable and collision tables per (operation-internal) variable pair."""

    values: tuple[VariableValues, ...]
    pairs: tuple[tuple[int, int], ...]  # (i, j), i < j, same operation
    tables: tuple[NDArray[np.bool_], ...]  # (d_i, d_j) True = no robot-robot contact
    seconds: float  # wall-clock seconds of the computation (0 when not recomputed)
    pair_checks: int  # value pairs sent to mj_collision
    key: str
    from_cache: bool


def _robot_spheres(scene: ChairScene, query: CollisionQuery, values: VariableValues
                   ) -> NDArray[np.float64]:
    """(d, G, 4) world centre and bounding radius of robot 0's collision geoms per value."""
    geoms = query.robot_geoms[0]
    qpos = parked_qpos(scene)
    idx = scene.robot_qpos_indices(0)
    out = np.zeros((len(values.configs), len(geoms), 4))
    for a, cfg in enumerate(values.configs):
        qpos[idx] = cfg
        query.set_qpos(qpos)
        out[a, :, :3] = query.data.geom_xpos[geoms]
    out[:, :, 3] = scene.model.geom_rbound[geoms]
    return out


def pair_table(scene: ChairScene, query: CollisionQuery, op_index: int, vi: VariableValues,
               vj: VariableValues, si: NDArray[np.float64], sj: NDArray[np.float64]
               ) -> tuple[NDArray[np.bool_], int]:
    """(d_i, d_j) no-contact table of two variables of one operation, and exact checks run."""
    mujoco.mj_resetDataKeyframe(scene.model, query.data, scene.model.key("home").id)
    set_parts(scene, query.data, op_index)
    di, dj = len(vi.configs), len(vj.configs)
    table = np.ones((di, dj), dtype=bool)
    if di == 0 or dj == 0:
        return table, 0
    # sphere pre-filter: any geom pair whose bounding spheres overlap (per value pair)
    near = np.zeros((di, dj), dtype=bool)
    for g in range(si.shape[1]):
        d = np.linalg.norm(si[:, None, g, None, :3] - sj[None, :, :, :3], axis=-1)
        near |= np.any(d <= si[:, None, g, None, 3] + sj[None, :, :, 3], axis=-1)
    qpos = parked_qpos(scene)
    i0, i1 = scene.robot_qpos_indices(0), scene.robot_qpos_indices(1)
    owner = query.geom_owner
    data, model = query.data, scene.model
    checks = 0
    for a, b in np.argwhere(near):
        qpos[i0] = vi.configs[a]
        qpos[i1] = vj.configs[b]
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        checks += 1
        n = data.ncon
        if n:
            g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
            o1, o2 = owner[g1], owner[g2]
            if np.any(((o1 == 0) & (o2 == 1)) | ((o1 == 1) & (o2 == 0))):
                table[a, b] = False
    return table, checks


def compute_precompute(task: cg.AssemblyTask, params: SamplingParams,
                       progress: bool = False) -> Precompute:
    """Sample every variable's values and build every collision table (no cache)."""
    from assemblyzoo.progress import progress_bar

    t0 = time.perf_counter()
    n_robots = max(2, max(o.n_robots for o in task.operations))
    scene = build_chair_scene(task, n_robots)
    query = CollisionQuery(scene.model, scene.prefixes)
    seqs = child_sequences(params.seed, len(task.operations))
    values: list[VariableValues] = []
    var_op: list[int] = []
    for o, op in enumerate(task.operations):
        rng = np.random.default_rng(seqs[o])
        for a in op.inputs:
            values.append(sample_variable_values(scene, o, a, params, rng, query))
            var_op.append(o)
    spheres = [_robot_spheres(scene, query, v) for v in values]
    pairs, tables, checks = [], [], 0
    todo = [(i, j) for i in range(len(values)) for j in range(i + 1, len(values))
            if var_op[i] == var_op[j]]
    for i, j in progress_bar(todo, enabled=progress, desc=f"{task.name} collision tables"):
        table, n = pair_table(scene, query, var_op[i], values[i], values[j], spheres[i],
                              spheres[j])
        pairs.append((i, j))
        tables.append(table)
        checks += n
    return Precompute(tuple(values), tuple(pairs), tuple(tables),
                      time.perf_counter() - t0, checks, cache_key(task, params, n_robots),
                      False)


def _save(path: Path, pre: Precompute) -> None:
    arrays: dict[str, NDArray] = {
        "seconds": np.array(pre.seconds), "pair_checks": np.array(pre.pair_checks),
        "pairs": np.array(pre.pairs, dtype=np.int64).reshape(-1, 2),
        "ops": np.array([v.op_index for v in pre.values], dtype=np.int64),
        "assemblies": np.array([v.assembly for v in pre.values]),
    }
    for k, v in enumerate(pre.values):
        arrays[f"configs_{k}"], arrays[f"part_{k}"], arrays[f"grasp_{k}"] = (
            v.configs, v.part, v.grasp)
    for k, t in enumerate(pre.tables):
        arrays[f"table_{k}"] = np.packbits(t, axis=1)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **dict[str, Any](arrays))  # Any: numpy's stub types **kw as bool
    os.replace(tmp, path)


def _load(path: Path, key: str) -> Precompute:
    with np.load(path, allow_pickle=False) as f:
        ops, names = f["ops"], f["assemblies"]
        values = tuple(VariableValues(int(ops[k]), str(names[k]), f[f"configs_{k}"],
                                      f[f"part_{k}"], f[f"grasp_{k}"])
                       for k in range(len(ops)))
        pairs = tuple((int(i), int(j)) for i, j in f["pairs"])
        tables = tuple(np.unpackbits(f[f"table_{k}"], axis=1)[:, : len(values[j].configs)]
                       .astype(bool) for k, (_, j) in enumerate(pairs))
        return Precompute(values, pairs, tables, float(f["seconds"]), int(f["pair_checks"]),
                          key, True)


def load_or_compute(task: cg.AssemblyTask, params: SamplingParams, *, use_cache: bool = True,
                    progress: bool = False) -> Precompute:
    """The precompute of ``task`` under ``params``, from the cache when present."""
    n_robots = max(2, max(o.n_robots for o in task.operations))
    key = cache_key(task, params, n_robots)
    path = cache_dir() / f"{task.name}-{key}.npz"
    if use_cache and path.exists():
        return _load(path, key)
    pre = compute_precompute(task, params, progress)
    if use_cache:
        _save(path, pre)
    return pre
