"""The 15 % scale wing cell of seed B §3.4 (Figs. 3.8, 3.10) as a MuJoCo scene
(docs/scenes.md#wing-scene).

Four IRB-120s on pedestals around the mock wing, which stands on an aluminium T-frame; every
hole of :func:`assemblyzoo.envs.wing.geometry.wing_cell` is a site ``hole_NNNN`` (the hole id),
so the scene and the schedulers share one geometry. Full-scale feet map to metres by
``FT_TO_M`` = 0.3048 x 0.15.

DECISION (seeds silent): the drilled faces (rib and spar caps) lie ``HOLE_ABOVE_BASE`` =
0.243 m above the robot base plane, so that with the drill normal to the skin (pointing down)
the wrist centre is 0.11 m above the shoulder: the nearest holes (3 ft = 0.137 m in front of a
base) stay inside joint 3's range, and the farthest reach is 0.5695 m (12.46 ft) instead of the
0.58 m (12.7 ft) of the planar disc. The reach map quantifies the difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs import scene_utils as su
from assemblyzoo.envs.collision import assign_collision_bitmasks
from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.envs.wing import geometry as wg
from assemblyzoo.envs.wing import kinematics as kin
from assemblyzoo.envs.wing.types import WingCell

FT_TO_M = 0.3048 * 0.15  # full-scale ft -> metres of the 15 % cell
PEDESTAL_HEIGHT = 0.25  # m, top of each robot pedestal
BASE_CLEARANCE = 0.001  # m between pedestal top and robot base (no resting contact)
HOLE_ABOVE_BASE = 0.243  # m, drilled faces above the robot base plane (module DECISION)
SKIN_Z = PEDESTAL_HEIGHT + BASE_CLEARANCE + HOLE_ABOVE_BASE  # world z of every hole
RAIL_RANGE = 5 * 1.5 * 0.0254  # m: seed B §4.3, five 1.5 in increments either side
WEB_DEPTH = 0.035  # m, rib and spar web height below the drilled face
WEB_THICKNESS = 0.004  # m
#: Hole sites live in site group 4, hidden by default: drawing 2153 markers costs a software
#: (Mesa) renderer seconds per frame. ``viewer.render(show_holes=True)`` shows them.
HOLE_SITE_GROUP = 4
#: Arm configuration of a robot pulled out of the cell (repair, idle): folded back.
PARK_Q = np.array([0.0, -0.9, 0.9, 0.0, np.pi / 2, 0.0])


@dataclass(frozen=True, slots=True)
class WingScene:
    """A compiled wing cell: model, robot names (seed B order), bases, hole sites."""

    model: mujoco.MjModel
    cell: WingCell
    robots: tuple[str, ...]
    base_pos: NDArray[np.float64]  # (R, 3) m, world position of each robot base at rail 0
    base_yaw: NDArray[np.float64]  # (R,) rad
    hole_site: NDArray[np.int64]  # (n_holes,) site id of each cell hole, in cell order
    rails: bool

    @property
    def prefixes(self) -> tuple[str, ...]:
        return tuple(f"{r}/" for r in self.robots)

    def arm_qpos_indices(self, k: int) -> NDArray[np.int64]:
        """qpos addresses of robot ``k``'s six arm joints."""
        return su.joint_qpos_indices(self.model, f"{self.robots[k]}/joint")

    def hole_positions(self) -> NDArray[np.float64]:
        """(n_holes, 3) world positions (m) of the hole sites, in cell order."""
        return self.model.site_pos[self.hole_site].copy()


def feet_to_world(x_ft: NDArray[np.float64], y_ft: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) world points (m) on the drilled faces for full-scale (x, y) in ft."""
    x = np.asarray(x_ft, dtype=np.float64) * FT_TO_M
    y = np.asarray(y_ft, dtype=np.float64) * FT_TO_M
    return np.stack([x, y, np.full_like(x, SKIN_Z)], axis=-1)


def robot_bases(cell: WingCell) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World base positions (R, 3) m and yaws (R,) rad: each robot faces the wing."""
    xy = np.array([r.base for r in cell.robots], dtype=np.float64) * FT_TO_M
    pos = np.column_stack([xy, np.full(len(xy), PEDESTAL_HEIGHT + BASE_CLEARANCE)])
    yaw = np.array([np.pi / 2 if r.side == "bottom" else -np.pi / 2 for r in cell.robots])
    return pos, yaw


