"""System identification of the helicopter plant: steps on MuJoCo, least squares for (6.5).

The experiments of the thesis' §6.4.3, run on the simulated plant: from hover, held steps
in one input at a time; the fit regresses the measured accelerations of (6.5) on the
input and the velocity, after each step's transient (motor lag, flybar) has passed:
  ẍ_B = b_x u_x + k_x ẋ_B,  ÿ_B = b_y u_y + k_y ẏ_B,  z̈ = b_z u_z − g,  ψ̈ = b_ψ u_ψ + k_ψ ψ̇.
Velocities and accelerations are finite differences of the poses at the Vicon rate.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.common.angles import yaw_of_quat
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.paths import model_file

RATE = 50.0  # Hz, as the lab's Vicon and DSM2
SETTLE = 0.3  # s after a step before samples are used (motor lag, flybar)


def _fly(model, inputs: list[tuple[np.ndarray, float]], settle: float = SETTLE) -> np.ndarray:
    """Fly the input sequence from hover at 1.2 m; poses (x, y, z, ψ) at RATE, (n, 4)."""
    data = mujoco.MjData(model)
    plant = HelicopterPlant(model)
    data.qpos[:7] = (0, 0, 1.2, 1, 0, 0, 0)
    plant.reset(plant.mass * plant.gravity)
    mujoco.mj_forward(model, data)
    dt = model.opt.timestep
    per = round(1.0 / RATE / dt)
    poses, used = [], []
    for u, seconds in inputs:
        for k in range(round(seconds * RATE)):
            for _ in range(per):
                plant.apply(data, u, dt)
                mujoco.mj_step(model, data)
            w, x, y, z = data.qpos[3:7]
            yaw = yaw_of_quat(w, x, y, z)
            poses.append((*data.qpos[:3], yaw))
            used.append((*u, k / RATE >= settle))
    return np.array(poses), np.array(used)


def _fit(a: np.ndarray, regressors: np.ndarray) -> np.ndarray:
    coef, *_ = np.linalg.lstsq(regressors, a, rcond=None)
    return coef


def identify(model: mujoco.MjModel | None = None, amplitude: float = 0.05) -> dict[str, float]:
    """Fit (k_x, k_y, k_ψ, b_x, b_y, b_z, b_ψ) of (6.5) to step responses of the plant."""
    model = model or mujoco.MjModel.from_xml_path(str(model_file("mcx2/scene.xml")))
    hover = HelicopterPlant(model).p.hover_uz
    dt = 1.0 / RATE

    def steps(axis: int, levels: list[float], hold: float) -> list:
        seq = []
        for lv in levels:
            u = np.array([0.0, 0.0, hover, 0.0])
            u[axis] += lv
            seq.append((u, hold))
        return seq

    out = {}
    # Horizontal: alternate steps so the helicopter stays near the start.
    for axis, b, k in ((0, "bx", "kx"), (1, "by", "ky")):
        levels = [amplitude, -amplitude, -amplitude, amplitude, 0.5 * amplitude, -0.5 * amplitude]
        poses, used = _fly(model, steps(axis, levels, 1.5))
        vel = np.gradient(poses[:, axis], dt)
        acc = np.gradient(vel, dt)
        ok = used[:, 4] > 0
        coef = _fit(acc[ok], np.stack([used[ok, axis], vel[ok]], axis=1))
        out[b], out[k] = float(coef[0]), float(coef[1])
    # Vertical: z̈ + g = b_z u_z.
    poses, used = _fly(model, steps(2, [0.04, -0.04, 0.02, -0.02], 0.6))
    acc = np.gradient(np.gradient(poses[:, 2], dt), dt)
    ok = used[:, 4] > 0
    out["bz"] = float(_fit(acc[ok] + 9.81, used[ok, 2:3])[0])
    # Yaw: steps in u_ψ, the gyro's damping makes ψ̇ settle.
    # The gyro acts at once (no lag to wait for) and ψ̇ settles in ~0.2 s: the transient is
    # what identifies b_ψ and k_ψ apart, so every sample but a step's first is used.
    poses, used = _fly(model, steps(3, [0.05, -0.05, 0.1, -0.1, 0.0], 0.8), settle=0.04)
    rate = np.gradient(np.unwrap(poses[:, 3]), dt)
    acc = np.gradient(rate, dt)
    ok = used[:, 4] > 0
    coef = _fit(acc[ok], np.stack([used[ok, 3], rate[ok]], axis=1))
    out["bpsi"], out["kpsi"] = float(coef[0]), float(coef[1])
    return out
