"""Shared pieces of validating a file a user hands in (docs/formats.md#validation): the packaged
JSON schemas, JSON paths that name the field at fault, and the rejection of NaN / infinite numbers
(which JSON Schema cannot express)."""

from __future__ import annotations

import json
import math
from importlib import resources
from typing import Any

from assemblyzoo.errors import CellSchemaError


def load_schema(name: str) -> dict[str, Any]:
    """The packaged schema ``assemblyzoo/schemas/<name>``."""
    return json.loads(resources.files("assemblyzoo.schemas").joinpath(name).read_text())


def json_path(parts: Any) -> str:
    """``holes[3].service_time`` for the parts ("holes", 3, "service_time")."""
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(root)"


def reject_nonfinite(obj: Any, error: type[CellSchemaError] = CellSchemaError,
                     path: list[Any] | None = None) -> None:
    """Raise ``error(field, ...)`` at the first NaN or infinite number in ``obj``."""
    path = [] if path is None else path
    if isinstance(obj, float) and not math.isfinite(obj):
        raise error(json_path(path), f"must be a finite number, got {obj}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            reject_nonfinite(v, error, path + [k])
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            reject_nonfinite(v, error, path + [i])


#: MJCF elements that pull in other files or native code
MJCF_FORBIDDEN_ELEMENTS: tuple[str, ...] = ("include", "plugin", "extension")


def reject_mjcf_file_references(mjcf: str, where: str) -> None:
    """Raise :class:`~assemblyzoo.errors.ScenarioError` if the MJCF text ``mjcf`` (from a file
    a user hands in; ``where`` names it) could read anything beyond itself: an ``<include>``,
    a plugin, any ``file*`` attribute (mesh, texture, hfield, skin, model files), an
    asset/mesh/texture folder, or a DTD (entities). Compiling such MJCF would read, and echo
    into errors, arbitrary files of this machine (docs/formats.md#validation)."""
    import xml.etree.ElementTree as ET

    from assemblyzoo.errors import ScenarioError

    if "<!DOCTYPE" in mjcf or "<!ENTITY" in mjcf:
        raise ScenarioError(f"{where}: embedded MJCF must not declare a DTD or entities")
    try:
        root = ET.fromstring(mjcf)
    except ET.ParseError as exc:
        raise ScenarioError(f"{where}: embedded MJCF is not well-formed XML ({exc})") from None
    for element in root.iter():
        if element.tag in MJCF_FORBIDDEN_ELEMENTS:
            raise ScenarioError(f"{where}: embedded MJCF must not contain <{element.tag}>; "
                                f"only self-contained MJCF is compiled")
        for attr in element.attrib:
            if attr.startswith("file") or attr in ("assetdir", "meshdir", "texturedir"):
                raise ScenarioError(f"{where}: embedded MJCF must not reference files "
                                    f"(<{element.tag} {attr}=...>)")
