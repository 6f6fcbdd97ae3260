"""Helicopter device: the mCX2's rotors, flybar, drag and heading-hold gyro (plant side).

Stick inputs u = (ux, uy, uz, uψ) ∈ [−1, 1]² × [0, 1] × [−0.4, 0.4] become the body forces
and moments of the MuJoCo model (models/mcx2), whose rigid-body dynamics then do the rest:

- thrust along body z follows m b_z u_z through the rotors' first-order lag;
- the cyclic tilts the rotor disc: a flybar-stabilised attitude response (2nd order,
  ω_fb, ζ_fb) towards the tilt whose thrust gives b_x u_x forward and b_y u_y leftward at
  hover, up to `max_tilt` (the cyclic's authority), so pitch and roll exist here although
  the MPC's model (6.5) neglects them; tilting costs lift, which (6.5) does not know;
- drag m (k_x ẋ_B, k_y ẏ_B) on the heading-frame horizontal velocities;
- the heading-hold gyro makes ψ̈ = b_ψ u_ψ + k_ψ ψ̇ (6.5);
- optional gusts (`Gusts`): a force and a yaw torque from Ornstein–Uhlenbeck processes;
- effects (6.5) leaves out, off in the model file: a backward cyclic gain of its own (the
  thesis blames the forward/backward asymmetry for its large x error, §6.5.4), the
  battery's sag over a flight, ground effect near the floor, and the cyclic servos'
  backlash (the swash plate's two linear servos, §6.2: a dead band in which a changed
  command moves nothing), and the cyclic's off-axis coupling (its response turned by
  `cyclic_phase` from the axis asked: a misaligned swash plate or the stabiliser bar's
  phase, which models of coaxial micro helicopters with a stabiliser bar carry and
  (6.5) does not — Fankhauser et al., "Modeling and Decoupling Control of the CoaX Micro
  Helicopter", ETH Zurich).

Every number is a `<custom><numeric>` of the model file: one source.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.common.angles import roll_pitch_yaw

BODY = "mcx2"
ACTUATORS = ("thrust", "roll", "pitch", "yaw")
INPUT_LOW = np.array([-1.0, -1.0, 0.0, -0.4])
INPUT_HIGH = np.array([1.0, 1.0, 1.0, 0.4])
LOW, HIGH = tuple(INPUT_LOW.tolist()), tuple(INPUT_HIGH.tolist())


@dataclass(frozen=True)
class PlantParams:
    bx: float
    by: float
    bz: float
    bpsi: float
    kx: float
    ky: float
    kpsi: float
    motor_lag: float
    flybar_frequency: float
    flybar_damping: float
    max_tilt: float
    bx_backward: float = 0.0  # m/s² per unit of −u_x; 0: bx
    battery_sag: float = 0.0  # thrust lost per minute of flight (a fraction)
    ground_effect: bool = False
    servo_backlash: float = 0.0  # the cyclic servos' dead band, in stick units (u_x, u_y)
    cyclic_phase: float = 0.0  # rad: the cyclic's response turned from its axis
    rotor_radius: float = 0.095  # m
    rotor_height: float = 0.035  # m, the rotors' centre above the body's frame

    @classmethod
    def from_model(cls, model: mujoco.MjModel, prefix: str = "") -> PlantParams:
        def num(name: str) -> float:
            return float(model.numeric(prefix + name).data[0])

        return cls(
            num("gain_bx"),
            num("gain_by"),
            num("gain_bz"),
            num("gain_bpsi"),
            num("drag_kx"),
            num("drag_ky"),
            num("yaw_damping"),
            num("motor_lag"),
            num("flybar_frequency"),
            num("flybar_damping"),
            num("max_tilt"),
            num("gain_bx_backward"),
            num("battery_sag"),
            bool(num("ground_effect")),
            num("servo_backlash"),
            num("cyclic_phase"),
            float(model.geom(prefix + "rotor_disc").size[0]),
            float(model.geom(prefix + "rotor_disc").pos[2]),
        )

    def gains(self) -> dict[str, float]:
        """The plant's values of the gains of (6.5), named as the identification names them."""
        return {
            "kx": self.kx,
            "ky": self.ky,
            "kpsi": self.kpsi,
            "bx": self.bx,
            "by": self.by,
            "bz": self.bz,
            "bpsi": self.bpsi,
        }

    @property
    def hover_uz(self) -> float:
        """u_z at which thrust balances gravity: g / b_z (≈ 0.551, §4 of SPEC)."""
        return 9.81 / self.bz


class Gusts:
    """Disturbance: world-frame force (3) and yaw torque, each an Ornstein–Uhlenbeck
    process (stationary std `force_std` horizontally, `vertical_ratio` times it vertically,
    `torque_std`; correlation time `tau`), advanced by its exact discretisation so the
    statistics do not depend on the physics step."""

    def __init__(
        self,
        force_std: float,
        torque_std: float,
        tau: float,
        rng: np.random.Generator,
        vertical_ratio: float = 1.0,
    ):
        if tau <= 0:
            raise ValueError("the gusts' correlation time must be positive")
        self.std = np.array([force_std, force_std, vertical_ratio * force_std, torque_std])
        self.tau, self.rng = tau, rng
        self.value = self.std * rng.standard_normal(4)  # start in the stationary law
        self._dt, self._a, self._b = None, 0.0, np.zeros(4)
        self._draws, self._next = np.zeros((0, 4)), 0

    def advance(self, dt: float) -> np.ndarray:
        if dt != self._dt:  # the physics step: the same every call
            a = math.exp(-dt / self.tau)
            self._dt, self._a, self._b = dt, a, self.std * math.sqrt(1 - a * a)
        if self._next == len(self._draws):  # the stream's next draws, 256 steps at a time
            self._draws, self._next = self.rng.standard_normal((256, 4)), 0
        self.value = self._a * self.value + self._b * self._draws[self._next]
        self._next += 1
        return self.value


