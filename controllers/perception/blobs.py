"""Blob detection of e-puck markers in global-eye images (thesis §4.5.1).

Each robot carries a blue disc with a black dot towards its front. A marker is an outer
contour of the blue mask; its filled area gives the marker centre, the dark pixels inside
it (darker than a threshold, or than a fraction of the marker's own blue) the dot, and
the direction from centre to dot the heading. Both are back-projected onto the marker
plane with the calibrated camera, so the heading is measured on the platform, not in the
image. `colour_blobs` is the plain colour-blob finder the PTZ cameras use (AuRoPaS), where
the marker is seen obliquely and only its presence counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from controllers.perception.pinhole import PinholeCamera


@dataclass(frozen=True)
class BlobDetection:
    """One robot marker found in an image, in world (platform) coordinates."""

    x: float
    y: float
    theta: float
    u: float  # pixel column of the marker centre
    v: float  # pixel row of the marker centre
    area_px: int


@dataclass(frozen=True)
class BlobDetectorConfig:
    """Colour thresholds (RGB, 0-255) and size limits of a marker (values: the scenario)."""

    blue_lower: tuple[int, int, int]
    blue_upper: tuple[int, int, int]
    dark_max: int  # a dot pixel has every channel at or below this
    min_area_px: int
    max_area_px: int
    min_dot_px: int
    border_px: int  # markers this close to the image edge may be cut off: dropped
    # A dot pixel is also at or below this fraction of its marker's median blue: under
    # uneven light a dim marker's blue nears a fixed dark threshold. None: dark_max alone.
    dark_fraction: float | None = None
    # A blue pixel's blue also exceeds its red and green by this (its hue, not only its
    # level: a dim grey passes the bounds alone). None: the bounds alone.
    blue_margin: int | None = None


class BlobDetector:
    """Finds e-puck markers in an RGB image and returns their platform poses."""

    def __init__(self, camera: PinholeCamera, marker_height: float, config: BlobDetectorConfig):
        self.camera = camera
        self.marker_height = marker_height
        self.config = config
        self._lower = np.array(config.blue_lower, dtype=np.uint8)
        self._upper = np.array(config.blue_upper, dtype=np.uint8)

    def detect(self, image: np.ndarray) -> list[BlobDetection]:
        """All markers in an (H, W, 3) uint8 RGB image, in contour order."""
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(
                f"expected an (H, W, 3) uint8 RGB image, got {image.shape} {image.dtype}"
            )
        cfg = self.config
        blue = cv2.inRange(image, self._lower, self._upper)
        if cfg.blue_margin is not None:
            r, g, b = cv2.split(image)
            excess = cv2.subtract(b, cv2.max(r, g))  # saturates at 0
            blue &= cv2.compare(excess, cfg.blue_margin, cv2.CMP_GE)
        contours, _ = cv2.findContours(blue, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        centres, dots, areas = [], [], []
        for contour in contours:
            x0, y0, w, h = cv2.boundingRect(contour)
            if w * h < cfg.min_area_px:
                continue
            b = cfg.border_px
            if x0 < b or y0 < b or x0 + w > image.shape[1] - b or y0 + h > image.shape[0] - b:
                continue  # a marker cut by the image edge has a biased centre
            filled = np.zeros((h, w), dtype=np.uint8)
            cv2.drawContours(filled, [contour], -1, 255, thickness=cv2.FILLED, offset=(-x0, -y0))
            m = cv2.moments(filled, binaryImage=True)
            area = m["m00"]
            if not cfg.min_area_px <= area <= cfg.max_area_px:
                continue
            roi = image[y0 : y0 + h, x0 : x0 + w]
            is_blue = blue[y0 : y0 + h, x0 : x0 + w] > 0
            dark_max = cfg.dark_max
            if cfg.dark_fraction is not None:
                dark_max = min(dark_max, cfg.dark_fraction * np.median(roi[..., 2][is_blue]))
            # The dot: dark, inside the marker, and not itself blue (a dim marker's shaded
            # rim may be both when the blue bound sits below the dark one).
            inside = (filled > 0) & ~is_blue
            brightest = roi.max(axis=2)
            dark = (brightest <= dark_max) & inside
            n_dot = int(dark.sum())
            if n_dot < cfg.min_dot_px:
                # At a low resolution the blue rim beyond the dot breaks and the dot falls
                # outside the contour: the disc's convex hull holds it again.
                filled[:] = 0
                hull = cv2.convexHull(contour)
                cv2.drawContours(filled, [hull], -1, 255, thickness=cv2.FILLED, offset=(-x0, -y0))
                m = cv2.moments(filled, binaryImage=True)
                area = m["m00"]
                dark = (brightest <= dark_max) & (filled > 0) & ~is_blue
                n_dot = int(dark.sum())
            if n_dot < cfg.min_dot_px or not area:
                continue  # no heading without the dot: not a marker we can use
            rows, cols = np.nonzero(dark)
            centres.append((x0 + m["m10"] / area, y0 + m["m01"] / area))
            dots.append((x0 + cols.mean(), y0 + rows.mean()))
            areas.append(int(area))
        if not centres:
            return []
        centre_xy = self.camera.pixel_to_plane(np.array(centres), self.marker_height)
        dot_xy = self.camera.pixel_to_plane(np.array(dots), self.marker_height)
        heading = np.arctan2(dot_xy[:, 1] - centre_xy[:, 1], dot_xy[:, 0] - centre_xy[:, 0])
        return [
            BlobDetection(float(p[0]), float(p[1]), float(th), float(c[0]), float(c[1]), a)
            for p, th, c, a in zip(centre_xy, heading, centres, areas, strict=True)
        ]


@dataclass(frozen=True)
class MarkerBlob:
    u: float  # pixel column of the blob's centroid
    v: float  # pixel row
    area_px: float
    cut: bool  # touches the image border


def colour_blobs(
    image: np.ndarray, lower: tuple[int, int, int], upper: tuple[int, int, int], min_px: int
) -> list[MarkerBlob]:
    """Blobs of the marker colour (RGB bounds) of at least `min_px` pixels."""
    mask = cv2.inRange(image, np.array(lower, np.uint8), np.array(upper, np.uint8))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    h, w = mask.shape
    out = []
    for c in contours:
        area = cv2.contourArea(c)
        if area < min_px:
            continue
        m = cv2.moments(c)
        x, y, bw, bh = cv2.boundingRect(c)
        cut = x <= 0 or y <= 0 or x + bw >= w or y + bh >= h
        out.append(MarkerBlob(m["m10"] / m["m00"], m["m01"] / m["m00"], area, cut))
    return out
