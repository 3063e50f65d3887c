"""SB3 model zips: where they came from, and a check before SB3 reads one (issue 26 items 3-4).

``model.save`` writes a zip of SB3's own entries (``data``, ``policy.pth``, ...). After it,
:func:`write_origin` adds one more entry, ``assemblyzoo.json`` (``FORMAT``): the env the
model drives and its ``training`` origin (``policies/origin.PolicyOrigin``), with the package
version and commit. SB3 ignores entries it does not know (it reads ``data`` and ``*.pth``), so
the zip loads as before and the provenance travels with the file, not beside it
(docs/formats.md#rl-models). A zip without the entry (older files, models of other tools) reads
as origin unknown; ``train rl``'s ``evaluation.json`` beside a ``model.zip`` still names its env.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from assemblyzoo.errors import UsageError
from assemblyzoo.policies.origin import PolicyOrigin

ENTRY = "assemblyzoo.json"
FORMAT = "assemblyzoo-sb3-origin"
VERSION = 1
#: the entries every SB3 model zip holds
SB3_ENTRIES = ("data", "policy.pth")


def silent_logger(model: Any) -> Any:
    """``model`` with a logger that writes nowhere: without one, each ``learn`` call makes an
    empty ``SB3-<date>`` folder in the temporary directory (SB3's ``configure_logger`` at
    ``verbose=0``), which our trainings never read."""
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def write_origin(path: str | Path, env: str, origin: PolicyOrigin | None) -> None:
    """Add the ``assemblyzoo.json`` entry to the model zip ``path`` (written by ``save``)."""
    from assemblyzoo.provenance import provenance

    doc = {"format": FORMAT, "version": VERSION, "env": env,
           "training": None if origin is None else origin.training_dict(),
           "assemblyzoo": provenance()}
    with zipfile.ZipFile(path, "a") as z:
        z.writestr(ENTRY, json.dumps(doc, allow_nan=False))


def check_model_zip(path: str | Path, label: str) -> None:
    """``UsageError`` naming ``label`` unless ``path`` is a whole zip with SB3's entries (a
    truncated or foreign file fails here, one line, before SB3 asserts on it)."""
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            broken = z.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise UsageError(f"{label}: not a readable SB3 model zip ({exc})",
                         hint="is it truncated? save the model again") from None
    if broken is not None:
        raise UsageError(f"{label}: the zip's entry {broken} is corrupt (CRC mismatch)")
    missing = [e for e in SB3_ENTRIES if e not in names]
    if missing:
        raise UsageError(f"{label}: not a readable SB3 model zip (no {', '.join(missing)} "
                         f"entry: truncated, or not a model)",
                         hint="is it truncated? save the model again")


def read_origin(path: str | Path, label: str) -> tuple[str | None, PolicyOrigin | None]:
    """(env, origin) of the zip's ``assemblyzoo.json`` entry; (None, None) without one."""
    with zipfile.ZipFile(path) as z:
        if ENTRY not in z.namelist():
            return None, None
        try:
            doc: Any = json.loads(z.read(ENTRY).decode())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise UsageError(f"{label}: its {ENTRY} is not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise UsageError(f"{label}: its {ENTRY} is not an {FORMAT} record")
    if doc.get("version") != VERSION:
        raise UsageError(f"{label}: its {ENTRY} has version {doc.get('version')!r}, this "
                         f"assemblyzoo reads {VERSION}")
    env = doc.get("env") if isinstance(doc.get("env"), str) else None
    try:
        origin = (None if doc.get("training") is None else
                  PolicyOrigin.from_training(doc["training"], doc.get("assemblyzoo"),
                                             f"{ENTRY}.training"))
    except ValueError as exc:
        raise UsageError(f"{label}: {exc}") from None
    return env, origin
