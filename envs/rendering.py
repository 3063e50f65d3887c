"""MuJoCo import with a headless GL default, and off-screen rendering (docs/scenes.md#rendering).

MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported, from ``MUJOCO_GL``.
Every assemblyzoo module imports MuJoCo through this module so that the default is EGL
(headless, through Mesa on CPU) unless the user chose another backend before.
"""

from __future__ import annotations

import atexit
import os
import sys
import threading
from collections import OrderedDict

#: The backend MuJoCo chose: set here unless mujoco was imported (or MUJOCO_GL set) before.
_PREIMPORTED = "mujoco" in sys.modules
_BACKEND_AT_IMPORT = os.environ.get("MUJOCO_GL", "" if _PREIMPORTED else "egl")
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from assemblyzoo.errors import AssemblyZooError  # noqa: E402

__all__ = ["RenderError", "cached_renderer", "close_cached_renderers", "make_renderer", "mujoco",
           "render_rgb", "write_png"]

#: How many models keep a cached renderer (per thread); the least recently used is closed.
RENDERER_CACHE_SIZE = 4
_CACHE: OrderedDict[tuple[int, int], tuple[mujoco.MjModel, mujoco.Renderer]] = OrderedDict()
_CACHE_LOCK = threading.Lock()

GL_FIX = (
    "set MUJOCO_GL=egl (or MUJOCO_GL=osmesa) before Python imports mujoco, and install the "
    "Mesa GL libraries (Debian: apt-get install libegl1 libgl1-mesa-dri; for osmesa: "
    "libosmesa6)"
)


class RenderError(AssemblyZooError, RuntimeError):
    """No OpenGL backend could be loaded for off-screen rendering."""


def make_renderer(model: mujoco.MjModel, width: int = 640, height: int = 480
                  ) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of ``width`` x ``height`` px, or a ``RenderError`` naming the fix."""
    if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
        model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
        model.vis.global_.offheight = max(height, model.vis.global_.offheight)
    chosen = _BACKEND_AT_IMPORT or "unset, so GLFW"
    if _BACKEND_AT_IMPORT in ("", "glfw") and not os.environ.get("DISPLAY"):
        # GLFW needs a display; creating it anyway aborts later attempts in this process.
        raise RenderError(f"mujoco was imported with MUJOCO_GL {chosen} and there is no "
                          f"DISPLAY, so no OpenGL context can be created. Fix: {GL_FIX}")
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL layer raises ImportError, RuntimeError or mujoco.FatalError
        raise RenderError(f"could not create an OpenGL context (MUJOCO_GL at mujoco import: "
                          f"{chosen}): {err}. Fix: {GL_FIX}") from err


def cached_renderer(model: mujoco.MjModel, width: int = 640, height: int = 480
                    ) -> mujoco.Renderer:
    """The one ``mujoco.Renderer`` kept for ``model`` (in this thread) at ``width`` x ``height``.

    Creating a renderer (a GL context, the model's meshes and textures uploaded) costs about as
    much as several frames on a software renderer, so frames of one model share it. A renderer
    of another size replaces the model's; the cache keeps the ``RENDERER_CACHE_SIZE`` models
    used last (per thread: a GL context is current in one thread) and closes the others.
    """
    key = (id(model), threading.get_ident())
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None and hit[0] is model and (hit[1].width, hit[1].height) == (width,
                                                                                    height):
            _CACHE.move_to_end(key)
            return hit[1]
        stale = [_CACHE.pop(key)[1]] if hit is not None else []
    renderer = make_renderer(model, width, height)
    with _CACHE_LOCK:
        _CACHE[key] = (model, renderer)
        while len(_CACHE) > RENDERER_CACHE_SIZE:
            stale.append(_CACHE.popitem(last=False)[1][1])
    for r in stale:
        r.close()
    return renderer


def close_cached_renderers() -> None:
    """Close every renderer :func:`cached_renderer` keeps (all threads)."""
    with _CACHE_LOCK:
        stale = [r for _, r in _CACHE.values()]
        _CACHE.clear()
    for r in stale:
        try:
            r.close()
        except Exception:  # noqa: BLE001 -- a context of a finished thread; the OS frees it
            pass


atexit.register(close_cached_renderers)  # free the GL contexts before EGL is torn down


def render_rgb(model: mujoco.MjModel, data: mujoco.MjData, camera: str | int = -1,
               width: int = 640, height: int = 480,
               renderer: mujoco.Renderer | None = None,
               option: mujoco.MjvOption | None = None) -> NDArray[np.uint8]:
    """Render ``data`` from ``camera`` as a fresh uint8 (height, width, 3) RGB array.

    Without ``renderer`` the model's cached renderer (:func:`cached_renderer`) draws it.
    """
    r = cached_renderer(model, width, height) if renderer is None else renderer
    r.update_scene(data, camera=camera, scene_option=option)
    return np.array(r.render(), dtype=np.uint8, copy=True)


def write_png(path: str, image: NDArray[np.uint8]) -> None:
    """Write an RGB uint8 (H, W, 3) array as a PNG file (zlib only, no imaging library)."""
    import struct
    import zlib

    img = np.ascontiguousarray(image, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {img.shape}")
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[r].tobytes() for r in range(h))

    def chunk(tag: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + tag + body
                + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    with open(path, "wb") as fh:
        fh.write(png)
