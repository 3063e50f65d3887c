"""Robot-robot and robot-scene collision queries for given configurations (DESIGN §4).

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
    owns one scratch ``MjData`` and never aliases the caller's arrays.
    """

    def __init__(self, model: mujoco.MjModel, robots: Sequence[str]) -> None:
        self.model = model
        self.robots = tuple(robots)
        self.data = mujoco.MjData(model)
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

    def _owner_name(self, g: int) -> str:
        i = int(self.geom_owner[g])
        return "scene" if i < 0 else self.robots[i].rstrip("/")

    def set_qpos(self, qpos: NDArray[np.float64]) -> None:
        """Place the robots at ``qpos`` (full model qpos) and update geom poses."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)

    def set_mocap(self, body: str, pos: NDArray[np.float64], quat: NDArray[np.float64]) -> None:
        """Move a mocap body (a chair part, a block) to ``pos`` (m), ``quat`` (w, x, y, z)."""
        mid = self.model.body(body).mocapid[0]
        if mid < 0:
            raise ValueError(f"body {body!r} is not a mocap body")
        self.data.mocap_pos[mid] = pos
        self.data.mocap_quat[mid] = quat

    def contacts(self, qpos: NDArray[np.float64] | None = None,
                 ignore: Iterable[tuple[str, str]] = ()) -> list[Contact]:
        """Every contact at ``qpos`` (or the current state), less the ``ignore`` body pairs."""
        if qpos is not None:
            self.set_qpos(qpos)
        else:
            mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        skip = {frozenset(p) for p in ignore}
        out = []
        for c in self.data.contact[: self.data.ncon]:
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
        if qpos is not None:
            self.set_qpos(qpos)
        else:
            mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        if self.data.ncon == 0:
            return False
        owners = self.geom_owner[self.data.contact.geom[: self.data.ncon]]  # (ncon, 2)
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
            for g1, g2, d in penetrating_pairs(self.model, self.data, self.self_pairs[i]):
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
        for g1 in self.robot_geoms[a]:
            for g2 in self.robot_geoms[b]:
                d = mujoco.mj_geomDistance(self.model, self.data, int(g1), int(g2), distmax,
                                           None)
                if d < best:
                    best, ga, gb = d, self.geom_names[g1], self.geom_names[g2]
        return float(best), ga, gb
