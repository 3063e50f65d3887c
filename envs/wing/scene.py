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

DECISION (seeds silent; docs/scenes.md#wing-scene): a cell other than the mock wing (a custom
or generated wing) gets its own fixture from its holes: each element (rib or spar bay) a web
under its holes' line (``element_web_ends``), the T-frame along the span of its holes. An
element whose holes are holes of the mock wing's element of the same name is drawn as that
element, so the mock wing in any COA keeps its exact model.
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
from assemblyzoo.errors import ScenarioError

FT_TO_M = 0.3048 * 0.15  # full-scale ft -> metres of the 15 % cell
PEDESTAL_HEIGHT = 0.25  # m, top of each robot pedestal
BASE_CLEARANCE = 0.001  # m between pedestal top and robot base (no resting contact)
HOLE_ABOVE_BASE = 0.243  # m, drilled faces above the robot base plane (module DECISION)
SKIN_Z = PEDESTAL_HEIGHT + BASE_CLEARANCE + HOLE_ABOVE_BASE  # world z of every hole
RAIL_RANGE = 5 * 1.5 * 0.0254  # m: seed B §4.3, five 1.5 in increments either side
WEB_DEPTH = 0.035  # m, rib and spar web height below the drilled face
WEB_THICKNESS = 0.004  # m
#: A hole within this distance (ft) of a mock wing hole of the same element name lies on that
#: element (JSON round trips are exact; this only absorbs hand-typed decimals).
MOCK_MATCH_FT = 1e-6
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


def _mock_element_holes() -> dict[str, NDArray[np.float64]]:
    """Per element name of the full mock wing (COA 1), its holes' (x, y) ft, (n, 2)."""
    full = wg.wing_cell(1)
    xy = np.column_stack([full.x, full.y])
    return {name: xy[full.element == k] for k, name in enumerate(full.element_names)}


def _on_mock_element(name: str, xy: NDArray[np.float64],
                     mock: dict[str, NDArray[np.float64]]) -> bool:
    """Whether every hole ``xy`` (n, 2) ft of element ``name`` is a hole of the mock wing's
    element of that name (within ``MOCK_MATCH_FT``): the element is that rib or spar bay."""
    ref = mock.get(name)
    if ref is None or len(xy) == 0:
        return False
    d = np.hypot(xy[:, None, 0] - ref[None, :, 0], xy[:, None, 1] - ref[None, :, 1])
    return bool(np.all(d.min(axis=1) <= MOCK_MATCH_FT))


