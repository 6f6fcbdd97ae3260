"""The PTZ camera's geometry from its calibration (thesis §5.3.2, Table 5.1): where the
optical centre is and where it looks for pan φ and tilt ψ, the field of view projected onto
the ground plane (a polygon, clipped where the view reaches the horizon), the ground
point of the image centre, and the pan-tilt that centres a ground point.

Frames: the rig stands at `base` (x, y on the ground plane z = 0) with its pan zero along
`yaw`. The pan axis is vertical; the tilt axis is horizontal, D in front of the pan axis at
height H; ψ > 0 turns the view down (a depression angle). The optical centre sits at
(x_off, y_off, z_off) in the tilt frame and looks along its +x, image up along its +z —
the same chain as models/ptz_camera/ptz_camera.xml, built here from the numbers alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.common.angles import wrap


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class PTZCamera:
    """A calibrated pan-tilt camera (metres, radians)."""

    base: tuple[float, float]
    yaw: float  # heading of pan zero in the world
    height: float  # H: tilt axis above the ground plane
    offset: float  # D: tilt axis in front of the pan axis
    optical: tuple[float, float, float]  # (x_off, y_off, z_off) in the tilt frame
    focal: float  # λ, m
    sensor: tuple[float, float]  # sensor width, height, m
    max_range: float = 20.0  # m: the view is cut this far away (the horizon)

    @property
    def fov(self) -> tuple[float, float]:
        """Horizontal and vertical field of view (rad) of the pinhole (fixed zoom)."""
        w, h = self.sensor
        return 2 * math.atan(w / (2 * self.focal)), 2 * math.atan(h / (2 * self.focal))

    def frame(self, pan: float, tilt: float) -> tuple[np.ndarray, np.ndarray]:
        """(optical centre (3,), rotation (3, 3)) whose columns are the view direction,
        image left and image up in world coordinates."""
        r_pan = _rz(self.yaw + pan)
        r_tilt = r_pan @ _ry(tilt)
        axis = np.array([*self.base, 0.0]) + np.array([0.0, 0.0, self.height])
        axis = axis + r_pan @ np.array([self.offset, 0.0, 0.0])
        return axis + r_tilt @ np.asarray(self.optical, dtype=float), r_tilt

    def rays(self, pan: float, tilt: float, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World directions (n, 3) of image points xy (n, 2) given as tangents of the angles
        right of and above the optical axis (x = ±tan(hfov/2) at the image edges)."""
        c, r = self.frame(pan, tilt)
        xy = np.atleast_2d(xy)
        d = r[:, 0][None] - xy[:, :1] * r[:, 1][None] + xy[:, 1:] * r[:, 2][None]
        return c, d

    def _down_limit(self) -> float:
        """The least downward component a ray needs to meet the ground within max_range."""
        return -self.height / self.max_range

    def footprint(self, pan: float, tilt: float) -> np.ndarray:
        """The image rectangle projected onto z = 0: a convex polygon (k, 2), k ≤ 5 (empty
        when the whole view is above the horizon). Rays meeting the ground farther than
        `max_range` are cut there (Sutherland–Hodgman on the linear condition d_z ≤ −H/R)."""
        tx, ty = (math.tan(a / 2) for a in self.fov)
        corners = np.array([[-tx, -ty], [tx, -ty], [tx, ty], [-tx, ty]])
        c, r = self.frame(pan, tilt)

        # d_z of the ray through (x, y) is linear: r[2,0] − x r[2,1] + y r[2,2].
        def dz(p):
            return r[2, 0] - p[0] * r[2, 1] + p[1] * r[2, 2]

        lim = self._down_limit()
        poly: list[np.ndarray] = []
        for k in range(4):
            p, q = corners[k], corners[(k + 1) % 4]
            fp, fq = dz(p) - lim, dz(q) - lim
            if fp <= 0:
                poly.append(p)
            if (fp <= 0) != (fq <= 0):
                poly.append(p + (q - p) * fp / (fp - fq))
        if len(poly) < 3:
            return np.zeros((0, 2))
        _, d = self.rays(pan, tilt, np.array(poly))
        t = -c[2] / d[:, 2]
        return c[None, :2] + t[:, None] * d[:, :2]

    def centre_ground(self, pan: float, tilt: float) -> np.ndarray | None:
        """Where the image centre's ray meets the ground (2,), None above the horizon."""
        c, r = self.frame(pan, tilt)
        d = r[:, 0]
        if d[2] > self._down_limit():
            return None
        return c[:2] - c[2] / d[2] * d[:2]

    def sees(self, pan: float, tilt: float, points: np.ndarray) -> np.ndarray:
        """Which ground points (n, 2) lie in the image (the pinhole, not the polygon)."""
        c, r = self.frame(pan, tilt)
        p = np.c_[np.atleast_2d(points), np.zeros(len(np.atleast_2d(points)))] - c
        local = p @ r  # (forward, left, up)
        ahead = local[:, 0] > 1e-9
        tx, ty = (math.tan(a / 2) for a in self.fov)
        with np.errstate(divide="ignore", invalid="ignore"):
            x, y = -local[:, 1] / local[:, 0], local[:, 2] / local[:, 0]
        dist = np.hypot(p[:, 0], p[:, 1])
        return ahead & (np.abs(x) <= tx) & (np.abs(y) <= ty) & (dist <= self.max_range)

    def pan_tilt_for(self, point: np.ndarray, iterations: int = 20) -> tuple[float, float]:
        """The (pan, tilt) whose image centre falls on the ground point (2,): Newton's
        method from the answer without offsets (the offsets shift it by a few degrees)."""
        p = np.array([point[0], point[1], 0.0])
        rel = p[:2] - np.asarray(self.base)
        pan = wrap(math.atan2(rel[1], rel[0]) - self.yaw)
        tilt = math.atan2(self.height, max(np.hypot(*rel) - self.offset, 1e-6))
        z = np.array([pan, tilt])
        for _ in range(iterations):
            g = self._aim_error(z, p)
            if np.max(np.abs(g)) < 1e-12:
                break
            h = 1e-6
            jac = np.column_stack([(self._aim_error(z + h * e, p) - g) / h for e in np.eye(2)])
            z = z - np.linalg.solve(jac, g)
        return float(wrap(z[0])), float(z[1])

    def _aim_error(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """How far off the optical axis p is, as (left, up) tangents."""
        c, r = self.frame(z[0], z[1])
        local = (p - c) @ r
        return np.array([local[1] / local[0], local[2] / local[0]])
