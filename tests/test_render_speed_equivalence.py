"""Issue 17, a faster physical layer: the fast paths give the results of the slow ones.

- ``verify wing``'s minimum arm distance (:class:`ArmDistance`, a numpy bounding-sphere bound
  in front of ``mj_geomDistance``) equals the geom-by-geom loop it replaced
  (``_min_distance_reference``) on random frame sequences, distance, pair and time;
- the cached renderer draws the picture a fresh renderer draws, and is reused across frames.
  (A renderer's first frame and its later ones differ by at most a couple of levels in a few
  pixels on Mesa llvmpipe, so pictures are compared to within 3 levels.)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblyzoo.envs.collision import CollisionQuery
from assemblyzoo.envs.rendering import cached_renderer, make_renderer, mujoco, render_rgb
from assemblyzoo.envs.wing.monitor import ArmDistance, _close_pairs, _min_distance_reference
from assemblyzoo.envs.wing.scene import arm_targets_qpos, build_wing_scene, cell_reach_map


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and int(np.abs(a.astype(int) - b.astype(int)).max()) <= 3


@lru_cache(maxsize=1)
def _wing():
    scene = build_wing_scene()
    query = CollisionQuery(scene.model, scene.prefixes)
    holes = np.column_stack([scene.cell.x, scene.cell.y])
    return scene, query, holes, cell_reach_map(scene.cell)


def _frame_qpos(scene, holes, reach, kind: int, seed: int) -> np.ndarray:
    """A frame: arms at random reachable holes (some parked), at one shared hole (a clash),
    or at random joint angles within their ranges."""
    rng = np.random.default_rng(seed)
    model = scene.model
    if kind == 2:
        qpos = model.qpos0.copy()
        arm = np.flatnonzero(model.jnt_limited.astype(bool))
        lo, hi = model.jnt_range[arm].T
        qpos[model.jnt_qposadr[arm]] = rng.uniform(lo, hi)
        return qpos
    targets: list[tuple[float, float] | None] = []
    for k in range(len(scene.robots)):
        ok = np.flatnonzero(reach[k])
        targets.append(None if rng.random() < 0.2 or not len(ok)
                       else tuple(holes[rng.choice(ok)]))
    if kind == 1:  # two neighbours on one hole they both reach: the arms touch
        both = np.flatnonzero(reach[0] & reach[1])
        if len(both):
            targets[0] = targets[1] = tuple(holes[rng.choice(both)])
    return arm_targets_qpos(scene, targets)[0]


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2**31 - 1)), min_size=1,
                max_size=6),
       st.sampled_from([1.0, 0.3, 0.05]))
def test_arm_distance__fast_update_equals_reference_on_random_frames(frames, distmax):
    scene, query, holes, reach = _wing()
    fast = ArmDistance(query, scene.robots, distmax=distmax)
    best_ref = best_fast = (np.inf, "", 0.0)
    for t, (kind, seed) in enumerate(frames):
        query.set_qpos(_frame_qpos(scene, holes, reach, kind, seed))
        best_ref = _min_distance_reference(query, scene.robots, float(t), best_ref, distmax)
        best_fast = fast.update(float(t), best_fast)
        assert best_fast == best_ref


def test_arm_distance__bounds_never_exceed_the_geom_distances():
    scene, query, holes, reach = _wing()
    fast = ArmDistance(query, scene.robots)
    for seed in range(5):
        query.set_qpos(_frame_qpos(scene, holes, reach, seed % 3, seed))
        lower = fast.bounds(query.data.geom_xpos)
        for i, j in zip(*np.nonzero(fast.pair_of >= 0), strict=True):
            d = mujoco.mj_geomDistance(scene.model, query.data, int(fast.geoms[i]),
                                       int(fast.geoms[j]), 10.0, None)
            assert lower[i, j] <= d + 1e-9
        for cut in (0.001, 0.15, 1.0):  # the compiled pass picks the pairs numpy's bound does
            n = _close_pairs(query.data.geom_xpos, fast._g1, fast._g2, fast._rsum, cut,
                             fast._out)
            mask = (lower < cut) & (fast.pair_of >= 0)
            assert n == int(mask.sum())
            assert np.array_equal(fast._out[:n], np.flatnonzero(mask[fast.pair_of >= 0]))


def test_cached_renderer__is_reused_and_draws_what_a_fresh_renderer_draws():
    scene = _wing()[0]
    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    first = render_rgb(model, data, "overview")
    assert cached_renderer(model) is cached_renderer(model)
    assert first.shape == (480, 640, 3)
    fresh = make_renderer(model)
    try:
        expected = render_rgb(model, data, "overview", renderer=fresh)
    finally:
        fresh.close()
    assert _close(first, expected)
    assert _close(render_rgb(model, data, "overview"), first)
    small = render_rgb(model, data, "overview", 320, 240)
    assert small.shape == (240, 320, 3)
    assert cached_renderer(model, 320, 240) is cached_renderer(model, 320, 240)


@pytest.mark.parametrize("name", ["wing_auction_v0", "chair_assembly_v0"])
def test_env_rgb_array__frames_are_640x480_and_repeatable(name):
    import importlib

    env = importlib.import_module(f"assemblyzoo.envs.{name}").env(render_mode="rgb_array")
    env.reset(seed=1)
    a, b = env.render(), env.render()
    env.close()
    assert a.shape == (480, 640, 3) and a.dtype == np.uint8
    assert _close(a, b) and a.std() > 1.0


def test_frame_targets__equal_the_per_frame_reader_and_ik():
    """``verify wing``'s frames (issue 17): targets by searchsorted and one batched IK per
    robot give every frame the qpos of ``targets_at`` + ``arm_targets_qpos``, bit for bit."""
    from assemblyzoo.envs.wing.monitor import FrameTargets, check_times, explicit_schedule
    from assemblyzoo.envs.wing.viewer import scene_for_schedule, targets_at
    from tests.test_verify import SAFE, synthetic_schedule

    plans = {k: v + [(x + 0.5, y) for x, y in v] for k, v in SAFE.items()}
    doc, _ = explicit_schedule(synthetic_schedule(plans, repair={"r_t1": 2}))
    scene = scene_for_schedule(doc)
    times = np.concatenate([check_times(doc, 0), [-1.0, 1e6]])  # before and after the end
    frames = FrameTargets(doc, scene, times, 0.005)
    for i, t in enumerate(times):
        q_ref, ok_ref = arm_targets_qpos(scene, targets_at(doc, scene.robots, float(t)), 0.005)
        q, ok = frames.qpos(i)
        assert np.array_equal(q, q_ref) and np.array_equal(ok, ok_ref)


def test_drill_ik__a_batch_solves_each_row_as_a_single_call_does():
    from assemblyzoo.envs.wing import kinematics as kin
    from assemblyzoo.envs.wing.geometry import wing_cell
    from assemblyzoo.envs.wing.scene import feet_to_world

    scene, cell = build_wing_scene(1), wing_cell(1)
    idx = np.random.default_rng(0).choice(cell.n_holes, 120)
    holes = feet_to_world(cell.x[idx], cell.y[idx])
    for k in range(4):
        args = (scene.base_pos[k].copy(), float(scene.base_yaw[k]), 0.005)
        batch, ok = kin.drill_ik(holes, *args)
        assert ok.any() and not ok.all()
        for j in range(len(idx)):
            one, ok1 = kin.drill_ik(holes[j:j + 1], *args)
            assert ok1[0] == ok[j] and (not ok[j] or np.array_equal(one[0], batch[j]))
