"""Offscreen rendering: headless GL set-up and the renderer factory.

This module imports mujoco only inside functions: ``setup_headless_gl`` must run before the
first ``import mujoco``, which reads MUJOCO_GL once.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = [
    "RenderingUnavailableError",
    "SceneRenderer",
    "headless_backend",
    "import_mujoco",
    "make_renderer",
    "setup_headless_gl",
]


class RenderingUnavailableError(RuntimeError):
    """No OpenGL backend could create an offscreen context."""


def headless_backend() -> str | None:
    """The offscreen GL backend this machine can load: ``"egl"``, else ``"osmesa"``, else None."""
    import ctypes.util

    if ctypes.util.find_library("EGL"):
        return "egl"
    if ctypes.util.find_library("OSMesa"):
        return "osmesa"
    return None


def setup_headless_gl() -> None:
    """Without a display and with MUJOCO_GL unset, choose EGL for MuJoCo, or OSMesa where no
    EGL library is found.

    Must run before ``mujoco`` is first imported (``stable_support.envs`` calls it on import).
    """
    if "MUJOCO_GL" in os.environ or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    backend = headless_backend()
    if backend is not None:
        os.environ["MUJOCO_GL"] = backend
        os.environ.setdefault("PYOPENGL_PLATFORM", backend)


def import_mujoco():
    """``import mujoco``, turning a GL back-end failure at import into a clear error."""
    try:
        import mujoco
    except (ImportError, AttributeError, RuntimeError, OSError) as exc:
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise RenderingUnavailableError(
            f"importing mujoco failed with MUJOCO_GL={backend}: {type(exc).__name__}: {exc}. Headless machines "
            "need MUJOCO_GL=egl (libEGL, e.g. Mesa's libegl1 and libgl1-mesa-dri) or MUJOCO_GL=osmesa "
            "(libosmesa6); unset MUJOCO_GL to let stable_support choose."
        ) from exc
    return mujoco


def _backend_at_import() -> str | None:
    """The MUJOCO_GL value mujoco read when it was imported (None if unknown)."""
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # pragma: no cover - other mujoco layouts
        return None
    return getattr(gl_context, "_MUJOCO_GL", None)


def make_renderer(model, width: int, height: int):
    """A ``mujoco.Renderer`` of the requested size; the offscreen framebuffer grows to fit.

    Raises RenderingUnavailableError naming MUJOCO_GL=egl and MUJOCO_GL=osmesa when no
    context can be made.
    """
    import mujoco

    model.vis.global_.offwidth = max(model.vis.global_.offwidth, int(width))
    model.vis.global_.offheight = max(model.vis.global_.offheight, int(height))
    try:
        return mujoco.Renderer(model, height=int(height), width=int(width))
    except Exception as exc:  # the backends raise several kinds of error
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        chosen = _backend_at_import()
        if chosen is not None and chosen != backend.lower():
            raise RenderingUnavailableError(
                f"offscreen rendering failed: mujoco was imported with MUJOCO_GL={chosen or '(unset)'} before "
                f"stable_support.envs chose {backend}. Set MUJOCO_GL=egl (or osmesa) in the environment before "
                f"Python starts, or import stable_support.envs before mujoco. ({exc})"
            ) from exc
        raise RenderingUnavailableError(
            f"offscreen rendering failed with MUJOCO_GL={backend}: {exc}. Headless machines need "
            "MUJOCO_GL=egl (libEGL, e.g. Mesa's libegl1 and libgl1-mesa-dri) or MUJOCO_GL=osmesa "
            "(libosmesa6); set it before Python starts."
        ) from exc


_RESOURCE_COUNTS = ("ntex", "nmesh", "nskin", "nflex", "nhfield", "ngeom", "ncam", "nlight")
"""What a rendering context holds for a model (or sizes by it): a new model may reuse the
context when these agree and its textures are the same."""


class SceneRenderer:
    """Offscreen frames of one model from one camera: RGB or depth, with optional decorations
    added to the scene before rendering. The GL context is made on the first frame."""

    def __init__(self, model, width: int, height: int, camera, shadows: bool, depth: bool):
        self.model, self.width, self.height = model, width, height
        self.camera, self.shadows, self.depth = camera, shadows, depth
        self._renderer = None

    def set_model(self, model) -> bool:
        """Render ``model`` from now on, keeping the GL context and its uploaded textures and
        uploading only the meshes, when it shares the current model's textures and resource
        counts (as a new polygon in the same scene does); False (nothing changed) otherwise.
        Making a rendering context costs 30 to 60 steady frames with software GL."""
        import mujoco

        r = self._renderer
        if r is None:
            self.model = model
            return True
        old = self.model
        same = (
            all(getattr(old, k) == getattr(model, k) for k in _RESOURCE_COUNTS)
            and np.array_equal(old.tex_data, model.tex_data)
            and hasattr(r, "_model")
            and hasattr(r, "_mjr_context")
        )
        if not same:
            return False
        for name in ("offwidth", "offheight"):
            setattr(model.vis.global_, name, getattr(old.vis.global_, name))
        self.model = model
        r._model = model
        if r._gl_context:
            r._gl_context.make_current()
        for mesh in range(model.nmesh):
            mujoco.mjr_uploadMesh(model, r._mjr_context, mesh)
        return True

    def render(self, data, decorate=None, env=None):
        """A frame of ``data``; ``decorate(scene, env)`` may append geoms to the scene first."""
        import mujoco

        if self._renderer is None:
            self._renderer = make_renderer(self.model, self.width, self.height)
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self.shadows)
        r = self._renderer
        r.update_scene(data, camera=self.camera)
        if decorate is not None:
            decorate(r.scene, env)
        if not self.depth:
            return r.render()
        r.enable_depth_rendering()
        try:
            return r.render()
        finally:
            r.disable_depth_rendering()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
