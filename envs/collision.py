"""Robot-robot and robot-scene collision queries for given configurations
(docs/scenes.md#collision-queries).

Seed A §II needs "robot bodies must not intersect" for every pair of configurations in an
operation; seed B Appendix A monitors the minimum distance between arms. Both cells assign
contype / conaffinity bitmasks with :func:`assign_collision_bitmasks`:

- robot ``i`` collision geoms: contype = bit ``i + 2``; conaffinity = every other robot's bit,
  the scene bit and (except geoms listed as on-floor, e.g. a mobile base) the floor bit, and
  with ``self_collide`` its own bit too;
- static scene geoms (fixtures, parts, obstacles): contype = scene bit, conaffinity = 0;
- the floor: contype = floor bit, conaffinity = 0.

Scene geoms never collide with each other. Pairs a caller knows to be in contact (a gripper on
its grasped part) are passed as ``ignore``.

Self-collision (a robot's links against its own links). With ``self_collide`` (the chair /
block cells) ``mj_collision`` reports them like any other contact (:attr:`Contact.
self_contact`); without it (the wing cell) the bitmasks hide them. :func:`self_collision_pairs`
lists the same pairs independently of the bitmasks (:meth:`CollisionQuery.self_contacts`, the
plan checker). MuJoCo's defaults, which both follow, exclude:

- geoms of one body, and of bodies welded together (no joint between them: youBot
  ``arm_link_0`` is part of ``base_link``) -- one rigid body cannot hit itself;
- parent-child bodies, welded bodies counting as one (``mjDSBL_FILTERPARENT`` is off by
  default): adjacent links share a joint and overlap there by construction. youBot:
  base-link_1 (through the welded link_0), link_1-link_2, link_2-link_3, link_3-link_4,
  link_4-link_5 (palm), link_5-finger_left, link_5-finger_right;
- ``<exclude>`` body pairs of the asset (youBot ``base_link``-``arm_link_1``, also parent-child).

Every other pair of collision geoms is checked: for the youBot 21 of its 28 pairs (base against
link_2..5 and the fingers, link_1 against link_3..5 and the fingers, link_2 against link_4, 5
and the fingers, link_3 against link_5 and the fingers, link_4 against the fingers, finger
against finger).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.rendering import mujoco

SCENE_BIT = 1 << 0
FLOOR_BIT = 1 << 1
MAX_ROBOTS = 28


def robot_bit(i: int) -> int:
    """The contype bit of robot ``i`` (0-based)."""
    if not 0 <= i < MAX_ROBOTS:
        raise ValueError(f"robot index must be in [0, {MAX_ROBOTS}), got {i}")
    return 1 << (i + 2)


def _is_collision_geom(geom: mujoco.MjsGeom) -> bool:
    return geom.contype != 0 or geom.conaffinity != 0


def assign_collision_bitmasks(spec: mujoco.MjSpec, robot_prefixes: Sequence[str],
                              floor_geoms: Iterable[str] = ("floor",),
                              on_floor_suffixes: Iterable[str] = (),
                              self_collide: bool = False) -> None:
    """Set the bitmasks of every collidable geom of ``spec`` in place (see module docstring).

    A geom belongs to robot ``i`` when its name starts with ``robot_prefixes[i]``; geoms whose
    name ends with one of ``on_floor_suffixes`` (a mobile base) do not collide with the floor;
    ``self_collide`` lets a robot's non-adjacent links collide with each other.
    """
    all_robots = 0
    for i in range(len(robot_prefixes)):
        all_robots |= robot_bit(i)
    floor = set(floor_geoms)
    suffixes = tuple(on_floor_suffixes)
    for geom in spec.geoms:
        if not _is_collision_geom(geom):
            continue
        owner = next((i for i, p in enumerate(robot_prefixes) if geom.name.startswith(p)), None)
        if geom.name in floor:
            geom.contype, geom.conaffinity = FLOOR_BIT, 0
        elif owner is None:
            geom.contype, geom.conaffinity = SCENE_BIT, 0
        else:
            affinity = (all_robots & ~robot_bit(owner)) | SCENE_BIT
            if self_collide:
                affinity |= robot_bit(owner)
            if not (suffixes and geom.name.endswith(suffixes)):
                affinity |= FLOOR_BIT
            geom.contype, geom.conaffinity = robot_bit(owner), affinity


@dataclass(frozen=True, slots=True)
class Contact:
    """One contact: geom names, the robot (or ``"scene"``) owning each side, distance (m)."""

    geom1: str
    geom2: str
    owner1: str
    owner2: str
    dist: float  # signed distance, <= 0 when touching or penetrating

    @property
    def robot_robot(self) -> bool:
        """Two different robots touch."""
        return "scene" not in (self.owner1, self.owner2) and self.owner1 != self.owner2

    @property
    def self_contact(self) -> bool:
        """A robot touches itself (two non-adjacent links)."""
        return self.owner1 == self.owner2 != "scene"


def _body_pair_excluded(model: mujoco.MjModel, b1: int, b2: int) -> bool:
    """Does MuJoCo skip contacts between bodies ``b1``, ``b2`` by default (module docstring)?"""
    w1, w2 = int(model.body_weldid[b1]), int(model.body_weldid[b2])
    if w1 == w2:
        return True
    filter_parent = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    if filter_parent and w1 and w2:
        p1 = int(model.body_weldid[model.body_parentid[w1]])
        p2 = int(model.body_weldid[model.body_parentid[w2]])
        if p1 == w2 or p2 == w1:
            return True
    sigs = set(model.exclude_signature.tolist())
    return ((b1 << 16) + b2) in sigs or ((b2 << 16) + b1) in sigs


def self_collision_pairs(model: mujoco.MjModel, prefix: str) -> NDArray[np.int64]:
    """(P, 2) geom pairs of the robot named ``prefix`` that may collide with each other.

    Collision geoms (contype or conaffinity non-zero) whose bodies MuJoCo does not exclude by
    default (same or welded body, parent-child, ``<exclude>``), whatever the bitmasks say.
    """
    geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith(prefix)
             and (model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0)]
    pairs = [(g1, g2) for i, g1 in enumerate(geoms) for g2 in geoms[i + 1:]
             if not _body_pair_excluded(model, int(model.geom_bodyid[g1]),
                                        int(model.geom_bodyid[g2]))]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def penetrating_pairs(model: mujoco.MjModel, data: mujoco.MjData, pairs: NDArray[np.int64],
                      distmax: float = 0.01) -> list[tuple[int, int, float]]:
    """(geom1, geom2, signed distance) of the ``pairs`` that touch in ``data``'s current
    geom poses (after ``mj_kinematics``), by ``mj_geomDistance``."""
    out = []
    for g1, g2 in pairs:
        d = mujoco.mj_geomDistance(model, data, int(g1), int(g2), distmax, None)
        if d <= 0.0:
            out.append((int(g1), int(g2), float(d)))
    return out


class CollisionQuery:
    """Collision and distance queries on a compiled cell model, for given joint positions.

    ``robots`` are the name prefixes of the robots (``"r_b1/"``, ``"youbot_0/"``); the query
    owns one scratch ``MjData`` (:attr:`data`) and never aliases the caller's arrays.

    :meth:`robot_robot_collision` (issue 17, the fast path) runs on a second, private
    ``MjData`` with two private copies of the model: one for ``mj_kinematics`` with sleeping
    enabled, which skips the static bodies (their geom and site poses, e.g. the wing cell's
    2153 hole sites, are computed once, the robots' static mounts included), and one for
    ``mj_collision`` in which only geoms of different robots can pair (scene and floor geoms
    have zero bitmasks; same-robot pairs are masked out when that leaves every cross-robot
    pair as it is). The robot geom poses, and hence the robot-robot contacts, are those of
    the full model bit for bit (checked when they are built, on the first call; otherwise the
    full model is used). They are copies: changes to ``model`` after that first call are not
    seen by this method. :attr:`data` then gets the queried ``qpos``; its kinematics and
    contacts are brought up to date the next time it is read, so it looks as if the full
    model had been queried.
    """

    def __init__(self, model: mujoco.MjModel, robots: Sequence[str]) -> None:
        self.model = model
        self.robots = tuple(robots)
        self._data = mujoco.MjData(model)
        self._stale = False  # robot_robot_collision ran: _data is to be brought up to date
        names = [model.geom(g).name for g in range(model.ngeom)]
        self.geom_names = tuple(names)
        owner = np.full(model.ngeom, -1, dtype=np.int64)
        for i, p in enumerate(self.robots):
            for g, n in enumerate(names):
                if n.startswith(p):
                    owner[g] = i
        self.geom_owner = owner  # (ngeom,) robot index or -1 for the scene
        collidable = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        self.robot_geoms = tuple(np.flatnonzero(collidable & (owner == i))
                                 for i in range(len(self.robots)))
        self.self_pairs = tuple(self_collision_pairs(model, p) for p in self.robots)
        # private models and data of robot_robot_collision, built on its first call
        self._rr: tuple[mujoco.MjModel, mujoco.MjModel, mujoco.MjData, bool] | None = None
        self._rr_built = False

    @property
    def data(self) -> mujoco.MjData:
        """The scratch ``MjData`` (geom poses and contacts of the last query)."""
        if self._stale:
            self._refresh()
        return self._data

    def _refresh(self) -> None:
        """What :meth:`robot_robot_collision` used to leave in ``data``: poses and contacts."""
        self._stale = False
        assert self._rr is not None
        self._data.qpos[:] = self._rr[2].qpos
        mujoco.mj_kinematics(self.model, self._data)
        mujoco.mj_collision(self.model, self._data)

    def _owner_name(self, g: int) -> str:
        i = int(self.geom_owner[g])
        return "scene" if i < 0 else self.robots[i].rstrip("/")

    def set_qpos(self, qpos: NDArray[np.float64]) -> None:
        """Place the robots at ``qpos`` (full model qpos) and update geom poses."""
        data = self.data
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, data)

    def set_mocap(self, body: str, pos: NDArray[np.float64], quat: NDArray[np.float64]) -> None:
        """Move a mocap body (a chair part, a block) to ``pos`` (m), ``quat`` (w, x, y, z)."""
        mid = self.model.body(body).mocapid[0]
        if mid < 0:
            raise ValueError(f"body {body!r} is not a mocap body")
        data = self.data
        data.mocap_pos[mid] = pos
        data.mocap_quat[mid] = quat

    def contacts(self, qpos: NDArray[np.float64] | None = None,
                 ignore: Iterable[tuple[str, str]] = ()) -> list[Contact]:
        """Every contact at ``qpos`` (or the current state), less the ``ignore`` body pairs."""
        if qpos is not None:
            self.set_qpos(qpos)
        else:
            mujoco.mj_kinematics(self.model, self.data)
        data = self._data
        mujoco.mj_collision(self.model, data)
        skip = {frozenset(p) for p in ignore}
        out = []
        for c in data.contact[: data.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if skip:
                b1 = self.model.body(self.model.geom_bodyid[g1]).name
                b2 = self.model.body(self.model.geom_bodyid[g2]).name
                if frozenset((b1, b2)) in skip:
                    continue
            out.append(Contact(self.geom_names[g1], self.geom_names[g2], self._owner_name(g1),
                               self._owner_name(g2), float(c.dist)))
        return out

    def robot_robot_collision(self, qpos: NDArray[np.float64] | None = None) -> bool:
        """True when two robots touch at ``qpos`` (the fast path of :meth:`contacts`)."""
        if not self._rr_built:
            self._rr = _robot_robot_models(self.model, self.geom_owner)
            self._rr_built = True
        if self._rr is None:
            data = self.data
            if qpos is not None:
                data.qpos[:] = qpos
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_collision(self.model, data)
        else:
            kin_model, coll_model, data, cross_only = self._rr
            if qpos is not None:
                data.qpos[:] = qpos
            elif not self._stale:
                data.qpos[:] = self._data.qpos
            self._stale = True  # _data.qpos is copied from data.qpos when next read
            mujoco.mj_kinematics(kin_model, data)
            mujoco.mj_collision(coll_model, data)
            if cross_only:  # only pairs of two robots pass coll_model's bitmasks
                return data.ncon > 0
        n = data.ncon
        if n == 0:
            return False
        owners = self.geom_owner[data.contact.geom[:n]]  # (ncon, 2)
        return bool(np.any((owners[:, 0] >= 0) & (owners[:, 1] >= 0)
                           & (owners[:, 0] != owners[:, 1])))

    def self_contacts(self, qpos: NDArray[np.float64] | None = None,
                      robots: Iterable[int] | None = None) -> list[Contact]:
        """Self-collisions at ``qpos`` of ``robots`` (default all) over
        :func:`self_collision_pairs`, by ``mj_geomDistance``: independent of the bitmasks."""
        if qpos is not None:
            self.set_qpos(qpos)
        else:
            mujoco.mj_kinematics(self.model, self.data)
        out = []
        for i in range(len(self.robots)) if robots is None else robots:
            for g1, g2, d in penetrating_pairs(self.model, self._data, self.self_pairs[i]):
                out.append(Contact(self.geom_names[g1], self.geom_names[g2],
                                   self._owner_name(g1), self._owner_name(g2), d))
        return out

    def in_collision(self, qpos: NDArray[np.float64] | None = None,
                     ignore: Iterable[tuple[str, str]] = ()) -> bool:
        """True when any robot touches another robot, the scene, the floor or (with
        ``self_collide`` bitmasks) itself."""
        return bool(self.contacts(qpos, ignore))

    def min_distance(self, a: int, b: int, distmax: float = 1.0) -> tuple[float, str, str]:
        """Smallest signed distance (m) between robots ``a`` and ``b`` in the current state.

        Returns (distance, geom of a, geom of b); ``distmax`` caps the search (a distance of
        ``distmax`` means "at least distmax").
        """
        best, ga, gb = distmax, "", ""
        data = self.data
        for g1 in self.robot_geoms[a]:
            for g2 in self.robot_geoms[b]:
                d = mujoco.mj_geomDistance(self.model, data, int(g1), int(g2), distmax, None)
                if d < best:
                    best, ga, gb = d, self.geom_names[g1], self.geom_names[g2]
        return float(best), ga, gb


def _pair_filter(contype: NDArray[np.integer], conaffinity: NDArray[np.integer]
                 ) -> NDArray[np.bool_]:
    """(G, G) MuJoCo's bitmask test of every two geoms."""
    ct, ca = contype.astype(np.int64), conaffinity.astype(np.int64)
    return ((ct[:, None] & ca[None, :]) != 0) | ((ct[None, :] & ca[:, None]) != 0)


def _robot_robot_models(model: mujoco.MjModel, owner: NDArray[np.int64]
                        ) -> tuple[mujoco.MjModel, mujoco.MjModel, mujoco.MjData, bool] | None:
    """The private models and data of :meth:`CollisionQuery.robot_robot_collision`, or None
    where they would not reproduce the full model's robot-robot contacts (see the class)."""
    robot = owner >= 0
    if (not robot.any() or model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
            or np.any(model.body_mocapid[model.geom_bodyid[robot]] >= 0)):
        return None
    kin_model = copy.copy(model)
    kin_model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    coll_model = copy.copy(model)
    coll_model.geom_contype[~robot] = 0
    coll_model.geom_conaffinity[~robot] = 0
    # mask same-robot pairs out when no pair of two robots changes its bitmask test
    rg = np.flatnonzero(robot)
    ct, ca = model.geom_contype[rg], model.geom_conaffinity[rg]
    cross = owner[rg][:, None] != owner[rg][None, :]
    cross_only = False
    if np.array_equal(_pair_filter(ct, ca & ~ct) & cross, _pair_filter(ct, ca) & cross):
        coll_model.geom_conaffinity[rg] = ca & ~ct
        # every contact is then one of two robots (no explicit <pair>, no flex)
        cross_only = (model.npair == 0 and model.nflex == 0
                      and not np.any(_pair_filter(ct, ca & ~ct) & ~cross))
    # body masks are the union of their geoms' (the compiler's rule): broad phase pruning
    body_ct = np.zeros(model.nbody, dtype=np.int64)
    body_ca = np.zeros(model.nbody, dtype=np.int64)
    np.bitwise_or.at(body_ct, model.geom_bodyid, model.geom_contype.astype(np.int64))
    np.bitwise_or.at(body_ca, model.geom_bodyid, model.geom_conaffinity.astype(np.int64))
    if (np.array_equal(body_ct, model.body_contype)
            and np.array_equal(body_ca, model.body_conaffinity)):
        body_ct[:] = 0
        body_ca[:] = 0
        np.bitwise_or.at(body_ct, coll_model.geom_bodyid,
                         coll_model.geom_contype.astype(np.int64))
        np.bitwise_or.at(body_ca, coll_model.geom_bodyid,
                         coll_model.geom_conaffinity.astype(np.int64))
        coll_model.body_contype[:] = body_ct
        coll_model.body_conaffinity[:] = body_ca
    # static bodies' poses once, by the full kinematics; then a check of the robot geoms
    data = mujoco.MjData(model)
    full = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rng = np.random.default_rng(0)
    for _ in range(4):
        full.qpos[:] = data.qpos[:] = model.qpos0 + rng.uniform(-1.0, 1.0, model.nq)
        mujoco.mj_kinematics(model, full)
        mujoco.mj_kinematics(kin_model, data)
        if not (np.array_equal(full.geom_xpos[rg], data.geom_xpos[rg])
                and np.array_equal(full.geom_xmat[rg], data.geom_xmat[rg])):
            return None
    return kin_model, coll_model, data, cross_only
