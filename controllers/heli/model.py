"""The reduced helicopter model (6.5)–(6.6), its linearisations and discretisation.

State x = (x_I, y_I, z_I, ψ, ẋ_B, ẏ_B, ż_B, ψ̇, x_int, y_int, z_int), input
u = (u_x, u_y, u_z, u_ψ). Positions in the inertial (Vicon) frame, velocities in the
heading frame; the integrators accumulate the position error to the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

NX, NU = 11, 4
G = 9.81


@dataclass(frozen=True)
class HeliParams:
    """Gains of (6.5); (6.38) identified them on the real mCX2 (SI units)."""

    kx: float
    ky: float
    kpsi: float
    bx: float
    by: float
    bz: float
    bpsi: float
    ki: float = 1.0

    @classmethod
    def from_mapping(cls, d: dict) -> HeliParams:
        return cls(
            **{k: float(d[k]) for k in ("kx", "ky", "kpsi", "bx", "by", "bz", "bpsi")},
            ki=float(d.get("ki", 1.0)),
        )

    @property
    def hover_uz(self) -> float:
        return G / self.bz


def dynamics(p: HeliParams) -> ca.Function:
    """f(x, u, r) of (6.5)–(6.6) as a CasADi function; r = (x_ref, y_ref, z_ref)."""
    x, u, r = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("r", 3)
    psi, vx, vy, vz, w = x[3], x[4], x[5], x[6], x[7]
    c, s = ca.cos(psi), ca.sin(psi)
    dx = ca.vertcat(
        c * vx - s * vy,
        s * vx + c * vy,
        vz,
        w,
        p.bx * u[0] + p.kx * vx + w * vy,
        p.by * u[1] + p.ky * vy - w * vx,
        p.bz * u[2] - G,
        p.bpsi * u[3] + p.kpsi * w,
        p.ki * (x[0] - r[0]),
        p.ki * (x[1] - r[1]),
        p.ki * (x[2] - r[2]),
    )
    return ca.Function("f", [x, u, r], [dx], ["x", "u", "r"], ["dx"])


def linearise(p: HeliParams, x0: np.ndarray, u0: np.ndarray):
    """A, B, c of ẋ ≈ A x + B u + c about (x0, u0) (the full linearisation, (6.7))."""
    f = dynamics(p)
    x, u, r = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("r", 3)
    jac = ca.Function(
        "heli_jacobians", [x, u, r], [ca.jacobian(f(x, u, r), x), ca.jacobian(f(x, u, r), u)]
    )
    A, B = (np.array(m) for m in jac(x0, u0, np.zeros(3)))
    c = np.array(f(x0, u0, np.zeros(3))).ravel() - A @ x0 - B @ u0
    return A, B, c


def hover_linearisation(p: HeliParams, yaw: float):
    """(6.13): zero velocities, so only the yaw set point enters A; affine term −g in z̈.

    The integrators' reference term (−k_i r) is left out here and added by the MPC.
    """
    x0 = np.zeros(NX)
    x0[3] = yaw
    return linearise(p, x0, np.array([0.0, 0.0, p.hover_uz, 0.0]))


def euler(A: np.ndarray, B: np.ndarray, c: np.ndarray, T: float):
    """(6.15)–(6.17): A_d = I + T A, B_d = T B, c_d = T c."""
    return np.eye(len(A)) + T * A, T * B, T * c


# Scaling (6.21), (6.40): x = D_x x̃ + s_x, u = D_u ũ + s_u, so the boxes are [−1, 1].
D_X = np.array([1.2, 1.2, 1.0, 10.0, 3.0, 3.0, 2.0, 25.0, 1.0, 1.0, 1.0])
D_U = np.array([1.0, 1.0, 0.5, 0.4])
S_X = np.array([0.0, 0.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0])
S_U = np.array([0.0, 0.0, 0.5, 0.0])
# Constrained states (6.39) and their bounds, in unscaled units.
CONSTRAINED = np.array([0, 1, 2, 4, 5, 6, 7])
X_LOW = np.array([-1.2, -1.2, 0.0, -3.0, -3.0, -2.0, -25.0])
X_HIGH = np.array([1.2, 1.2, 2.0, 3.0, 3.0, 2.0, 25.0])
U_LOW = np.array([-1.0, -1.0, 0.0, -0.4])
U_HIGH = np.array([1.0, 1.0, 1.0, 0.4])


def tilt_limited(p: HeliParams, max_tilt: float | None) -> np.ndarray:
    """The cyclic inputs' bound |u_x|, |u_y| (≤ 1) at which the rotor disc reaches
    `max_tilt` (rad) at hover thrust: (6.5)'s ẍ_B = b_x u_x is the thrust's horizontal
    part, g tan θ, so u beyond g tan θ_max / b does nothing on an airframe whose cyclic
    ends there. None: the sticks' own range."""
    if max_tilt is None:
        return np.ones(2)
    a = G * np.tan(max_tilt)
    return np.minimum(1.0, [a / p.bx, a / p.by])


def input_bounds(p: HeliParams, max_tilt: float | None, horizon: int):
    """Scaled input bounds (6.21) over a horizon, (N NU,) each: the sticks' [−1, 1],
    the cyclic's narrowed to the tilt limit."""
    lo, hi = U_LOW.copy(), U_HIGH.copy()
    cap = tilt_limited(p, max_tilt)
    lo[:2], hi[:2] = -cap, cap
    return np.tile((lo - S_U) / D_U, horizon), np.tile((hi - S_U) / D_U, horizon)


def scale_system(Ad: np.ndarray, Bd: np.ndarray, cd: np.ndarray):
    """The discrete system in scaled coordinates: x̃' = Ã x̃ + B̃ ũ + c̃."""
    Dx, Du = np.diag(D_X), np.diag(D_U)
    Dxi = np.diag(1.0 / D_X)
    At = Dxi @ Ad @ Dx
    Bt = Dxi @ Bd @ Du
    ct = Dxi @ (Ad @ S_X + Bd @ S_U + cd - S_X)
    return At, Bt, ct
