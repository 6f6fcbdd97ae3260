"""What the lens, the sensor and the USB stream do to a rendered frame (issue "robot bed
faithful enough to validate against hardware").

MuJoCo renders an ideal pinhole image. A webcam's frame differs in ways a detector feels:

- the lens: radial distortion (k1, k2) — the render is resampled so that a world point
  lands where the distorted lens would put it — its point spread (a Gaussian: the lens and
  the sensor's demosaicing soften every edge) and vignetting, the brightness falling
  towards the corners;
- the exposure: motion blur, two renders over the exposure time averaged;
- the sensor: gain and read noise (Gaussian, in 8-bit digital numbers);
- the stream: YUYV 4:2:2 (chroma at half the horizontal resolution: the C920's
  uncompressed modes) or MJPEG at a quality.

Each stage is off at its ideal value, so an `ideal` camera gives the render unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from controllers.perception.pinhole import PinholeCamera


@dataclass(frozen=True)
class SensorConfig:
    distortion: tuple[float, float] = (0.0, 0.0)  # k1, k2 of the true lens
    vignetting: float = 0.0  # brightness lost at the image corners (fraction)
    blur_px: float = 0.0  # σ of the optics' point spread (lens, demosaicing), px
    gain: float = 1.0
    noise_dn: float = 0.0  # read noise σ, 8-bit DN
    stream: str = "rgb"  # rgb (none), yuyv (4:2:2 chroma), mjpeg
    jpeg_quality: int = 90  # for mjpeg

    @property
    def ideal(self) -> bool:
        return (
            self.distortion == (0.0, 0.0)
            and self.vignetting == 0.0
            and self.blur_px == 0.0
            and self.gain == 1.0
            and self.noise_dn == 0.0
            and self.stream == "rgb"
        )


class Sensor:
    """Turns pinhole renders (one, or two over the exposure) into the frame the PC gets."""

    def __init__(self, config: SensorConfig, width: int, height: int, fovy_deg: float,
                 rng: np.random.Generator):  # fmt: skip
        self.c, self.rng = config, rng
        self.width, self.height = width, height
        lens = PinholeCamera.from_fov(
            width, height, fovy_deg, (0, 0, 0), distortion=config.distortion
        )
        self._maps = None
        if config.distortion != (0.0, 0.0):
            # For each pixel of the distorted frame, where the pinhole render holds it.
            u, v = np.meshgrid(np.arange(width, dtype=float), np.arange(height, dtype=float))
            xu, yu = lens.undistort((u - lens.cx) / lens.fx, (v - lens.cy) / lens.fy)
            # Fixed-point maps: remap twice as fast, to 1/32 px.
            self._maps = cv2.convertMaps(
                (lens.cx + lens.fx * xu).astype(np.float32),
                (lens.cy + lens.fy * yu).astype(np.float32),
                cv2.CV_16SC2,
            )
        scale = np.full((height, width), config.gain, dtype=np.float32)
        if config.vignetting:
            u, v = np.meshgrid(np.arange(width) - lens.cx, np.arange(height) - lens.cy)
            r2 = (u * u + v * v) / (lens.cx**2 + lens.cy**2)
            scale *= (1.0 - config.vignetting * r2).astype(np.float32)
        # In fixed point (1/1024): integer arithmetic on the frame, saturated as a sensor's.
        self._scale = (
            None
            if np.all(scale == 1.0)
            else cv2.merge([np.round(1024 * scale).astype(np.int16)] * 3)
        )
        self._noise = None
        if config.noise_dn > 0:
            # Twice the frame each way: a frame's noise is a window at a random offset.
            n = rng.normal(0.0, config.noise_dn, size=(2 * height, 2 * width, 3))
            self._noise = np.round(n).astype(np.int16)
        self._psf = config.blur_px

    def draw(self) -> tuple[int, int] | None:
        """A frame's random draws (where its noise window lies), in frame order: made apart
        from `frame` so that frames can be processed anywhere, in any order, with the same
        numbers."""
        if self._noise is None:
            return None
        dy, dx = (int(v) for v in self.rng.integers(0, (self.height, self.width)))
        return dy, dx

    def frame(self, renders: list[np.ndarray], draws: tuple[int, int] | None = None) -> np.ndarray:
        """The (H, W, 3) uint8 RGB frame from renders taken over the exposure, with the
        frame's `draws` (made now when not given)."""
        c = self.c
        if c.ideal and len(renders) == 1:
            return renders[0]
        img = renders[0]
        for k, later in enumerate(renders[1:], start=2):  # the running mean over the exposure
            img = cv2.addWeighted(img, 1.0 - 1.0 / k, later, 1.0 / k, 0.0)
        if self._maps is not None:
            img = cv2.remap(img, *self._maps, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if self._psf:
            img = cv2.GaussianBlur(img, (0, 0), self._psf)
        if self._scale is not None or self._noise is not None:
            f = img.astype(np.int16)
            if self._scale is not None:
                f = cv2.multiply(f, self._scale, scale=1.0 / 1024, dtype=cv2.CV_16S)
            if self._noise is not None:
                dy, dx = self.draw() if draws is None else draws
                window = self._noise[dy : dy + self.height, dx : dx + self.width]
                img = cv2.add(f, window, dtype=cv2.CV_8U)  # saturated at 0 and 255
            else:
                img = cv2.convertScaleAbs(f)  # f ≥ 0: saturated at 255
        if c.stream == "yuyv":  # packed 4:2:2 and back, as the driver hands it over
            img = cv2.cvtColor(cv2.cvtColor(img, cv2.COLOR_RGB2YUV_YUYV), cv2.COLOR_YUV2RGB_YUYV)
        elif c.stream == "mjpeg":
            bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
            ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, c.jpeg_quality])
            if ok:
                img = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        return img
