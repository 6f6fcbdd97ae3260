"""Pinhole camera model: intrinsics, extrinsics, projection and back-projection.

Conventions follow the camera frame the lab's calibration uses (and MuJoCo's): x to the
image right, y to the image top, looking along -z. Pixel coordinates (u, v) are in the
image's index frame: u along columns, v along rows (down), the centre of pixel (i, j) at
(u, v) = (j, i).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class PinholeCamera:
    """A calibrated camera: focal lengths and principal point (px), pose in the world."""

    fx: float
    fy: float
    cx: float
    cy: float
    position: np.ndarray  # (3,) camera centre in world coordinates, m
    rotation: np.ndarray  # (3, 3) columns: camera x, y, z axes in world coordinates
    width: int
    height: int
    # Radial lens distortion (Brown): x_d = x_u (1 + k1 r² + k2 r⁴) on normalised
    # coordinates; a calibration's estimate, or the true lens in a render.
    k1: float = 0.0
    k2: float = 0.0

    @classmethod
    def from_fov(
        cls,
        width: int,
        height: int,
        fovy_deg: float,
        position: tuple[float, float, float],
        rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0),
        distortion: tuple[float, float] = (0.0, 0.0),
    ) -> PinholeCamera:
        """Square pixels, principal point at the image centre, vertical field of view."""
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height}")
        if not 0.0 < fovy_deg < 180.0:
            raise ValueError(f"fovy_deg must lie in (0, 180), got {fovy_deg}")
        f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
        rot = Rotation.from_euler("xyz", rpy_deg, degrees=True).as_matrix()
        return cls(
            fx=f,
            fy=f,
            cx=(width - 1) / 2.0,
            cy=(height - 1) / 2.0,
            position=np.asarray(position, dtype=float),
            rotation=rot,
            width=width,
            height=height,
            k1=float(distortion[0]),
            k2=float(distortion[1]),
        )

    def distort(self, xn: np.ndarray, yn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised undistorted coordinates to distorted ones."""
        r2 = xn * xn + yn * yn
        f = 1.0 + self.k1 * r2 + self.k2 * r2 * r2
        return xn * f, yn * f

    def undistort(self, xd: np.ndarray, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised distorted coordinates to undistorted ones (fixed-point iteration, as
        OpenCV's undistortPoints; converged to < 1e-9 for |k| r² < 0.3)."""
        if self.k1 == 0.0 and self.k2 == 0.0:
            return xd, yd
        xu, yu = xd.copy(), yd.copy()
        for _ in range(20):
            r2 = xu * xu + yu * yu
            f = 1.0 + self.k1 * r2 + self.k2 * r2 * r2
            xu, yu = xd / f, yd / f
        return xu, yu

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) to pixel coordinates (n, 2); points behind give NaN."""
        pc = (np.atleast_2d(points) - self.position) @ self.rotation
        depth = -pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xn, yn = self.distort(pc[:, 0] / depth, -pc[:, 1] / depth)
            u = self.cx + self.fx * xn
            v = self.cy + self.fy * yn
        uv = np.stack([u, v], axis=1)
        uv[depth <= 0] = np.nan
        return uv

    def pixel_to_plane(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Pixel coordinates (n, 2) to the points (n, 2) where their rays meet z = const."""
        uv = np.atleast_2d(uv)
        xn, yn = self.undistort((uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy)
        rays_c = np.stack([xn, -yn, -np.ones(len(uv))], axis=1)
        rays_w = rays_c @ self.rotation.T
        t = (z - self.position[2]) / rays_w[:, 2]
        return self.position[:2] + t[:, None] * rays_w[:, :2]
