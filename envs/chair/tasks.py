"""The task builders of seed A (Dogar et al., ICRA 2015) §V: the chair and Stairs/Grid.

:func:`chair_task` is the chair cell of seed A §V-A (Fig. 4a, obstacles of Fig. 6a);
:func:`stairs_task` and :func:`grid_task` are the Stairs-N (Fig. 8) and Grid-NxN (Fig. 7)
block structures of §V-B; :func:`part_grasps` are the edge pinches of Fig. 3. The types they
build are in :mod:`~assemblyzoo.envs.chair.types`, the rotations in
:mod:`~assemblyzoo.envs.chair.transforms`; both are re-exported here (``__all__``), so that
``from assemblyzoo.envs.chair import tasks as cg`` gives the whole chair-cell vocabulary.

DECISIONS (seed A shows the chair, its obstacles and the block structures only in figures):

- Chair (Figs. 1, 4, 6): eight plates. Op A joins side_left, seat and back (3 robots); op B the
  result, side_right and front_rail (3 robots); op C the result, back_rail and both armrests
  (4 robots): 3, 3, 4 robots and 8 + 2 = 10 transfers as in §V-A. All three operations take
  place at the cell centre. The parts start upright on the tops of four racks, two per rack;
  armrest_left stands with its outer long edge up (the inner one is what op C can hold it
  by). The rails (0.44 m) cross the front and the back of the side plates and overhang them by
  0.07 m on each side: a rail between the side plates, under the seat, has no free edge, so
  every part keeps a free edge to be grasped in every operation.
- Chair obstacles (Fig. 6a): a pillar and a low wall in the cell, and two posts at the ends
  of side_right in its rack that block its short edges, so that it can be picked only by its
  top long edge, which the seat blocks in op B: "one of the chair side parts must be
  regrasped after its initial grasp" (§V-A); CP-SAT proves the optimum of 1 regrasp
  (tests/test_chair_problem.py).
- Stairs-N (Fig. 8): a staircase in plan, of upright square blocks standing on the floor:
  tread 0, then riser k and tread k for k = 1..N. Op 1 joins tread 0, riser 1, tread 1; op k
  joins the structure, riser k and tread k: 3 robots and 3 transfers per step (Table I).
- Grid-NxN (Fig. 7): N x N open-top cells (a floor tile and walls) built 0.15 m above the
  floor (above the youBot bases), cells in serpentine order; a cell shares only the wall
  towards its predecessor (walls against other neighbours are doubled), so every cell
  operation has five inputs (cell 0: five blocks; later: the structure and four blocks)
  and Grid-NxN has 5 N^2 transfers (Table I). Five youBots at one 0.15 m cell leave no room
  if every wall can be held only by its top edge, and a plate walled in on all four edges
  cannot be pinched at all, so: the walls stand ``GRID_CORNER_GAP`` out from the tile
  edges (their vertical ends are free at the corners); a floor tile sits
  ``GRID_FLOOR_SHIFT`` north of its cell, so it carries the cell's north wall and the next
  row's south wall and its north edge stays free while its cell is built (rows grow
  north); the doubled walls between two rows stand ``GRID_ROW_GAP`` apart (back to back,
  the later one could not be pinched at any edge).
- Initial poses of the blocks: upright on narrow racks in rows of ``BLOCKS_PER_ROW`` at
  ``BLOCK_PITCH``, rows ``ROW_SPACING`` apart, south of the structure, so that a youBot base
  fits in the aisle between two rows and reaches every block by its top or its vertical
  edges (a block on the floor can be picked only by its top edge, and those grasps are
  seldom the ones its operation needs).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.chair.transforms import compose, mat_to_quat, plate_pose, quat_to_mat
from assemblyzoo.envs.chair.types import (
    PLATE_THICKNESS,
    AssemblyTask,
    Box,
    Operation,
    Part,
    Pose,
)

__all__ = [
    "BLOCK_PITCH", "BLOCK_RACK_HALF_WIDTH", "BLOCK_RACK_HEIGHT", "BLOCK_ROWS_ORIGIN",
    "BLOCK_SIZE", "BLOCKS_PER_ROW", "CHAIR_PARTS", "GRASP_DEPTH", "GRID_CORNER_GAP",
    "GRID_FLOOR_SHIFT", "GRID_HEIGHT", "GRID_ROW_GAP", "PLATE_THICKNESS", "POST_GAP",
    "POST_HALF", "POST_HEIGHT", "RACK_HALF_HEIGHT", "RAIL_LENGTH", "ROW_SPACING",
    "AssemblyTask", "Box", "Operation", "Part", "Pose",
    "chair_layout", "chair_task", "compose", "grid_task", "mat_to_quat", "part_grasps",
    "plate_pose", "quat_to_mat", "stairs_task", "task_by_name",
]

BLOCK_SIZE = 0.12  # m, the square blocks of Stairs and Grid
GRASP_DEPTH = 0.015  # m, tcp (finger-pad centre) inside the plate edge
GRID_HEIGHT = 0.15  # m, floor-tile height: above the youBot base top (0.134 m)
GRID_CORNER_GAP = 0.015  # m, walls stand this far out: free ends at the cell corners
GRID_FLOOR_SHIFT = BLOCK_SIZE / 2 + GRID_CORNER_GAP  # m, tile north of its cell (DECISIONS)
GRID_ROW_GAP = 0.015  # m, between the doubled walls of two rows (room for a finger)
BLOCK_PITCH = 0.10  # m, between blocks of a row (faces 0.088 m apart: room for the fingers)
BLOCKS_PER_ROW = 18
ROW_SPACING = 1.0  # m, between block rows: a 0.57 m youBot base fits in the aisle
BLOCK_ROWS_ORIGIN = (-0.6, -1.0)  # m, first block of the first row
BLOCK_RACK_HEIGHT = 0.15  # m, block racks: side edges at a height the arm reaches level
BLOCK_RACK_HALF_WIDTH = 0.03  # m, half a block: the vertical edges overhang the rack
RAIL_LENGTH = 0.44  # m, chair rails: 0.07 m past each side plate
RACK_HALF_HEIGHT = 0.02  # m
POST_HALF = 0.02  # m, half side of the posts beside side_right in its rack
POST_GAP = 0.004  # m, between a post and the plate end
POST_HEIGHT = 0.30  # m


def part_grasps(part: Part, per_edge: int = 3, margin: float = 0.03) -> NDArray[np.float64]:
    """(G, 4, 4) tcp frames in the part frame: edge pinches of seed A Fig. 3.

    On each of the four edges, ``per_edge`` points spaced evenly (``margin`` m from the
    corners); the tcp sits ``GRASP_DEPTH`` inside the edge, its z (approach) points into the
    plate perpendicular to the edge and its y (closing axis) along the plate normal.
    """
    out = []
    hx, hy = part.length / 2, part.width / 2
    edges = (  # (outward normal in plane, edge direction, half length along, offset)
        (np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), hy, hx),
        (np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]), hy, hx),
        (np.array([0, 1.0, 0]), np.array([1.0, 0, 0]), hx, hy),
        (np.array([0, -1.0, 0]), np.array([1.0, 0, 0]), hx, hy),
    )
    for normal, along, half_len, offset in edges:
        span = max(half_len - margin, 0.0)
        for s in np.linspace(-span, span, per_edge) if per_edge > 1 else [0.0]:
            t = np.eye(4)
            z = -normal
            y = np.array([0.0, 0.0, 1.0])
            t[:3, :3] = np.column_stack([np.cross(y, z), y, z])
            t[:3, 3] = normal * (offset - GRASP_DEPTH) + along * s
            out.append(t)
    return np.array(out)


# --- task builders ---------------------------------------------------------------------------

_X, _Y, _Z = np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])


def _grasp_ops(parts: tuple[Part, ...], poses: dict[str, Pose]) -> list[Operation]:
    return [Operation(f"grasp_{p.name}", (p.name,), p.name, (p.name,), (poses[p.name],))
            for p in parts]


def _block_rows(parts: tuple[Part, ...]) -> tuple[dict[str, Pose], tuple[Box, ...]]:
    """Initial poses of the blocks and their racks (module DECISIONS).

    Blocks stand upright on ``BLOCK_RACK_HEIGHT`` racks in rows along x (normals along x),
    at most ``BLOCKS_PER_ROW`` in even rows ``ROW_SPACING`` apart towards -y; a rack is
    narrower than a block, so a block's vertical edges overhang it and can be pinched from the
    aisles as well as its top edge.
    """
    origin = np.array([*BLOCK_ROWS_ORIGIN, 0.0])
    n_rows = -(-len(parts) // BLOCKS_PER_ROW)
    per_row = -(-len(parts) // n_rows)  # rows as even as they can be
    poses = {}
    for i, p in enumerate(parts):
        c = origin + _X * BLOCK_PITCH * (i % per_row) - _Y * ROW_SPACING * (i // per_row)
        poses[p.name] = plate_pose(c + _Z * (BLOCK_RACK_HEIGHT + p.width / 2 + 0.001), _Y, _Z)
    racks = []
    for r in range(n_rows):
        count = min(per_row, len(parts) - r * per_row)
        half_len = BLOCK_PITCH * (count - 1) / 2 + 0.04
        centre = origin + _X * BLOCK_PITCH * (count - 1) / 2 - _Y * ROW_SPACING * r
        racks.append(Box(f"block_rack_{r}", (float(centre[0]), float(centre[1]),
                                             BLOCK_RACK_HEIGHT / 2),
                         (half_len, BLOCK_RACK_HALF_WIDTH, BLOCK_RACK_HEIGHT / 2)))
    return poses, tuple(racks)


CHAIR_PARTS: tuple[Part, ...] = (
    Part("side_left", 0.30, 0.25), Part("seat", 0.30, 0.30), Part("back", 0.30, 0.30),
    Part("side_right", 0.30, 0.25), Part("front_rail", RAIL_LENGTH, 0.10),
    Part("back_rail", RAIL_LENGTH, 0.10), Part("armrest_left", 0.30, 0.06),
    Part("armrest_right", 0.30, 0.06),
)


def chair_layout() -> dict[str, Pose]:
    """Part poses in the assembled chair (chair frame: floor centre, x forward, z up)."""
    t = PLATE_THICKNESS
    return {
        "side_left": plate_pose([0.0, -0.15 - t / 2, 0.125], _X, _Z),
        "side_right": plate_pose([0.0, 0.15 + t / 2, 0.125], _X, _Z),
        "seat": plate_pose([0.0, 0.0, 0.25 + t / 2], _X, _Y),
        "back": plate_pose([-0.15 - t / 2, 0.0, 0.25 + t + 0.15], _Y, _Z),
        "front_rail": plate_pose([0.15 + t / 2, 0.0, 0.15], _Y, _Z),
        "back_rail": plate_pose([-0.15 - t / 2, 0.0, 0.15], _Y, _Z),
        "armrest_left": plate_pose([0.0, -0.12, 0.40], _X, _Y),
        "armrest_right": plate_pose([0.0, 0.12, 0.40], _X, _Y),
    }


def chair_task(op_position: tuple[float, float, float] = (0.0, 0.0, 0.02)) -> AssemblyTask:
    """Seed A §V-A: the chair of Fig. 4a with four youBots, racks and obstacles of Fig. 6a."""
    parts = CHAIR_PARTS
    racks, initial = [], {}
    rack_parts = (("side_left", "front_rail"), ("seat", "armrest_left"),
                  ("back", "armrest_right"), ("side_right", "back_rail"))
    top = 2 * RACK_HALF_HEIGHT
    for i, names in enumerate(rack_parts):
        ang = np.pi / 4 + i * np.pi / 2
        centre = 1.15 * np.array([np.cos(ang), np.sin(ang), 0.0])
        normal = np.array([np.cos(ang), np.sin(ang), 0.0])
        racks.append(Box(f"rack_{i}", (float(centre[0]), float(centre[1]), RACK_HALF_HEIGHT),
                         (0.23, 0.09, RACK_HALF_HEIGHT), float(ang + np.pi / 2)))
        for j, name in enumerate(names):
            p = next(q for q in parts if q.name == name)
            c = centre + normal * (0.05 * (1 - 2 * j)) + _Z * (top + p.width / 2 + 0.001)
            x_axis = np.cross(_Z, normal)
            # armrest_left: its outer long edge (local -y) up, the inner one free for op C
            flip = -1.0 if name == "armrest_left" else 1.0
            initial[name] = plate_pose(c, flip * x_axis, flip * _Z)
    frame = Pose(op_position, (1.0, 0.0, 0.0, 0.0))
    layout = {k: compose(frame, v) for k, v in chair_layout().items()}

    def op(name: str, inputs: tuple[str, ...], members: tuple[str, ...]) -> Operation:
        return Operation(name, inputs, name, members, tuple(layout[m] for m in members))

    op_a = op("chair_A", ("side_left", "seat", "back"), ("side_left", "seat", "back"))
    op_b = op("chair_B", ("chair_A", "side_right", "front_rail"),
              (*op_a.parts, "side_right", "front_rail"))
    op_c = op("chair_C", ("chair_B", "back_rail", "armrest_left", "armrest_right"),
              (*op_b.parts, "back_rail", "armrest_left", "armrest_right"))
    obstacles = (Box("pillar", (0.62, -0.38, 0.30), (0.08, 0.08, 0.30)),
                 Box("low_wall", (-0.55, 0.45, 0.15), (0.28, 0.03, 0.15), 0.6),
                 *_side_right_posts(initial["side_right"],
                                    next(p for p in parts if p.name == "side_right")))
    homes = tuple((float(0.75 * np.cos(a)), float(0.75 * np.sin(a)), float(a + np.pi))
                  for a in np.arange(4) * np.pi / 2)
    return AssemblyTask("chair", parts, (*_grasp_ops(parts, initial), op_a, op_b, op_c),
                        tuple(racks),
                        obstacles, homes)


def _side_right_posts(pose: Pose, part: Part) -> tuple[Box, Box]:
    """Two posts at the short edges of side_right in its rack (module DECISIONS)."""
    axis = pose.matrix()[:3, 0]  # the plate's length direction, horizontal in the rack
    yaw = float(np.arctan2(axis[1], axis[0]))
    posts = []
    for sign, label in ((1.0, "a"), (-1.0, "b")):
        c = np.array(pose.pos) + sign * axis * (part.length / 2 + POST_GAP + POST_HALF)
        posts.append(Box(f"rack_post_{label}", (float(c[0]), float(c[1]), POST_HEIGHT / 2),
                         (POST_HALF, POST_HALF, POST_HEIGHT / 2), yaw))
    return posts[0], posts[1]


def _segment_plate(a: NDArray, b: NDArray, z0: float) -> Pose:
    """An upright block standing on the floor (bottom at ``z0``) from plan point a to b."""
    c = np.array([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, z0 + BLOCK_SIZE / 2])
    d = np.array([b[0] - a[0], b[1] - a[1], 0.0])
    return plate_pose(c, d, _Z)


def stairs_task(n: int) -> AssemblyTask:
    """Seed A §V-B, Fig. 8: Stairs-N, 2N + 1 blocks, N operations of 3 robots each."""
    if n < 1:
        raise ValueError(f"Stairs-N needs N >= 1, got {n}")
    s, t = BLOCK_SIZE, PLATE_THICKNESS
    names = ["tread_00"] + [f"{kind}_{k:02d}" for k in range(1, n + 1)
                            for kind in ("riser", "tread")]
    parts = tuple(Part(nm, s, s) for nm in names)
    goal = {"tread_00": _segment_plate(np.array([0.0, 0.0]), np.array([s, 0.0]), 0.001)}
    for k in range(1, n + 1):
        goal[f"riser_{k:02d}"] = _segment_plate(np.array([k * s + t / 2, (k - 1) * s + t]),
                                                np.array([k * s + t / 2, k * s]), 0.001)
        goal[f"tread_{k:02d}"] = _segment_plate(np.array([k * s + t, k * s + t / 2]),
                                                np.array([(k + 1) * s, k * s + t / 2]), 0.001)
    ops, members, prev = [], ["tread_00"], None
    for k in range(1, n + 1):
        new = (f"riser_{k:02d}", f"tread_{k:02d}")
        inputs = (("tread_00",) if prev is None else (prev,)) + new
        members = [*members, *new]
        name = f"step_{k:02d}"
        ops.append(Operation(name, inputs, name, tuple(members),
                             tuple(goal[m] for m in members)))
        prev = name
    homes = ((-0.5, 0.4, 0.0), (0.4, -0.5, np.pi / 2), (0.9, 0.9, -3 * np.pi / 4),
             (-0.5, -0.3, 0.0))
    initial, racks = _block_rows(parts)
    return AssemblyTask(f"stairs-{n}", parts, (*_grasp_ops(parts, initial), *ops), racks, (),
                        homes)


def _serpentine(n: int) -> list[tuple[int, int]]:
    return [(i, j if i % 2 == 0 else n - 1 - j) for i in range(n) for j in range(n)]


def grid_task(n: int) -> AssemblyTask:
    """Seed A §V-B, Fig. 7: Grid-NxN, 4 N^2 + 1 blocks, N^2 operations of 5 robots each."""
    if n < 1:
        raise ValueError(f"Grid-NxN needs N >= 1, got {n}")
    s, t = BLOCK_SIZE, PLATE_THICKNESS
    wall_offset = (s + t) / 2 + GRID_CORNER_GAP  # cell centre to a wall's mid-plane
    pitch = 2 * wall_offset  # a shared wall between two cells of a row
    row_pitch = 2 * wall_offset + t + GRID_ROW_GAP  # doubled walls between rows stand apart
    order = _serpentine(n)
    goal: dict[str, Pose] = {}
    ops: list[Operation] = []
    members: list[str] = []
    prev: tuple[int, int] | None = None
    offsets = {"W": (-1, 0), "E": (1, 0), "S": (0, -1), "N": (0, 1)}
    for idx, (i, j) in enumerate(order):
        cx, cy = j * pitch, i * row_pitch
        new = [f"floor_{i}{j}"]
        goal[new[0]] = plate_pose([cx, cy + GRID_FLOOR_SHIFT, GRID_HEIGHT + t / 2], _X, _Y)
        for side, (dx, dy) in offsets.items():
            if prev is not None and (prev[1] - j, prev[0] - i) == (dx, dy):
                continue  # shared with the predecessor: its wall closes this side
            name = f"wall_{i}{j}{side}"
            centre = [cx + dx * wall_offset, cy + dy * wall_offset, GRID_HEIGHT + t + s / 2]
            along = _Y if dx else _X
            goal[name] = plate_pose(centre, along, _Z)
            new.append(name)
        inputs = tuple(new) if prev is None else (ops[-1].name, *new)
        members = [*members, *new]
        name = f"cell_{idx:02d}"
        ops.append(Operation(name, inputs, name, tuple(members),
                             tuple(goal[m] for m in members)))
        prev = (i, j)
    parts = tuple(Part(m, s, s) for m in members)
    homes = tuple((float(-0.7 + 0.45 * k), -0.3, np.pi / 2) for k in range(5))
    initial, racks = _block_rows(parts)
    return AssemblyTask(f"grid-{n}x{n}", parts, (*_grasp_ops(parts, initial), *ops), racks, (),
                        homes)


def task_by_name(name: str) -> AssemblyTask:
    """``chair``, ``stairs-N`` or ``grid-N`` / ``grid-NxN``."""
    if name == "chair":
        return chair_task()
    kind, _, size = name.partition("-")
    dims = size.split("x")
    if all(d.isdigit() for d in dims) and len(set(dims)) == 1:
        n = int(dims[0])
        if kind == "stairs" and len(dims) == 1 and n > 0:
            return stairs_task(n)
        if kind == "grid" and len(dims) <= 2 and n > 0:
            return grid_task(n)
    raise ValueError(f"unknown task {name!r}: use chair, stairs-N or grid-N (grid-NxN)")
