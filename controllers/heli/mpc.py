"""LTI model predictive control of the helicopter (thesis §6.5), built once with CasADi.

The hover linearisation (6.13) at the yaw set point, Euler-discretised at T_s (6.15–6.17)
and scaled so every box is [−1, 1] (6.21, 6.40), is condensed: the predicted states are
x̃ = S_x x̃_0 + S_u ũ + s(r), leaving a dense QP in the N inputs and the slacks,

  min Σ_k (x̃_k − x̃_ref)ᵀ Q (x̃_k − x̃_ref) + (ũ_k − ũ_eq)ᵀ R (ũ_k − ũ_eq)
      + (x̃_N − x̃_ref)ᵀ P (x̃_N − x̃_ref) + ρ ‖ε‖² + σ 1ᵀε
  s.t. −1 ≤ ũ_k ≤ 1,  −1 − ε ≤ x̃_k[constrained] ≤ 1 + ε (k = 1…N),  ε ≥ 0,

P the DARE solution. The state boxes are soft (one slack per constrained state over the
horizon), so a reference out of reach never makes the problem infeasible. The Hessian
and the constraint matrix are fixed; a solve changes vectors only and is warm-started
from the last solution shifted by one step. If the solver fails, the shifted previous
plan is applied (then the hover input), and the failure is logged and counted.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import solve_discrete_are

from controllers.common.qp import CONDENSED_OPTIONS, attempt, solver_options
from controllers.heli.model import (
    CONSTRAINED,
    D_U,
    D_X,
    NU,
    NX,
    S_U,
    S_X,
    HeliParams,
    euler,
    hover_linearisation,
    input_bounds,
    scale_system,
)

log = logging.getLogger(__name__)


# The LTI weights on the scaled state and input (SPEC §4), and the soft boxes' penalties:
# ρ (quadratic) stiff, σ (linear) so a small violation already costs.
THESIS_LTI_Q = (8.0, 8.0, 8.0, 4.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
THESIS_LTI_R = (5.0, 5.0, 5.0, 1.0)
LTI_Q, LTI_R = THESIS_LTI_Q, THESIS_LTI_R
# R of the cyclic for the margin across the calibrated attitude posterior (as
# controllers/heli/ltv.py's ROBUST_LTV_R): the smallest of 5, 10, 15 holding 90 % of its
# mass at lateral gains ×0.8 and ×1.2 (5: 62 % and 27 %; 10: 100 % and 62 %). Not shipped.
ROBUST_LTI_R = (15.0, 15.0, 5.0, 1.0)
SLACK_QUADRATIC = 1e5
SLACK_LINEAR = 1e4


@dataclass(frozen=True)
class MPCConfig:
    horizon: int = 18  # N (thesis)
    period: float = 0.02  # T_s, s (50 Hz)
    Q: tuple[float, ...] = LTI_Q
    R: tuple[float, ...] = LTI_R
    slack_quadratic: float = SLACK_QUADRATIC  # ρ
    slack_linear: float = SLACK_LINEAR  # σ
    solver: str = "qpoases"
    solver_options: dict = field(default_factory=dict)
    # The rotor disc's tilt limit (rad) in the input bounds (model.tilt_limited); None:
    # the thesis' [−1, 1] on the cyclic.
    max_tilt: float | None = None


class MPCBase:
    """What every helicopter MPC shares: the last plan, the logged fallback, counters."""

    p: HeliParams
    c: MPCConfig

    def _init_common(self) -> None:
        self.plan_u: np.ndarray | None = None  # (N, 4) unscaled, of the last solve
        self.failures = 0
        self.last_status = ""

    @property
    def hover_input(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.p.hover_uz, 0.0])

    def _fallback(self, why: str) -> np.ndarray:
        """The previous plan shifted by one step, or the hover input: logged, counted."""
        self.failures += 1
        if self.plan_u is not None and len(self.plan_u) > 1:
            self.plan_u = self.plan_u[1:]
            u, what = self.plan_u[0], "the previous plan's next input"
        else:
            u, what = self.hover_input, "the hover input"
        log.warning("MPC solve failed (%s): applying %s", why, what)
        self._forget_warm_start()
        return u.copy()

    def _forget_warm_start(self) -> None:  # a failed solve is no warm start
        pass

    def _attempt(self, call, stats, primal):
        """One QP solve through the shared check: (result, z or None on failure)."""
        result, z, self.last_status = attempt(call, stats, primal)
        return result, z


class LTIMPC(MPCBase):
    """Hover-linearised MPC: `solve(x, reference)` returns the stick input u (4,)."""

    def __init__(self, params: HeliParams, config: MPCConfig, yaw: float = 0.0):
        if config.horizon < 1 or config.period <= 0:
            raise ValueError("the horizon must be ≥ 1 and the period positive")
        self.p, self.c, self.yaw = params, config, yaw
        N, nc = config.horizon, len(CONSTRAINED)
        A, B, c = euler(*hover_linearisation(params, yaw), config.period)
        At, Bt, self.ct = scale_system(A, B, c)
        self.At, self.Bt = At, Bt
        Q, R = np.diag(config.Q), np.diag(config.R)
        self.P = solve_discrete_are(At, Bt, Q, R)
        # Prediction x̃_{1..N} = Sx x̃_0 + Su ũ + Sa a, with a the per-step affine term.
        Sx = np.zeros((N * NX, NX))
        Su = np.zeros((N * NX, N * NU))
        Sa = np.zeros((N * NX, NX))
        Ak = np.eye(NX)
        powers = [np.eye(NX)]
        for _ in range(N):
            Ak = At @ Ak
            powers.append(Ak)
        for k in range(N):
            Sx[k * NX : (k + 1) * NX] = powers[k + 1]
            Sa[k * NX : (k + 1) * NX] = sum(powers[: k + 1])
            for j in range(k + 1):
                Su[k * NX : (k + 1) * NX, j * NU : (j + 1) * NU] = powers[k - j] @ Bt
        self.Sx, self.Su, self.Sa = Sx, Su, Sa
        Qbar = np.kron(np.eye(N), Q)
        Qbar[-NX:, -NX:] = self.P
        self.Qbar = Qbar
        Rbar = np.kron(np.eye(N), R)
        self.Rbar = Rbar
        nv = N * NU + nc
        H = np.zeros((nv, nv))
        H[: N * NU, : N * NU] = 2 * (Su.T @ Qbar @ Su + Rbar)
        H[N * NU :, N * NU :] = 2 * config.slack_quadratic * np.eye(nc)
        # Soft boxes on the constrained states of every predicted step.
        sel = np.kron(np.eye(N), np.eye(NX)[CONSTRAINED])  # (N nc, N NX)
        self.sel = sel
        Acon = np.zeros((2 * N * nc, nv))
        Acon[: N * nc, : N * NU] = sel @ Su  # x̃ − ε ≤ 1
        Acon[: N * nc, N * NU :] = -np.tile(np.eye(nc), (N, 1))
        Acon[N * nc :, : N * NU] = sel @ Su  # x̃ + ε ≥ −1
        Acon[N * nc :, N * NU :] = np.tile(np.eye(nc), (N, 1))
        self.H, self.A = ca.DM(H), ca.DM(Acon)
        opts = solver_options(CONDENSED_OPTIONS, config.solver, config.solver_options)
        self.solver = ca.conic(
            "heli_mpc", config.solver, {"h": self.H.sparsity(), "a": self.A.sparsity()}, opts
        )
        lo, hi = input_bounds(params, config.max_tilt, N)
        self.lbx = np.concatenate([lo, np.zeros(nc)])
        self.ubx = np.concatenate([hi, np.full(nc, np.inf)])
        self.nv, self.nc = nv, nc
        self.u_eq = (np.array([0.0, 0.0, params.hover_uz, 0.0]) - S_U) / D_U
        self._init_common()
        self._plan_of = None
        self._affine_maps()
        self.prime()

    def _affine_maps(self) -> None:
        """The QP's vectors are affine in (x, ref): precompute the maps once.

        free = Sx x̃_0 + Sa a(ref) are the predicted states with ũ = 0, x̃_0 = (x − s_x)/D_x,
        a(ref) the per-step affine term (with the integrators' −T k_i r); the gradient and
        the soft-box bounds follow linearly.
        """
        N = self.c.horizon
        Dxi = np.diag(1.0 / D_X)
        E = np.zeros((NX, 4))  # ref -> integrator part of a
        E[8:, :3] = np.diag(-self.c.period * self.p.ki / D_X[8:])
        T = np.zeros((NX, 4))  # ref -> scaled state reference (integrators: 0)
        T[:4, :4] = np.diag(1.0 / D_X[:4])
        t0 = -S_X / D_X
        t0[8:] = 0.0
        self.Fx = self.Sx @ Dxi
        self.Fr = self.Sa @ E
        self.f0 = -self.Sx @ (S_X / D_X) + self.Sa @ self.ct
        K = 2 * self.Su.T @ self.Qbar
        tiledT = np.tile(T, (N, 1))
        self.Gx = K @ self.Fx
        self.Gr = K @ (self.Fr - tiledT)
        self.g0 = K @ (self.f0 - np.tile(t0, N)) - 2 * self.Rbar @ np.tile(self.u_eq, N)
        self.Bx, self.Br, self.b0 = self.sel @ self.Fx, self.sel @ self.Fr, self.sel @ self.f0
        self._build_step()

    def _build_step(self) -> None:
        """One CasADi function to the solution, the constant Hessian and constraint matrix
        inside it: from the QP's vectors (qpOASES, which hot-starts itself), or from
        (x, ref, warm start) for the others; a solve is a single call."""
        N, nc = self.c.horizon, self.nc
        # qpOASES hot-starts from its own last active set; the others take the last
        # solution shifted by one step, and its multipliers.
        self.hot_start = self.c.solver == "qpoases"
        self._z = np.zeros(self.nv)
        if self.hot_start:
            # The QP's vectors from numpy into CasADi's zero-copy buffers: a call with
            # numpy arguments costs more than this solve (the condensed LTV does the same).
            vecs = {"g": self.nv, "lba": 2 * N * nc, "uba": 2 * N * nc}
            sym = {k: ca.MX.sym(k, n) for k, n in vecs.items()}
            sol = self.solver(h=self.H, a=self.A, lbx=self.lbx, ubx=self.ubx, **sym)
            self.step = ca.Function("heli_lti_step", list(sym.values()), [sol["x"]])
            self._vec = {k: np.zeros(n) for k, n in vecs.items()}
            self._vec["g"][N * NU :] = self.c.slack_linear
            self._vec["lba"][: N * nc] = -np.inf
            self._vec["uba"][N * nc :] = np.inf
            self._zbuf = np.zeros(self.nv)
            self._buffer, self._eval = self.step.buffer()
            for i, v in enumerate(self._vec.values()):
                self._buffer.set_arg(i, memoryview(v))
            self._buffer.set_res(0, memoryview(self._zbuf))
        else:  # the QP's vectors affine in (x, ref) inside the function, with a warm start
            x, ref = ca.MX.sym("x", NX), ca.MX.sym("ref", 4)
            z0, lam_a0, lam_x0 = (
                ca.MX.sym(n, m)
                for n, m in (("z0", self.nv), ("lam_a0", 2 * N * nc), ("lam_x0", self.nv))
            )
            g = ca.vertcat(
                ca.DM(self.Gx) @ x + ca.DM(self.Gr) @ ref + ca.DM(self.g0),
                ca.DM.ones(nc) * self.c.slack_linear,
            )
            s = ca.DM(self.Bx) @ x + ca.DM(self.Br) @ ref + ca.DM(self.b0)
            inf = ca.DM.inf(N * nc)
            qp = dict(
                h=self.H,
                a=self.A,
                g=g,
                lba=ca.vertcat(-inf, -1.0 - s),
                uba=ca.vertcat(1.0 - s, inf),
                lbx=self.lbx,
                ubx=self.ubx,
            )
            sol = self.solver(**qp, x0=z0, lam_x0=lam_x0, lam_a0=lam_a0)
            self.step = ca.Function(
                "heli_lti_step",
                [x, ref, z0, lam_a0, lam_x0],
                [sol["x"], sol["lam_a"], sol["lam_x"]],
            )
        self._lam_a = np.zeros(2 * N * nc)
        self._lam_x = np.zeros(self.nv)

    def prime(self) -> None:
        """Solve once at hover: an active-set solver's first (cold) solve is its slowest,
        so it happens when the controller is built, not in flight."""
        hover = np.zeros(NX)
        hover[2:4] = 1.0, self.yaw
        self.solve(hover, hover[:4])
        self.failures, self.plan_u, self._plan_of = 0, None, None

    def solve(self, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Stick input for state x (11,) and reference (x, y, z, ψ). A solver failure does
        not raise: the fallback input is returned and the failure logged."""
        x = np.asarray(x, dtype=float)
        ref = np.asarray(ref, dtype=float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(ref))):
            return self._fallback("non-finite state or reference")
        N, nc = self.c.horizon, self.nc
        if self.hot_start:
            v = self._vec
            v["g"][: N * NU] = self.Gx @ x + self.Gr @ ref + self.g0
            s = self.Bx @ x + self.Br @ ref + self.b0
            v["uba"][: N * nc] = 1.0 - s
            v["lba"][N * nc :] = -1.0 - s
            res, z = self._attempt(self._eval, self._buffer.stats, lambda _: self._zbuf.copy())
        else:
            call = lambda: self.step(x, ref, self._shifted(self._z), self._lam_a, self._lam_x)  # noqa: E731
            res, z = self._attempt(call, self.step.stats, lambda r: r[0].full().ravel())
        if z is None:
            return self._fallback(f"{self.c.solver}: {self.last_status}")
        self._z = z
        if not self.hot_start:
            self._lam_a, self._lam_x = res[1].full().ravel(), res[2].full().ravel()
        self.plan_u = z[: N * NU].reshape(N, NU) * D_U + S_U
        self._plan_of = (x, ref)
        return self.plan_u[0].copy()

    @property
    def plan_x(self) -> np.ndarray | None:
        """The predicted states x_1..x_N (N, 11) of the last solve, computed on demand."""
        if self.plan_u is None or self._plan_of is None:
            return None
        x, ref = self._plan_of
        N = self.c.horizon
        free = self.Fx @ x + self.Fr @ ref + self.f0
        return (free + self.Su @ self._z[: N * NU]).reshape(N, NX) * D_X + S_X

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        N = self.c.horizon
        us = z[: N * NU].reshape(N, NU)
        return np.concatenate([np.vstack([us[1:], us[-1:]]).ravel(), z[N * NU :]])

    def _forget_warm_start(self) -> None:
        self._z[:] = self._lam_a[:] = self._lam_x[:] = 0.0
        self._plan_of = None
