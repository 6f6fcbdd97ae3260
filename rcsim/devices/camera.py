"""Off-screen camera device: renders a named MuJoCo camera at its own frame rate."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import mujoco
import numpy as np
from mujoco import gl_context

try:  # PyOpenGL comes with mujoco's EGL and OSMesa back-ends
    from OpenGL import GL
except ImportError:  # pragma: no cover
    GL = None

MAX_GEOM = 10000  # mujoco.Renderer's default


class _OwnedGLContext(gl_context.GLContext):
    """A GL context its camera frees: its MjrContext first, with the context current. Freed
    by the garbage collector in any order, an MjrContext deletes its GL objects by name in
    whatever context is current — another camera's framebuffer (its frames came back black)."""

    def __del__(self) -> None:
        pass


class RenderedCamera:
    """An RGB camera rendered with MuJoCo's off-screen renderer (MUJOCO_GL=egl headless).

    A frame is two halves: `snapshot` copies the state's geometry into a scene (needs the
    live data) and `render` rasterises it, so that the state of an exposure's start can be
    kept while the physics goes on.
    """

    def __init__(self, model: mujoco.MjModel, camera: str, width: int, height: int,
                 hidden: Sequence[int] = ()):  # fmt: skip
        """`hidden`: geoms left out of this camera's renders (ones it cannot see)."""
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(
                f"camera {camera!r}: {width}x{height} exceeds the off-screen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self.model = model
        self.camera_id = model.camera(camera).id
        self.width, self.height = width, height
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.camera_id
        self._option = mujoco.MjvOption()
        self.hidden = np.asarray(hidden, dtype=int)
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._free: list[mujoco.MjvScene] = []  # scenes rendered and ready for reuse
        self._gl = _OwnedGLContext(width, height)
        self._gl.make_current()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._rgba = (
            np.empty((height, width, 4), dtype=np.uint8)
            if model.vis.quality.offsamples == 0 and GL is not None
            else None
        )
        self.frames = 0

    def snapshot(self, data: mujoco.MjData, count: bool = True) -> mujoco.MjvScene:
        """The geometry of the current state, to `render` later. `count`: a frame of its
        own (not the first sample of an exposure)."""
        scene = self._free.pop() if self._free else mujoco.MjvScene(self.model, MAX_GEOM)
        rgba = self.model.geom_rgba
        alpha = rgba[self.hidden, 3].copy()
        rgba[self.hidden, 3] = 0.0  # a geom of alpha 0 is left out of the scene
        mujoco.mjv_updateScene(self.model, data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, scene)  # fmt: skip
        rgba[self.hidden, 3] = alpha
        self.frames += count
        return scene

    def render(self, scene: mujoco.MjvScene) -> np.ndarray:
        """The (H, W, 3) uint8 RGB frame of a snapshot; row 0 is the image top. The scene
        goes back for reuse."""
        self._gl.make_current()
        mujoco.mjr_render(self._rect, scene, self._context)
        self._free.append(scene)
        if self._rgba is None:
            buffer = np.empty((self.height, self.width, 3), dtype=np.uint8)
            mujoco.mjr_readPixels(buffer, None, self._rect, self._context)
            return buffer[::-1].copy()
        # Mesa reads RGBA ten times as fast as RGB (0.05 against 0.5 ms a 640 x 480 frame:
        # no repacking); a single-sampled buffer is read where it was drawn.
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE,
                        self._rgba)  # fmt: skip
        return cv2.cvtColor(cv2.flip(self._rgba, 0), cv2.COLOR_RGBA2RGB)

    def capture(self, data: mujoco.MjData, count: bool = True) -> np.ndarray:
        """One frame of the current state, now."""
        return self.render(self.snapshot(data, count))

    def close(self) -> None:
        if getattr(self, "_context", None) is None:
            return
        self._gl.make_current()
        self._context.free()
        self._gl.free()
        self._context = None

    def __del__(self) -> None:
        self.close()
