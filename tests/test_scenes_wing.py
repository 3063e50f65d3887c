"""The wing cell scene (seed B §3.4, Fig. 3.10; docs/scenes.md#wing-scene): compile, names, holes,
collisions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from assemblyzoo.envs.collision import CollisionQuery
from assemblyzoo.envs.rendering import mujoco
from assemblyzoo.envs.scene_utils import asset_path
from assemblyzoo.envs.wing import kinematics as kin
from assemblyzoo.envs.wing import scene as ws
from assemblyzoo.envs.wing.geometry import wing_cell

NAMED = ("body", "jnt", "geom", "site", "cam", "light", "mat", "tex", "actuator", "key")


def assert_every_element_named(model: mujoco.MjModel) -> None:
    counts = {"body": model.nbody, "jnt": model.njnt, "geom": model.ngeom, "site": model.nsite,
              "cam": model.ncam, "light": model.nlight, "mat": model.nmat,
              "tex": model.ntex, "actuator": model.nu, "key": model.nkey}
    for kind in NAMED:
        adr = getattr(model, f"name_{kind}adr")
        names = [model.names[a:].split(b"\0", 1)[0].decode() for a in adr]
        if kind == "body":
            names = names[1:]  # the world body
        assert all(names), f"unnamed {kind}"
        assert len(set(names)) == len(names), f"duplicate {kind} names"
        assert len(names) == counts[kind] - (kind == "body")


def step_without_warnings(model: mujoco.MjModel, steps: int = 300) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, steps)
    assert [int(w.number) for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))
    return data


@pytest.fixture(scope="module")
def scene() -> ws.WingScene:
    return ws.build_wing_scene()


@pytest.mark.parametrize("path", ["robots/irb120/irb120.xml", "robots/youbot/youbot.xml"])
def test_robot_assets__compile_step_and_name_everything(path):
    model = mujoco.MjModel.from_xml_path(asset_path(path))
    assert_every_element_named(model)
    step_without_warnings(model)


@pytest.mark.parametrize("coa,rails", [(1, False), (3, False), (1, True)])
def test_wing_scene__compiles_steps_and_names_everything(coa, rails):
    scene = ws.build_wing_scene(coa, rails=rails)
    assert_every_element_named(scene.model)
    data = step_without_warnings(scene.model)
    assert data.ncon == 0  # the home key is collision free
    assert scene.robots == ("r_b1", "r_t1", "r_b2", "r_t2")


def test_wing_scene__building_writes_nothing_into_the_package(tmp_path):
    root = Path(asset_path(""))
    before = sorted((p, p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file())
    ws.build_wing_scene(2, rails=True)
    after = sorted((p, p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file())
    assert before == after


def test_wing_scene__flange_at_design_position_relative_to_each_base(scene):
    model = scene.model
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    for k, name in enumerate(scene.robots):
        local = kin.to_base_frame(data.site(f"{name}/flange").xpos[None], scene.base_pos[k],
                                  float(scene.base_yaw[k]))
        np.testing.assert_allclose(local[0], [0.374, 0.0, 0.630], atol=1e-9)


@pytest.mark.parametrize("coa", [1, 4])
def test_hole_sites__match_the_scheduler_geometry_scaled(coa):
    cell = wing_cell(coa)
    scene = ws.build_wing_scene(coa)
    model = scene.model
    names = [model.site(int(s)).name for s in scene.hole_site]
    assert names == [f"hole_{h:04d}" for h in cell.hole_id]
    pos = scene.hole_positions()
    np.testing.assert_allclose(pos[:, 0], cell.x * 0.3048 * 0.15, atol=1e-12)
    np.testing.assert_allclose(pos[:, 1], cell.y * 0.3048 * 0.15, atol=1e-12)
    assert np.all(pos[:, 2] == ws.SKIN_Z)
    n_hole_sites = sum(model.site(i).name.startswith("hole_") for i in range(model.nsite))
    assert n_hole_sites == cell.n_holes


def test_reach_map__agrees_with_the_reach_disc_except_at_its_rim(scene):
    cell = scene.cell
    reach = ws.cell_reach_map(cell)
    disc = cell.ability()
    assert reach.any(axis=0).all()  # every hole is drilled by someone
    assert not (reach & ~disc).any()  # never beyond the 12.7 ft disc
    bases = np.array([r.base for r in cell.robots])
    for k in range(len(cell.robots)):
        d = np.hypot(cell.x - bases[k, 0], cell.y - bases[k, 1])
        assert np.all(d[disc[k] & ~reach[k]] > 12.4)  # only the rim is lost
    # the middle spar is reachable from both sides (seed B Fig. 3.8)
    middle = np.isin(cell.element, [cell.element_names.index(f"middle_b{k:02d}")
                                    for k in range(1, 15)])
    front_side = reach[[0, 2]].any(axis=0)
    rear_side = reach[[1, 3]].any(axis=0)
    assert (front_side & rear_side & middle).sum() > 0.5 * middle.sum()


def test_arm_targets__drill_tip_stands_over_the_hole(scene):
    cell = scene.cell
    reach = ws.cell_reach_map(cell)
    rng = np.random.default_rng(0)
    picks = [int(rng.choice(np.flatnonzero(reach[k]))) for k in range(4)]
    targets = [(float(cell.x[i]), float(cell.y[i])) for i in picks]
    qpos, reached = ws.arm_targets_qpos(scene, targets, standoff=0.01)
    assert reached.all()
    data = mujoco.MjData(scene.model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(scene.model, data)
    for k, (x, y) in enumerate(targets):
        tip = data.site(f"{scene.robots[k]}/tcp")
        np.testing.assert_allclose(tip.xpos, ws.feet_to_world(np.array([x]), np.array([y]))[0]
                                   + [0.0, 0.0, 0.01], atol=1e-6)
        np.testing.assert_allclose(tip.xmat.reshape(3, 3)[:, 2], [0.0, 0.0, -1.0], atol=1e-9)


def test_rails__shift_the_robot_base_along_the_span():
    scene = ws.build_wing_scene(rails=True)
    model = scene.model
    data = mujoco.MjData(model)
    rail = model.joint("r_b1/rail")
    np.testing.assert_allclose(rail.range, [-ws.RAIL_RANGE, ws.RAIL_RANGE])
    mujoco.mj_kinematics(model, data)
    x0 = data.body("r_b1/base").xpos.copy()
    data.qpos[rail.qposadr[0]] = 0.1
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.body("r_b1/base").xpos - x0, [0.1, 0.0, 0.0], atol=1e-12)


def _mujoco_pairs(model: mujoco.MjModel, qpos: np.ndarray) -> set[frozenset[str]]:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return {frozenset((model.geom(c.geom1).name, model.geom(c.geom2).name))
            for c in data.contact[: data.ncon]}


def test_collision__facing_arms_on_one_hole_touch_and_distant_arms_do_not(scene):
    query = CollisionQuery(scene.model, scene.prefixes)
    cell = scene.cell
    mid = int(np.argmin(np.hypot(cell.x - 7.0, cell.y - float(np.median(cell.y)))))
    same = (float(cell.x[mid]), float(cell.y[mid]))
    touching, ok = ws.arm_targets_qpos(scene, [same, same, None, None])
    assert ok.all()
    assert query.robot_robot_collision(touching)
    contacts = query.contacts(touching)
    assert {frozenset((c.owner1, c.owner2)) for c in contacts} == {frozenset(("r_b1", "r_t1"))}
    assert {frozenset((c.geom1, c.geom2)) for c in contacts} == _mujoco_pairs(scene.model,
                                                                             touching)
    d, _, _ = query.min_distance(0, 1)
    assert d < 0.0
    apart, ok = ws.arm_targets_qpos(scene, [(2.0, 1.0), (8.0, 9.0), (20.0, 1.0), (24.0, 6.0)])
    assert ok.all()
    assert not query.robot_robot_collision(apart)
    assert query.contacts(apart) == []
    assert _mujoco_pairs(scene.model, apart) == set()
    d, ga, gb = query.min_distance(0, 1)
    assert d > 0.05 and ga.startswith("r_b1/") and gb.startswith("r_t1/")


def test_collision__drill_pushed_into_the_wing_touches_the_scene(scene):
    query = CollisionQuery(scene.model, scene.prefixes)
    # the drill body ends 0.02 m above the tip: 0.04 m below the skin it is in the spar
    qpos, ok = ws.arm_targets_qpos(scene, [(4.0, 0.0), None, None, None], standoff=-0.04)
    assert ok.all()
    contacts = query.contacts(qpos)
    assert contacts and all({c.owner1, c.owner2} == {"r_b1", "scene"} for c in contacts)
    assert {frozenset((c.geom1, c.geom2)) for c in contacts} == _mujoco_pairs(scene.model, qpos)
    assert not query.robot_robot_collision(qpos)