class HelicopterPlant:
    """One helicopter's plant: call `apply(u, dt)` every physics step (or control tick)."""

    def __init__(self, model: mujoco.MjModel, prefix: str = "", gusts: Gusts | None = None):
        self.model, self.p = model, PlantParams.from_model(model, prefix)
        self.gusts = gusts
        self.body = model.body(prefix + BODY).id
        # The free joint sits on the body alone, or on its attachment frame in a scene.
        free = model.body_jntadr[model.body_rootid[self.body]]
        self.qpos = model.jnt_qposadr[free]
        self.qvel = model.jnt_dofadr[free]
        self.act = np.array([model.actuator(prefix + a).id for a in ACTUATORS])
        self.mass = float(model.body_subtreemass[self.body])
        self.inertia = model.body_inertia[self.body].copy()
        self._inertia = tuple(self.inertia.tolist())
        self.gravity = -float(model.opt.gravity[2])
        self.thrust = 0.0  # N, after the motor lag
        self.swash = (0.0, 0.0)  # where the cyclic servos stand (u_x, u_y), after backlash
        self.flown = 0.0  # s since the start: the battery's state

    def ground_effect(self, z: float) -> float:
        """Thrust in ground effect over thrust out of it at frame height z above the floor
        (Cheeseman and Bennett 1955: 1 / (1 − (R / 4h)²), h the rotors' height), held at
        h = R / 2 (+33 %) below where the formula holds."""
        p = self.p
        h = max(z + p.rotor_height, p.rotor_radius / 2)
        return 1.0 / (1.0 - (p.rotor_radius / (4.0 * h)) ** 2)

    def reset(self, thrust: float | None = None) -> None:
        """Rotors at rest, or spinning at `thrust` (N) for a start in the air."""
        self.thrust = 0.0 if thrust is None else thrust

    def apply(self, data: mujoco.MjData, u: np.ndarray, dt: float) -> None:
        """Set the body forces and moments for the stick input `u` held over `dt`."""
        p = self.p
        # Plain floats: this runs every physics step, and numpy's per-call cost on four
        # numbers was most of it.
        ux, uy, uz, upsi = (
            min(hi, max(lo, float(v))) for v, lo, hi in zip(u, LOW, HIGH, strict=True)
        )
        # Rotors: first-order lag towards m b_z u_z (exact discretisation), less what the
        # battery has lost, more near the floor.
        self.flown += dt
        target = self.mass * p.bz * uz * (1.0 - p.battery_sag * self.flown / 60.0)
        if p.ground_effect:
            target *= self.ground_effect(float(data.qpos[self.qpos + 2]))
        self.thrust += (target - self.thrust) * (1.0 - math.exp(-dt / p.motor_lag))
        if p.servo_backlash:  # a servo moves only once asked past its dead band
            half = 0.5 * p.servo_backlash
            sx, sy = self.swash
            self.swash = (min(ux + half, max(ux - half, sx)), min(uy + half, max(uy - half, sy)))
            ux, uy = self.swash
        w, x, y, z = data.qpos[self.qpos + 3 : self.qpos + 7].tolist()
        roll, pitch, yaw = roll_pitch_yaw(w, x, y, z)
        # World-frame linear velocity, body-frame angular velocity.
        v0, v1, _, o0, o1, o2 = data.qvel[self.qvel : self.qvel + 6].tolist()
        # Flybar: the tilt that gives the demanded acceleration at hover thrust.
        g = self.gravity
        # The cyclic's authority ends at max_tilt: beyond it the disc tilts no further.
        lim = p.max_tilt
        bx = p.bx if ux >= 0 or not p.bx_backward else p.bx_backward
        ax, ay = bx * ux, p.by * uy  # the accelerations asked, forward and leftward
        if p.cyclic_phase:  # the disc tilts off the axis asked: its push turned
            c, s = math.cos(p.cyclic_phase), math.sin(p.cyclic_phase)
            ax, ay = c * ax - s * ay, s * ax + c * ay
        pitch_ref = max(-lim, min(lim, math.atan(ax / g)))
        roll_ref = -max(-lim, min(lim, math.atan(ay / g)))
        wn, zeta = p.flybar_frequency, p.flybar_damping
        ix, iy, iz = self._inertia
        m_roll = ix * (wn * wn * (roll_ref - roll) - 2 * zeta * wn * o0)
        m_pitch = iy * (wn * wn * (pitch_ref - pitch) - 2 * zeta * wn * o1)
        # Heading-hold gyro: ψ̈ = b_ψ u_ψ + k_ψ ψ̇ (6.5).
        m_yaw = iz * (p.bpsi * upsi + p.kpsi * o2)
        data.ctrl[self.act] = (self.thrust, m_roll, m_pitch, m_yaw)
        # Drag on the heading-frame horizontal velocity, applied in the world frame.
        c, s = math.cos(yaw), math.sin(yaw)
        vx_b, vy_b = c * v0 + s * v1, -s * v0 + c * v1
        fx_b, fy_b = self.mass * p.kx * vx_b, self.mass * p.ky * vy_b
        f = [c * fx_b - s * fy_b, s * fx_b + c * fy_b, 0.0, 0.0, 0.0, 0.0]
        if self.gusts is not None:
            gx, gy, gz, gm = self.gusts.advance(dt).tolist()
            f[0] += gx
            f[1] += gy
            f[2] += gz
            f[5] += gm
        data.xfrc_applied[self.body] = f