def _web(body: mujoco.MjsBody, name: str, a: NDArray[np.float64], b: NDArray[np.float64],
         material: str) -> None:
    """A vertical web (rib or spar) from plan point ``a`` to ``b`` (m), top at SKIN_Z."""
    mid = (a + b) / 2.0
    length = float(np.hypot(*(b - a)))
    yaw = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, material=material,
                  size=[length / 2 + WEB_THICKNESS / 2, WEB_THICKNESS / 2, WEB_DEPTH / 2],
                  pos=[float(mid[0]), float(mid[1]), SKIN_Z - WEB_DEPTH / 2],
                  quat=su.yaw_quat(yaw))


def _add_wing_fixture(spec: mujoco.MjSpec, cell: WingCell) -> NDArray[np.int64]:
    """Ribs, spars, T-frame and one site per hole; returns the hole site names' order."""
    wing = spec.worldbody.add_body(name="wing")
    box = mujoco.mjtGeom.mjGEOM_BOX
    present = set(cell.element[:].tolist())
    names = cell.element_names
    for k in range(1, wg.N_RIBS + 1):
        if names.index(f"rib{k:02d}") in present:
            x = wg.rib_x(k) * FT_TO_M
            _web(wing, f"rib{k:02d}", np.array([x, 0.0]),
                 np.array([x, wg.chord_at_rib(k) * FT_TO_M]), "fixture_aluminium")
    for s, frac in (("front", 0.0), ("middle", 0.5), ("rear", 1.0)):
        for k in range(1, wg.N_RIBS):
            if names.index(f"{s}_b{k:02d}") not in present:
                continue
            x0, x1 = wg.rib_x(k), wg.rib_x(k + 1)
            a = np.array([x0, frac * float(wg.chord(x0))]) * FT_TO_M
            b = np.array([x1, frac * float(wg.chord(x1))]) * FT_TO_M
            _web(wing, f"{s}_b{k:02d}", a, b, "fixture_aluminium")
    # T-frame (seed B §3.4): two posts on feet and a beam under the ribs.
    span = wg.rib_x(wg.N_RIBS) * FT_TO_M
    beam_y = float(wg.chord(wg.rib_x(8))) * FT_TO_M / 2
    beam_z = SKIN_Z - WEB_DEPTH - 0.01
    wing.add_geom(name="tframe_beam", type=box, size=[span / 2 + 0.02, 0.01, 0.01],
                  pos=[span / 2, beam_y, beam_z], material="fixture_dark")
    for i, x in enumerate((0.25 * span, 0.75 * span)):
        wing.add_geom(name=f"tframe_post{i}", type=box, size=[0.012, 0.012, beam_z / 2],
                      pos=[x, beam_y, beam_z / 2], material="fixture_dark")
        wing.add_geom(name=f"tframe_foot{i}", type=box, size=[0.03, 0.18, 0.008],
                      pos=[x, beam_y, 0.008], material="fixture_dark")
    pts = feet_to_world(cell.x, cell.y)
    for hid, p in zip(cell.hole_id.tolist(), pts, strict=True):
        wing.add_site(name=f"hole_{hid:04d}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[0.0025, 0.0025, 0.0005], pos=list(map(float, p)),
                      material="hole_marker", group=HOLE_SITE_GROUP)
    return cell.hole_id


