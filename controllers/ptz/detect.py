"""Evader markers in a PTZ image (thesis §5.4.3): OpenCV blobs of the marker's colour; a
detection needs at least half of the marker in the image.

A blob clear of the image border is a whole marker. One cut by the border counts when
its area is at least half the area a whole marker has there: the marker disc (radius r
at height h) seen from the calibrated camera at that pixel's ray, π (f r / d)² |cos i|
with d the distance and i the angle between the ray and the disc's normal.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.perception.blobs import MarkerBlob
from controllers.ptz.camera import PTZCamera


def whole_marker_px(
    cam: PTZCamera, pan: float, tilt: float, uv: tuple[float, float], size: tuple[int, int],
    radius: float, height: float,
) -> float:  # fmt: skip
    """The pixel area of a whole marker whose centre images at uv (image size (w, h))."""
    w, h = size
    hfov, vfov = cam.fov
    x = (uv[0] + 0.5 - w / 2) / (w / 2) * math.tan(hfov / 2)
    y = (h / 2 - uv[1] - 0.5) / (h / 2) * math.tan(vfov / 2)
    c, d = cam.rays(pan, tilt, np.array([[x, y]]))
    d = d[0] / np.linalg.norm(d[0])
    if d[2] >= -1e-6:
        return math.inf
    dist = (height - c[2]) / d[2]
    f_px = (h / 2) / math.tan(vfov / 2)
    return math.pi * (f_px * radius / dist) ** 2 * abs(d[2])


def count_markers(
    blobs: list[MarkerBlob], cam: PTZCamera, pan: float, tilt: float, size: tuple[int, int],
    radius: float, height: float,
) -> int:  # fmt: skip
    """Markers at least half in the image."""
    n = 0
    for b in blobs:
        if not b.cut or b.area_px >= 0.5 * whole_marker_px(
            cam, pan, tilt, (b.u, b.v), size, radius, height
        ):
            n += 1
    return n
