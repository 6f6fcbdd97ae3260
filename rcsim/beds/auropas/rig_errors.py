"""What a true PTZ rig does that its calibrated model does not (issue 34, part 3).

The surveillance PC works with Table 5.1's calibration (`maps.calibrated`); the rigs in
the world differ from it by what a `rig_errors` section sets, each off at its default:

- the X → Z look-up (§5.3.2): the lab maps a ground point to a pan-tilt through a table
  on the pan-tilt grid, "the main source of errors": `looked_up`;
- the rig's pose (base position and height, pan zero's heading, the base's level) and the
  tilt encoder's zero, drawn once a run: `RigTruth`;
- the gears' play between the motors, whose angles the encoders read, and the view:
  `Backlash`, which turns the MuJoCo camera on its body.

The encoders' read-out jitter and drops and the video path act where the bed reads and
renders (rcsim/beds/auropas/bed.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.ptz.coverage import Grid
from rcsim.config.auropas import RigErrorSection, RigSection


def looked_up(aim, grid: Grid, refine: float = 1.0):
    """`aim` (a ground point → the pan-tilt that centres it) through the look-up table on
    `grid` made `refine` times finer each way: the centre of the table's cell the exact
    pan-tilt falls in (§5.3.2)."""
    n = np.maximum(np.round(np.array(grid.shape) * refine), 1)
    lo, step = np.array(grid.lo), (np.array(grid.hi) - np.array(grid.lo)) / n

    def table(point: np.ndarray) -> tuple[float, float]:
        z = np.array(aim(point))
        cell = np.clip(np.floor((z - lo) / step), 0, n - 1)
        pan, tilt = lo + (cell + 0.5) * step
        return float(pan), float(tilt)

    return table


@dataclass(frozen=True)
class RigTruth:
    """One rig as it stands, against its calibration: the spec with the true base, height
    and heading, the base's lean (roll, pitch; rad) and the tilt encoder's zero (rad:
    what it reads when the tilt is level)."""

    spec: RigSection
    lean: tuple[float, float]
    tilt_zero: float
    refine: float = 1.0  # the look-up table: this many times finer than the patrol grid

    @classmethod
    def draw(cls, spec: RigSection, e: RigErrorSection, rng: np.random.Generator) -> RigTruth:
        """Every draw made whatever the σs, so one error's setting leaves the others'."""
        dx, dy, dh = rng.normal(0.0, 1.0, 3) * e.base_std_m
        dyaw = rng.normal() * e.yaw_std_deg
        roll, pitch = np.radians(rng.normal(0.0, 1.0, 2) * e.level_std_deg)
        zero = math.radians(rng.normal() * e.tilt_zero_std_deg)
        lo, hi = np.log(sorted(e.lookup_refine))
        refine = float(np.exp(rng.uniform(lo, hi)))
        true = spec.model_copy(
            update={
                "base": (spec.base[0] + dx, spec.base[1] + dy),
                "height": spec.height + dh,
                "yaw_deg": spec.yaw_deg + dyaw,
            }
        )
        return cls(true, (float(roll), float(pitch)), zero, refine)

    @property
    def lean_quat(self) -> np.ndarray:
        q = np.zeros(4)
        mujoco.mju_euler2Quat(q, np.array([*self.lean, 0.0]), "xyz")
        return q


class Backlash:
    """The gears' play on each axis (pan, tilt): a play operator. The output stays where
    it is until the motor has taken up half the play either side of it, then follows it."""

    def __init__(self, width_deg: tuple[float, float], motor: np.ndarray):
        self.half = 0.5 * np.radians(width_deg)
        self.output = np.array(motor, dtype=float)

    def __call__(self, motor: np.ndarray) -> np.ndarray:
        """The output's angle less the motor's (rad, (2,)) after the motor's move."""
        self.output = np.clip(self.output, motor - self.half, motor + self.half)
        return self.output - motor


class PlayedView:
    """Turns a rig's MuJoCo camera by the play between the tilt motor's frame and the
    view: the tilt play about the tilt axis, the pan play about the pan axis, each
    through its own pivot (the tilt body's origin; D behind it)."""

    def __init__(self, model: mujoco.MjModel, cam_id: int, offset: float):
        self.model, self.cam = model, cam_id
        self.pos0 = model.cam_pos[cam_id].copy()
        self.quat0 = model.cam_quat[cam_id].copy()
        self.offset = offset

    def apply(self, play: np.ndarray, tilt: float) -> None:
        """`play` (pan, tilt) rad; `tilt` the tilt joint's angle (it sets where the pan
        axis lies in the tilt body's frame)."""
        d_pan, d_tilt = play
        q_tilt, q_pan = np.zeros(4), np.zeros(4)
        mujoco.mju_axisAngle2Quat(q_tilt, np.array([0.0, 1.0, 0.0]), d_tilt)
        s, c = math.sin(tilt), math.cos(tilt)
        axis = np.array([-s, 0.0, c])  # the pan axis in the tilt body's frame
        pivot = -self.offset * np.array([c, 0.0, s])
        mujoco.mju_axisAngle2Quat(q_pan, axis, d_pan)
        pos = np.zeros(3)
        mujoco.mju_rotVecQuat(pos, self.pos0, q_tilt)
        turned = np.zeros(3)
        mujoco.mju_rotVecQuat(turned, pos - pivot, q_pan)
        q, quat = np.zeros(4), np.zeros(4)
        mujoco.mju_mulQuat(q, q_pan, q_tilt)
        mujoco.mju_mulQuat(quat, q, self.quat0)
        self.model.cam_pos[self.cam] = pivot + turned
        self.model.cam_quat[self.cam] = quat