def build_wing_scene(coa: int = 1, rails: bool = False, cell: WingCell | None = None
                     ) -> WingScene:
    """Compile the wing cell of seed B Fig. 3.10 for condition of assembly ``coa``.

    ``rails=True`` mounts every robot on a slide joint ``<robot>/rail`` along the span x of
    ±``RAIL_RANGE`` m (seed B Ch. 4 base mobility). ``cell`` overrides the default cell.
    """
    cell = wg.wing_cell(coa) if cell is None else cell
    spec = su.cell_spec(f"wing_cell_{cell.name}")
    hole_ids = _add_wing_fixture(spec, cell)
    pos, yaw = robot_bases(cell)
    names = tuple(r.name for r in cell.robots)
    for k, name in enumerate(names):
        ped = pos[k].copy()
        length = 0.09 + (RAIL_RANGE if rails else 0.0)
        spec.worldbody.add_geom(name=f"{name}/pedestal", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[length, 0.09, PEDESTAL_HEIGHT / 2],
                                pos=[float(ped[0]), float(ped[1]), PEDESTAL_HEIGHT / 2],
                                material="fixture_dark")
        su.attach_robot(spec, "irb120", f"{name}/", pos[k], float(yaw[k]),
                        rail_axis=np.array([1.0, 0.0, 0.0]) if rails else None,
                        rail_range=RAIL_RANGE)
    # Pedestals are scene geoms: their names must not match a robot prefix.
    for g in spec.geoms:
        if g.name.endswith("/pedestal"):
            g.name = "pedestal_" + g.name.split("/")[0]
    assign_collision_bitmasks(spec, [f"{n}/" for n in names])
    span = wg.rib_x(wg.N_RIBS) * FT_TO_M
    centre = np.array([span / 2, 0.2, SKIN_Z - 0.05])
    su.add_camera(spec, "overview", centre + np.array([-0.55, -1.55, 1.05]), centre, 50.0)
    su.add_camera(spec, "top", centre + np.array([0.0, -0.001, 1.9]), centre, 50.0)
    # The asset's home (drill down in front) makes facing arms touch: the cell parks them.
    park = {f"{n}/joint{i + 1}": float(v) for n in names for i, v in enumerate(PARK_Q)}
    model = su.finish_home_key(spec, park)
    site_ids = np.array([model.site(f"hole_{h:04d}").id for h in hole_ids.tolist()],
                        dtype=np.int64)
    return WingScene(model=model, cell=cell, robots=names, base_pos=pos, base_yaw=yaw,
                     hole_site=site_ids, rails=rails)


def cell_reach_map(cell: WingCell, rail_offsets: NDArray[np.float64] | None = None
                   ) -> NDArray[np.bool_]:
    """(R, n_holes) reach map of seed B §3.4: robot k drills hole j with the drill down.

    ``rail_offsets`` (R,) shifts each base along x (m, seed B Ch. 4). Compare with
    ``cell.ability()``, the planar reach disc of docs/wing-cell.md#robots.
    """
    pos, yaw = robot_bases(cell)
    if rail_offsets is not None:
        pos = pos.copy()
        pos[:, 0] += np.asarray(rail_offsets, dtype=np.float64)
    return kin.reach_map(feet_to_world(cell.x, cell.y), pos, yaw)


def arm_targets_qpos(scene: WingScene, targets_ft: list[tuple[float, float] | None],
                     standoff: float = 0.005, qpos: NDArray[np.float64] | None = None
                     ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Full-model qpos with each arm's drill tip ``standoff`` m above its target (ft) or parked.

    ``targets_ft[k]`` is robot k's (x, y) in full-scale ft, or ``None`` for a pulled-out robot.
    Returns (qpos (nq,), reached (R,)); an unreachable target parks the arm and reports False.
    """
    out = scene.model.key("home").qpos.copy() if qpos is None else np.array(qpos, copy=True)
    reached = np.ones(len(scene.robots), dtype=bool)
    for k, target in enumerate(targets_ft):
        q = PARK_Q
        if target is not None:
            hole = feet_to_world(np.array([target[0]]), np.array([target[1]]))
            base = scene.base_pos[k].copy()
            if scene.rails:
                base[0] += out[scene.model.joint(f"{scene.robots[k]}/rail").qposadr[0]]
            sol, ok = kin.drill_ik(hole, base, float(scene.base_yaw[k]), standoff)
            reached[k] = bool(ok[0])
            if ok[0]:
                q = sol[0]
        out[scene.arm_qpos_indices(k)] = q
    return out, reached
