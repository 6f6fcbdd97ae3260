"""Off-screen camera device: renders a named MuJoCo camera at its own frame rate."""

from __future__ import annotations

import mujoco
import numpy as np


class RenderedCamera:
    """An RGB camera rendered with MuJoCo's off-screen renderer (MUJOCO_GL=egl headless)."""

    def __init__(self, model: mujoco.MjModel, camera: str, width: int, height: int):
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(
                f"camera {camera!r}: {width}x{height} exceeds the off-screen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self.camera_id = model.camera(camera).id
        self.width, self.height = width, height
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self.frames = 0

    def capture(self, data: mujoco.MjData, count: bool = True) -> np.ndarray:
        """One (H, W, 3) uint8 RGB frame of the current state; row 0 is the image top.
        `count`: a frame of its own (not the first sample of an exposure)."""
        self._renderer.update_scene(data, camera=self.camera_id)
        self.frames += count
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()
