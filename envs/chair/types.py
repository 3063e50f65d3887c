"""Chair-cell and block-structure types of seed A (Dogar et al., ICRA 2015) as plain data.

An assembly operation is o = (A_in, a_out, p) (seed A §II): input assemblies, the output
assembly and the world poses of its parts during the operation. A simple part is an assembly
of one part; grasping it at its initial pose is an operation too. Every part is a thin square
or rectangular plate (``PLATE_THICKNESS`` fits the youBot's 23 mm gripper stroke) and every
grasp pinches a plate edge (seed A Fig. 3). Lengths in m, angles in rad; a ``Pose`` is a world
position and a (w, x, y, z) quaternion; a plate's local x, y span it, local z is its normal.
The tasks of seed A §V built from these types (the chair of Fig. 4, Stairs-N and Grid-NxN)
are in :mod:`~assemblyzoo.envs.chair.tasks`; rotations in
:mod:`~assemblyzoo.envs.chair.transforms`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

PLATE_THICKNESS = 0.012  # m, below the 23 mm stroke of the youBot gripper


@dataclass(frozen=True, slots=True)
class Pose:
    """A world pose: position (m) and unit quaternion (w, x, y, z)."""

    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]

    def matrix(self) -> NDArray[np.float64]:
        """4 x 4 homogeneous transform."""
        # imported here: transforms builds Poses, so a top-level import would be circular
        from assemblyzoo.envs.chair.transforms import quat_to_mat

        t = np.eye(4)
        t[:3, :3] = quat_to_mat(np.array(self.quat))
        t[:3, 3] = self.pos
        return t


@dataclass(frozen=True, slots=True)
class Part:
    """A plate of ``length`` (local x) x ``width`` (local y) x ``thickness`` (local z), m."""

    name: str
    length: float
    width: float
    thickness: float = PLATE_THICKNESS


@dataclass(frozen=True, slots=True)
class Box:
    """A static box (rack or obstacle): centre (m), half extents (m), yaw (rad)."""

    name: str
    pos: tuple[float, float, float]
    half: tuple[float, float, float]
    yaw: float = 0.0


@dataclass(frozen=True, slots=True)
class Operation:
    """o = (A_in, a_out, p) of seed A §II; ``part_poses[i]`` is the pose of ``parts[i]``."""

    name: str
    inputs: tuple[str, ...]  # input assemblies: part names or earlier operations' outputs
    output: str
    parts: tuple[str, ...]  # the parts of the output assembly
    part_poses: tuple[Pose, ...]

    @property
    def n_robots(self) -> int:
        """One robot grasps each input assembly."""
        return len(self.inputs)

    def pose_of(self, part: str) -> Pose:
        return self.part_poses[self.parts.index(part)]


@dataclass(frozen=True, slots=True)
class AssemblyTask:
    """A cell and its operation sequence: parts, operations (grasps first), racks, obstacles."""

    name: str
    parts: tuple[Part, ...]
    operations: tuple[Operation, ...]
    racks: tuple[Box, ...]
    obstacles: tuple[Box, ...]
    robot_homes: tuple[tuple[float, float, float], ...]  # (x, y, yaw) per robot

    def part(self, name: str) -> Part:
        return next(p for p in self.parts if p.name == name)

    def initial_pose(self, part: str) -> Pose:
        """The pose of ``part`` in its single-part (grasp) operation."""
        return next(o.part_poses[0] for o in self.operations if o.inputs == (part,))

    def assembly_operations(self) -> tuple[Operation, ...]:
        return tuple(o for o in self.operations if len(o.parts) > 1)

    def transfers(self) -> tuple[tuple[str, str, str], ...]:
        """(from op, to op, assembly) for every sequential pair o, o' (seed A §II-A)."""
        out = []
        for later in self.operations:
            for a in later.inputs:
                for earlier in self.operations:
                    if earlier.output == a and earlier is not later:
                        out.append((earlier.name, later.name, a))
        return tuple(out)
