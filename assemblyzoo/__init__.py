"""assemblyzoo: multi-robot assembly cells as Gymnasium / PettingZoo environments.

The root package stays light: it imports nothing heavy at import time. The planners live in
``assemblyzoo.planners``, the cell models and environments in ``assemblyzoo.envs``.

Numba's compiled kernels (``cache=True``) are cached under ``$ASSEMBLYZOO_CACHE/numba`` (by
default ``~/.cache/assemblyzoo/numba``), not beside the source files, unless
``NUMBA_CACHE_DIR`` is already set; this must happen before numba is first imported.
"""

import os
from pathlib import Path

from assemblyzoo.errors import (
    AssemblyZooError,
    CellSchemaError,
    InvalidActionError,
    ScenarioError,
)

__version__ = "0.1.0"

os.environ.setdefault("NUMBA_CACHE_DIR", str(
    Path(os.environ.get("ASSEMBLYZOO_CACHE") or Path.home() / ".cache" / "assemblyzoo")
    / "numba"))

__all__ = [
    "AssemblyZooError",
    "CellSchemaError",
    "InvalidActionError",
    "ScenarioError",
    "__version__",
]
