"""The cell of an exported wing schedule file, as its 3D scene needs it
(docs/formats.md#schedule-file).

The 3D scene of a file (``schedule_cell``) is its own cell: its robots and, in version 3, its
holes with their elements; a version-1/2 file has no elements and is read as the mock wing of
``meta.coa``, and one without a COA (a custom cell) cannot be replayed in 3D.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from assemblyzoo.envs.wing.schedule_check import format_version, is_number, require_field
from assemblyzoo.envs.wing.types import TOOLS, Robot, WingCell
from assemblyzoo.errors import CellSchemaError, ScenarioError


def _file_robots(doc: dict[str, Any]) -> tuple[Robot, ...]:
    """The robots of ``cell.robots``, paired in file order (seed B §3.3.2: r_b,i, r_t,i)."""
    try:
        return tuple(Robot(str(r["name"]), (float(r["base"][0]), float(r["base"][1])),
                           float(r["reach"]), str(r["side"]), i // 2)
                     for i, r in enumerate(doc["cell"]["robots"]))
    except (KeyError, TypeError, IndexError, ValueError) as err:
        raise ScenarioError(f"cell.robots: each robot needs name, base [x, y], reach and "
                            f"side ({err})") from err


def _hole_element(h: Any, k: int) -> tuple[int, float, float, str]:
    """(id, x, y, element) of ``cell.holes[k]``, each checked: the scene needs them all."""
    if not isinstance(h, dict):
        raise CellSchemaError(f"cell.holes[{k}]", "a hole is a JSON object")
    hid = require_field(h, "id", f"cell.holes[{k}].id", "id")
    for key in ("x", "y"):
        if not is_number(h.get(key)):
            raise CellSchemaError(f"cell.holes[{k}].{key}", f"must be a number (ft), got "
                                                            f"{h.get(key)!r}")
    element = h.get("element")
    if not isinstance(element, str) or not element:
        raise CellSchemaError(f"cell.holes[{k}].element",
                              f"{'missing' if element is None else 'empty'}: the 3D scene "
                              f"draws each rib or spar bay as a web under its element's holes; "
                              f"give every hole of the cell (--cell-file) an 'element'")
    return hid, float(h["x"]), float(h["y"]), element


def _cell_of_holes(cell: dict[str, Any], robots: tuple[Robot, ...]) -> WingCell:
    """The file's own cell (version 3): its holes, with their elements, in file order."""
    holes = cell.get("holes")
    if not isinstance(holes, list) or not holes:
        raise CellSchemaError("cell.holes", "missing or empty: the 3D scene is built from the "
                                            "cell's holes")
    rows = [_hole_element(h, k) for k, h in enumerate(holes)]
    elements = list(dict.fromkeys(r[3] for r in rows))
    tools = [h.get("tool") for h in holes]
    times = [h.get("service_time") for h in holes]
    return WingCell(  # tools and service times play no part in the scene
        hole_id=np.array([r[0] for r in rows], dtype=np.int64),
        x=np.array([r[1] for r in rows]), y=np.array([r[2] for r in rows]),
        service_time=np.array([float(t) if is_number(t) else 0.0 for t in times]),
        tool=np.array([TOOLS.index(t) if t in TOOLS else 0 for t in tools], dtype=np.int64),
        element=np.array([elements.index(r[3]) for r in rows], dtype=np.int64),
        element_names=tuple(elements), robots=robots,
        d_ee=float(cell["d_ee"]) if is_number(cell.get("d_ee")) else 2.0,
        alpha=float(cell["alpha"]) if is_number(cell.get("alpha")) else 1.5,
        name=str(cell.get("name") or "schedule"))


def _mock_cell(doc: dict[str, Any], version: int, robots: tuple[Robot, ...]) -> WingCell:
    """A version-1/2 file, whose holes name no element: the mock wing of ``meta.coa`` with
    the file's robots; ``CellSchemaError`` when the file names no COA (a custom cell)."""
    from assemblyzoo.envs.wing.geometry import COA_MISSING, wing_cell

    meta: dict[str, Any] = doc["meta"] if isinstance(doc.get("meta"), dict) else {}
    coa, name = meta.get("coa"), doc["cell"].get("name")
    if coa in COA_MISSING and not isinstance(coa, bool) and name in (None, "wing",
                                                                     f"wing-coa{coa}"):
        return dataclasses.replace(wing_cell(coa), robots=robots)
    which = f"a version-{version} file" if "format" in doc else "a file without 'format'"
    raise CellSchemaError("cell.holes[0].element",
                          f"missing: {which} names no hole's element, and "
                          f"without them only the mock wing can be rebuilt in 3D (meta.coa "
                          f"1..5); this file has meta.coa {coa!r} and cell.name {name!r}")


def schedule_cell(doc: dict[str, Any]) -> WingCell:
    """The cell of schedule file ``doc`` as its 3D scene needs it (module docstring): the
    robots of ``cell.robots`` and the holes of ``cell.holes`` with their elements (version
    3, or any file whose holes all name one), else the mock wing of ``meta.coa``. Raises
    ``ScenarioError`` naming the field the scene lacks."""
    if not isinstance(doc, dict) or not isinstance(doc.get("cell"), dict):
        raise CellSchemaError("cell", "missing: robots and holes")
    version = format_version(doc)
    robots = _file_robots(doc)
    holes = doc["cell"].get("holes")
    named = isinstance(holes, list) and bool(holes) and all(
        isinstance(h, dict) and "element" in h for h in holes)
    if version >= 3 or named:
        return _cell_of_holes(doc["cell"], robots)
    return _mock_cell(doc, version, robots)
