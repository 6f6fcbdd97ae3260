"""The lab's links: the DSM2 transmitter (commands) and the Vicon system (poses)."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from rcsim.devices.helicopter import INPUT_HIGH, INPUT_LOW


@dataclass(frozen=True)
class Dsm2Config:
    """The link's settings (values: the scenario's `dsm2` section)."""

    rate: float  # Hz: a frame every 20 ms (thesis §6.2)
    resolution: int  # steps per channel over its range (DSM2: 10 bit)
    drop_probability: float  # frames lost; the receiver holds the last one
    failsafe_hold: float = 1.0  # s without a frame before the receiver's failsafe


THROTTLE_BIND = INPUT_LOW[2]  # the throttle's failsafe position, set at binding: low


class Dsm2Link:
    """Stick values as the receiver gets them: quantised, at the frame rate, maybe lost.

    The mCX2's Spektrum receiver holds the last frame through lost ones; after
    `failsafe_hold` s without a frame (a *hold*) its SmartSafe failsafe moves the throttle
    to its bind position (low) and holds the other channels at their last command, until
    a frame gets through again (Spektrum, "SmartSafe": "if the signal is lost, the
    throttle will go to its preset failsafe position (low throttle), while all other
    channels will hold their last command")."""

    def __init__(self, config: Dsm2Config, rng: np.random.Generator):
        if not 0.0 <= config.drop_probability < 1.0:
            raise ValueError("drop_probability must lie in [0, 1)")
        self.config, self.rng = config, rng
        self.received = np.array([0.0, 0.0, 0.0, 0.0])
        self.dropped = 0
        self.silent = 0  # frames in a row that did not arrive
        self.failsafe = False
        self.failsafes: list[float] = []  # frames (counted from the link's first) it began at
        self.frames = 0

    def quantise(self, u: np.ndarray) -> np.ndarray:
        span = INPUT_HIGH - INPUT_LOW
        steps = self.config.resolution - 1
        u = np.clip(np.asarray(u, dtype=float), INPUT_LOW, INPUT_HIGH)
        return INPUT_LOW + np.round((u - INPUT_LOW) / span * steps) / steps * span

    def send(self, u: np.ndarray | None) -> np.ndarray:
        """Transmit one frame (None: the PC sends none this period); returns what the
        receiver now holds."""
        self.frames += 1
        if u is not None and self.rng.random() < self.config.drop_probability:
            self.dropped += 1
            u = None
        if u is not None:
            self.silent, self.failsafe = 0, False
            self.received = self.quantise(u)
            return self.received
        self.silent += 1
        if not self.failsafe and self.silent / self.config.rate >= self.config.failsafe_hold - 1e-9:
            self.failsafe = True
            self.failsafes.append(self.frames)
            self.received = self.received.copy()
            self.received[2] = THROTTLE_BIND
        return self.received


@dataclass(frozen=True)
class DelayConfig:
    latency: float  # s, mean
    jitter: float  # s, σ of the latency (truncated at 0)
    drop_probability: float


class DelayLink:
    """Messages (a camera's frames, the robots' references) delivered after a random
    latency, some lost; order is kept (a USB or serial stream does not overtake itself)."""

    def __init__(self, config: DelayConfig, rng: np.random.Generator):
        self.config, self.rng = config, rng
        self._queue: deque[tuple[float, object]] = deque()
        self.sent = self.dropped = 0
        self.latencies: list[float] = []  # s, of each delivered message

    @property
    def ideal(self) -> bool:
        c = self.config
        return c.latency == 0.0 and c.jitter == 0.0 and c.drop_probability == 0.0

    def send(self, t: float, item) -> None:
        c = self.config
        self.sent += 1
        if c.drop_probability and self.rng.random() < c.drop_probability:
            self.dropped += 1
            return
        lat = max(0.0, c.latency + (c.jitter * self.rng.standard_normal() if c.jitter else 0.0))
        due = t + lat
        if self._queue and due < self._queue[-1][0]:
            due = self._queue[-1][0]  # behind the message before it
        self.latencies.append(due - t)
        self._queue.append((due, item))

    def receive(self, t: float) -> list:
        """Every message delivered by time t, oldest first."""
        out = []
        while self._queue and self._queue[0][0] <= t + 1e-12:
            out.append(self._queue.popleft()[1])
        return out

    def report(self) -> dict:
        lat = np.array(self.latencies) if self.latencies else np.zeros(1)
        return {
            "sent": self.sent,
            "dropped": self.dropped,
            "latency_ms": {
                "mean": round(1e3 * float(lat.mean()), 3),
                "max": round(1e3 * float(lat.max()), 3),
            },
        }


@dataclass(frozen=True)
class ViconConfig:
    """Vicon's settings (values: the scenario's `vicon` section)."""

    rate: float  # Hz (the system gives up to 240 Hz; the lab used 50, §6.2)
    position_noise: float  # m, std
    yaw_noise: float  # rad, std
    latency: float  # s, from exposure to the controller
    latency_jitter: float = 0.0  # s, σ (truncated at 0)
    dropout_probability: float = 0.0  # a frame without the body (markers occluded)
    outlier_probability: float = 0.0  # a frame with a mislabelled marker: the pose jumps
    outlier_m: float = 0.0  # how far an outlier's position lies off (a random direction)


class Vicon:
    """Poses (x, y, z, ψ) sampled at the frame rate, with noise, delivered after a latency
    (with jitter); some frames lost, some with an outlier."""

    def __init__(self, config: ViconConfig, rng: np.random.Generator):
        if config.rate <= 0 or config.rate > 240 or config.latency < 0:
            raise ValueError("Vicon: rate in (0, 240] Hz and a non-negative latency")
        self.config, self.rng = config, rng
        delay = DelayConfig(config.latency, config.latency_jitter, config.dropout_probability)
        self._link = DelayLink(delay, rng)
        self.outliers = 0

    def capture(self, t: float, pose: np.ndarray) -> None:
        c = self.config
        noise = self.rng.normal(0.0, [c.position_noise] * 3 + [c.yaw_noise])
        if c.outlier_probability and self.rng.random() < c.outlier_probability:
            direction = self.rng.standard_normal(3)
            noise[:3] += c.outlier_m * direction / np.linalg.norm(direction)
            self.outliers += 1
        self._link.send(t, (t, np.asarray(pose, dtype=float) + noise))

    @property
    def steady(self) -> bool:
        """Every frame arrives its fixed latency after its exposure."""
        return self.config.latency_jitter == 0.0

    def receive(self, t: float) -> tuple[float, np.ndarray] | None:
        """The newest (exposure time, pose) delivered since the last call (None: none)."""
        delivered = self._link.receive(t)
        return delivered[-1] if delivered else None

    def report(self) -> dict:
        return {**self._link.report(), "outliers": self.outliers}