def element_web_ends(xy: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Plan end points (ft) of the web under an element's holes ``xy`` (n, 2) ft (DECISION,
    docs/scenes.md#wing-scene): the holes' principal line, from half a hole pitch before the
    first hole to half a pitch after the last (the mock wing's ribs and spar bays, exactly up
    to rounding); one hole gives a post of web thickness under it."""
    centre = xy.mean(axis=0)
    if len(xy) == 1:
        return centre, centre
    _, _, vt = np.linalg.svd(xy - centre, full_matrices=False)
    axis = vt[0]
    t = (xy - centre) @ axis
    lo, hi = float(t.min()), float(t.max())
    half_pitch = (hi - lo) / (len(xy) - 1) / 2
    return centre + (lo - half_pitch) * axis, centre + (hi + half_pitch) * axis


def _add_mock_webs(wing: mujoco.MjsBody, present: set[str]) -> None:
    """The mock wing's ribs and spar bays of seed B Fig. 3.8 among ``present`` (by name)."""
    for k in range(1, wg.N_RIBS + 1):
        if f"rib{k:02d}" in present:
            x = wg.rib_x(k) * FT_TO_M
            _web(wing, f"rib{k:02d}", np.array([x, 0.0]),
                 np.array([x, wg.chord_at_rib(k) * FT_TO_M]), "fixture_aluminium")
    for s, frac in (("front", 0.0), ("middle", 0.5), ("rear", 1.0)):
        for k in range(1, wg.N_RIBS):
            if f"{s}_b{k:02d}" not in present:
                continue
            x0, x1 = wg.rib_x(k), wg.rib_x(k + 1)
            a = np.array([x0, frac * float(wg.chord(x0))]) * FT_TO_M
            b = np.array([x1, frac * float(wg.chord(x1))]) * FT_TO_M
            _web(wing, f"{s}_b{k:02d}", a, b, "fixture_aluminium")


def _add_tframe(wing: mujoco.MjsBody, x0: float, x1: float, beam_y: float) -> None:
    """The T-frame of seed B §3.4 (m): two posts on feet and a beam under the webs along x
    from ``x0`` to ``x1`` at ``beam_y``."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    span = x1 - x0
    beam_z = SKIN_Z - WEB_DEPTH - 0.01
    wing.add_geom(name="tframe_beam", type=box, size=[span / 2 + 0.02, 0.01, 0.01],
                  pos=[x0 + span / 2, beam_y, beam_z], material="fixture_dark")
    for i, x in enumerate((x0 + 0.25 * span, x0 + 0.75 * span)):
        wing.add_geom(name=f"tframe_post{i}", type=box, size=[0.012, 0.012, beam_z / 2],
                      pos=[x, beam_y, beam_z / 2], material="fixture_dark")
        wing.add_geom(name=f"tframe_foot{i}", type=box, size=[0.03, 0.18, 0.008],
                      pos=[x, beam_y, 0.008], material="fixture_dark")


def fixture_layout(cell: WingCell) -> tuple[set[str], list[str]]:
    """The elements of ``cell`` that are the mock wing's (drawn as its ribs and spar bays)
    and the others (a web under their holes, ``element_web_ends``), in cell element order.
    Raises ``ScenarioError`` for a hole without an element: the scene has no web for it."""
    names = cell.element_names
    unnamed = [int(h) for h, e in zip(cell.hole_id, cell.element, strict=True) if not names[e]]
    if unnamed:
        raise ScenarioError(f"hole {unnamed[0]} (and {len(unnamed) - 1} more) has no element: "
                            f"the 3D scene draws each rib or spar bay as a web under its "
                            f"element's holes; give every hole an 'element'")
    mock = _mock_element_holes()
    xy = np.column_stack([cell.x, cell.y])
    present = [names[k] for k in sorted(set(cell.element.tolist()))]
    on_mock = {n for n in present
               if _on_mock_element(n, xy[cell.element == names.index(n)], mock)}
    return on_mock, [n for n in present if n not in on_mock]


def _add_wing_fixture(spec: mujoco.MjSpec, cell: WingCell,
                      layout: tuple[set[str], list[str]]) -> NDArray[np.int64]:
    """Ribs, spars, T-frame and one site per hole; returns the hole site names' order.

    ``layout`` is ``fixture_layout(cell)``: elements of the mock wing keep its exact webs
    and, when every element is one, its T-frame (the mock wing's model is the same whatever
    cell object carries it); any other element gets a web under its holes, and the T-frame
    then spans the cell's holes."""
    wing = spec.worldbody.add_body(name="wing")
    on_mock, other = layout
    _add_mock_webs(wing, on_mock)
    names = cell.element_names
    for name in other:
        k = names.index(name)
        a, b = element_web_ends(np.column_stack([cell.x, cell.y])[cell.element == k])
        _web(wing, f"web_{name}", a * FT_TO_M, b * FT_TO_M, "fixture_aluminium")
    if other:
        _add_tframe(wing, float(cell.x.min()) * FT_TO_M, float(cell.x.max()) * FT_TO_M,
                    0.5 * float(cell.y.min() + cell.y.max()) * FT_TO_M)
    else:
        _add_tframe(wing, 0.0, wg.rib_x(wg.N_RIBS) * FT_TO_M,
                    float(wg.chord(wg.rib_x(8))) * FT_TO_M / 2)
    pts = feet_to_world(cell.x, cell.y)
    for hid, p in zip(cell.hole_id.tolist(), pts, strict=True):
        wing.add_site(name=f"hole_{hid:04d}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[0.0025, 0.0025, 0.0005], pos=list(map(float, p)),
                      material="hole_marker", group=HOLE_SITE_GROUP)
    return cell.hole_id


def _camera_frame(cell: WingCell, mock: bool) -> tuple[NDArray[np.float64], float]:
    """The cameras' target (m) and distance scale: the mock wing's, or the cell's holes'
    centre with the view widened for a span longer than the mock wing's."""
    span = wg.rib_x(wg.N_RIBS) * FT_TO_M
    if mock:
        return np.array([span / 2, 0.2, SKIN_Z - 0.05]), 1.0
    x0, x1 = float(cell.x.min()) * FT_TO_M, float(cell.x.max()) * FT_TO_M
    y0, y1 = float(cell.y.min()) * FT_TO_M, float(cell.y.max()) * FT_TO_M
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, SKIN_Z - 0.05])
    return centre, max(1.0, (x1 - x0) / span)


def build_wing_scene(coa: int = 1, rails: bool = False, cell: WingCell | None = None
                     ) -> WingScene:
    """Compile the wing cell of seed B Fig. 3.10 for condition of assembly ``coa``.

    ``rails=True`` mounts every robot on a slide joint ``<robot>/rail`` along the span x of
    ±``RAIL_RANGE`` m (seed B Ch. 4 base mobility). ``cell`` overrides the default cell.
    """
    cell = wg.wing_cell(coa) if cell is None else cell
    spec = su.cell_spec(f"wing_cell_{cell.name}")
    layout = fixture_layout(cell)
    hole_ids = _add_wing_fixture(spec, cell, layout)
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
    centre, scale = _camera_frame(cell, not layout[1])
    su.add_camera(spec, "overview", centre + scale * np.array([-0.55, -1.55, 1.05]), centre,
                  50.0)
    su.add_camera(spec, "top", centre + scale * np.array([0.0, -0.001, 1.9]), centre, 50.0)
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
