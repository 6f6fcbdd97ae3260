"""The pan-tilt MPC of thesis (5.5) on the single integrator (5.4), a second-order-cone
program solved by Clarabel (an interior-point solver with native second-order cones).

  min Σ_{k=1..N} (z_ref,k − z_k)ᵀ Q (z_ref,k − z_k) + u_kᵀ R u_k + σ 1ᵀδ_k + ρ δ_kᵀ δ_k
  s.t. z_{k+1} = z_k + T_m u_k,  ‖u_k − u_{k−1}‖₂ ≤ c  (u_0: the input applied last),
       |φ_ref,k − φ_k| ≤ b_φ + δ_φ,k,  |ψ_ref,k − ψ_k| ≤ b_ψ + δ_ψ,k,  δ ≥ 0,
       |u_k| ≤ v_max  (the smooth-image speed limit of §5.3.2, per axis).

Units are the thesis': degrees and degrees per second, in which its Q, R, σ, ρ, b_φ, b_ψ
and c = 0.3/T_m read as stated; `solve` takes and returns radians. The pan reference is
unwrapped to within half a turn of the current pan, so the camera never turns the long way.
The states are condensed (z_k = z_1 + T_m Σ u), leaving u and δ as the variables; the
cone's data are built once and only the vectors change between solves (warm data update).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PanTiltMPCConfig:
    """Thesis §5.3.2 values; angles in degrees."""

    horizon: int = 10  # N: the thesis gives none (docs/auropas.md)
    period: float = 0.25  # T_m, s
    Q: tuple[float, float] = (1.0, 1.0)
    R: tuple[float, float] = (0.6, 0.8)
    sigma: float = 500.0  # linear penalty on the box relaxations
    rho: float = 1.0  # quadratic penalty on them
    b_pan: float = 0.5  # deg
    b_tilt: float = 0.3  # deg
    rate: float = 1.2  # c = 0.3 / T_m: deg/s change of the input per step
    v_max: float = 1.0  # deg/s: smooth images

    def __post_init__(self) -> None:
        if self.horizon < 1:
            raise ValueError(f"horizon: N = {self.horizon} must be at least 1")
        if min(self.period, self.rate, self.v_max, self.b_pan, self.b_tilt) <= 0:
            raise ValueError("period, rate, v_max and the boxes must be positive")


class PanTiltMPC:
    """`solve(z, z_ref)` → the pan-tilt velocity (rad/s) to apply for the next T_m."""

    def __init__(self, config: PanTiltMPCConfig):
        self.c = c = config
        N = c.horizon
        self.nu = 2 * N  # u_1..u_N (pan, tilt interleaved)
        self.nv = 4 * N  # + δ_1..δ_N
        T = c.period
        # z_k − z_1 = T Σ_{j<k} u_j: the lower-triangular map L (2N × 2N), k = 2..N+1 as
        # the predicted states z_{k+1} of the cost.
        L = np.kron(np.tril(np.ones((N, N))), np.eye(2)) * T
        Q = np.kron(np.eye(N), np.diag(c.Q))
        R = np.kron(np.eye(N), np.diag(c.R))
        P = np.zeros((self.nv, self.nv))
        P[: self.nu, : self.nu] = 2 * (L.T @ Q @ L + R)
        P[self.nu :, self.nu :] = 2 * c.rho * np.eye(2 * N)
        self.L, self.Qb = L, Q
        self.P = sp.triu(sp.csc_matrix(P)).tocsc()
        # Rows: boxes (4N, nonneg), δ ≥ 0 (2N), speed (4N), then N cones of size 3.
        I2N = np.eye(2 * N)
        box = np.vstack([np.c_[L, -I2N], np.c_[-L, -I2N]])
        nonneg_delta = np.c_[np.zeros((2 * N, 2 * N)), -I2N]
        speed = np.vstack(
            [np.c_[I2N, np.zeros((2 * N, 2 * N))], np.c_[-I2N, np.zeros((2 * N, 2 * N))]]
        )
        cones = []
        D = np.zeros((2 * N, 2 * N))  # u_k − u_{k−1} for k ≥ 2; k = 1 against the last input
        for k in range(N):
            D[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = np.eye(2)
            if k:
                D[2 * k : 2 * k + 2, 2 * (k - 1) : 2 * k] = -np.eye(2)
        for k in range(N):
            rows = np.zeros((3, self.nv))
            rows[1:, : self.nu] = -D[2 * k : 2 * k + 2]
            cones.append(rows)
        A = np.vstack([box, nonneg_delta, speed, *cones])
        self.A = sp.csc_matrix(A)
        self.n_lin = 4 * N + 2 * N + 4 * N
        self.cones = [clarabel.NonnegativeConeT(self.n_lin)] + [
            clarabel.SecondOrderConeT(3) for _ in range(N)
        ]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # keep the structure fixed for data updates
        self.settings = settings
        self.u_last = np.zeros(2)  # deg/s
        self.solver: clarabel.DefaultSolver | None = None
        self.plan_u: np.ndarray | None = None  # (N, 2) rad/s
        self.plan_z: np.ndarray | None = None  # (N, 2) rad, z_2 … z_{N+1}
        self.failures = 0
        self.solve_ms: list[float] = []

    def _vectors(self, z: np.ndarray, zref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, N = self.c, self.c.horizon
        z0 = np.tile(z, N)
        r = zref.ravel()
        q = np.zeros(self.nv)
        q[: self.nu] = 2 * self.L.T @ self.Qb @ (z0 - r)
        q[self.nu :] = c.sigma
        bounds = np.tile([c.b_pan, c.b_tilt], N)
        b_box = np.r_[bounds + r - z0, bounds - r + z0]
        b_speed = np.full(4 * N, c.v_max)
        b_cones = []
        for k in range(N):
            first = self.u_last if k == 0 else np.zeros(2)
            b_cones.append([c.rate, -first[0], -first[1]])
        b = np.r_[b_box, np.zeros(2 * N), b_speed, np.concatenate(b_cones)]
        return q, b

    def solve(self, z: np.ndarray, zref: np.ndarray) -> np.ndarray:
        """Velocity (rad/s, (2,)) from pan-tilt z (rad, (2,)) and references (rad, (N, 2)
        or (2,) held); a failed solve applies the plan's next input, logged and counted."""
        t0 = time.perf_counter()
        N = self.c.horizon
        zref = np.broadcast_to(np.asarray(zref, dtype=float), (N, 2)).copy()
        z = np.asarray(z, dtype=float)
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(zref))):
            return self._fallback("non-finite state or reference", t0)
        # Pan: the reference unwrapped to within half a turn of the camera's pan.
        zref[:, 0] = z[0] + (zref[:, 0] - z[0] + math.pi) % (2 * math.pi) - math.pi
        zd, rd = np.degrees(z), np.degrees(zref)
        q, b = self._vectors(zd, rd)
        if self.solver is None:
            self.solver = clarabel.DefaultSolver(self.P, q, self.A, b, self.cones, self.settings)
        else:
            self.solver.update(q=q, b=b)
        sol = self.solver.solve()
        status = str(sol.status)
        x = np.asarray(sol.x)
        if "Solved" not in status or not np.all(np.isfinite(x)):
            return self._fallback(status, t0)
        u = x[: self.nu].reshape(N, 2)
        self.u_last = u[0].copy()
        self.plan_u = np.radians(u)
        self.plan_z = np.radians(zd[None] + (self.L @ x[: self.nu]).reshape(N, 2))
        self.solve_ms.append(1e3 * (time.perf_counter() - t0))
        return self.plan_u[0].copy()

    def _fallback(self, why: str, t0: float) -> np.ndarray:
        self.failures += 1
        if self.plan_u is not None and len(self.plan_u) > 1:
            self.plan_u = self.plan_u[1:]
            u = self.plan_u[0]
        else:
            u = np.zeros(2)
        log.warning("pan-tilt MPC: %s; applying %s", why, "the plan's next input")
        self.u_last = np.degrees(u)
        self.solve_ms.append(1e3 * (time.perf_counter() - t0))
        return u.copy()
