"""LTV model predictive control of the helicopter along a trajectory (thesis §6.5.3).

Every stage k of the horizon has its own model: the full linearisation (6.7) of (6.5)
about the nominal trajectory (x̂_k, û_k), Euler-discretised (6.15–6.17) and scaled (6.21),

  x̃_{k+1} = Ã_k x̃_k + B̃ ũ_k + c̃_k,   c̃_k from f(x̂_k, û_k) as (6.34)–(6.35) do,

and the nominal trajectory is the reference (6.32)–(6.33) at the first solve, then the
last solution shifted by one step (6.36), its states the predicted ones (6.37). The QP is
kept stage-wise (not condensed), in the block-banded form a Riccati-based interior-point
solver exploits (HPIPM):

  min Σ_k ‖x̃_k − x̃_ref,k‖²_Q + ‖ũ_k − ũ_ref,k‖²_R + ρ ε_k² + σ ε_k + ‖x̃_N − x̃_ref,N‖²_P
  s.t. x̃_0 = x̃(t), dynamics above, −1 ≤ ũ_k ≤ 1, ε_k ≥ 0,
       −1 − ε_k ≤ sel(x̃_{k+1}) ≤ 1 + ε_k   (the soft boxes of (6.39), one slack a stage).

The state boxes are written on stage k's variables through its dynamics, so x_1 … x_N are
all softly bounded. P = Q as in the thesis' LTV design; `SparseLTIMPC` freezes the model
at the hover linearisation (6.13) and takes the DARE terminal cost, the LTI MPC in this
form, for horizons too long for the condensed one.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.linalg import solve_discrete_are

from controllers.common.qp import CONDENSED_OPTIONS, STAGEWISE_OPTIONS, solver_options
from controllers.heli.condense import condense, constrained_rows
from controllers.heli.model import (
    CONSTRAINED,
    D_U,
    D_X,
    NU,
    NX,
    S_U,
    S_X,
    HeliParams,
    dynamics,
    euler,
    hover_linearisation,
    input_bounds,
    scale_system,
)
from controllers.heli.mpc import MPCBase, MPCConfig

# The thesis' LTV weights (§6.5.4, "chosen empirically" on its helicopters), no terminal
# cost (P = Q), but for two entries, measured in docs/heli.md's mismatch table:
# - the thesis weights the integrators (6.6) of x and y only; z's is weighted here (50),
#   for offset-free height: without it a plant 15 % heavier than the model hovers 19 cm
#   low (the lab kept its batteries alike and chose the hover input by experiment, §6.5.2;
#   a simulator that varies the plant cannot);
# - R of u_x, u_y is 8, not 2, for the lateral loop's gain margin (its Vicon latency,
#   DSM2 frame, motor lag and flybar, none in (6.5)), measured as the largest factor on
#   every lateral gain flown within 2 cm under `lab` (3 seeds, docs/heli.md): R = 2 under
#   1.2 on the ideal bed; 4: under 1.2 (y 2.6 cm at 1.2); 6: 1.2; 8: 1.4. The lab's
#   airframes need 1.2 (the issue's ±20 %) times their own 4 % spread at 3σ: 1.35, which
#   only 8 covers; the nominal hover costs 0.1 cm (lab: 0.49 / 0.37 cm against 0.37 / 0.30
#   at 4), the circle of Fig. 6.5 as much.
# The thesis' design (SPEC §4; scenario: controller.ltv_weights): no z-integrator, R = 2.
LTV_Q = (50.0, 50.0, 5.0, 10.0, 3.0, 3.0, 1.0, 2.0, 15.0, 15.0, 50.0)
LTV_R = (8.0, 8.0, 2.0, 2.0)
THESIS_LTV_Q, THESIS_LTV_R = (*LTV_Q[:10], 0.0), (2.0, 2.0, 2.0, 2.0)
# R of the cyclic for the margin across the calibrated attitude posterior: the smallest of
# 8, 24, 48 whose hover loop holds 90 % of its mass at lateral gains ×0.8 and ×1.2 with
# the lab's timing (tools/heli_robustness.py; 8: 27 % and 13 %, 24: 62 % and 27 %). Not
# shipped: it costs the tracking (Fig. 6.5's circle 1.0 cm RMS against 0.42, formations'
# followers 3–7 cm), and the thesis' hardware flew its LTV with R = 2 (docs/heli.md).
ROBUST_LTV_R = (48.0, 48.0, 2.0, 2.0)
NS = 1  # slacks a stage
NV = NU + NS  # a stage's "inputs" for the solver: the sticks and the slack


def ltv_config(**changes) -> MPCConfig:
    """MPCConfig with the thesis' LTV weights and HPIPM."""
    return replace(MPCConfig(Q=LTV_Q, R=LTV_R, solver="hpipm"), **changes)


def stage_linearisation(p: HeliParams, period: float) -> ca.Function:
    """(x̂, û, r) ↦ (Ã, c̃): the scaled Euler step of (6.7) about (x̂, û), r the position
    reference of the integrators (6.6)."""
    x, u, r = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("r", 3)
    f = dynamics(p)(x, u, r)
    Jx, Ju = ca.jacobian(f, x), ca.jacobian(f, u)
    A = ca.SX.eye(NX) + period * Jx
    B = period * Ju
    c = period * (f - Jx @ x - Ju @ u)
    Dx, Dxi = ca.diag(ca.DM(D_X)), ca.diag(ca.DM(1.0 / D_X))
    At = Dxi @ A @ Dx
    ct = Dxi @ (A @ ca.DM(S_X) + B @ ca.DM(S_U) + c - ca.DM(S_X))
    # Dense outputs: callers read them as plain arrays (zero-copy buffers hold nonzeros).
    return ca.Function("heli_stage", [x, u, r], [ca.densify(At), ca.densify(ct)])


def _to_dm(m: sp.spmatrix) -> ca.DM:
    m = sp.csc_matrix(m)
    return ca.DM(ca.Sparsity(m.shape[0], m.shape[1], m.indptr, m.indices), m.data)


class _LTVBase(MPCBase):
    """What both LTV forms share: Q, R, P, B̃ (the same at every stage of (6.5)), the
    nominal trajectory (6.36)–(6.37) and the plan."""

    def __init__(self, params: HeliParams, config: MPCConfig):
        if config.horizon < 1 or config.period <= 0:
            raise ValueError("the horizon must be ≥ 1 and the period positive")
        self.p, self.c = params, config
        self.Q, self.R = np.diag(config.Q).astype(float), np.diag(config.R).astype(float)
        self.P = self._terminal_cost()
        _, B, _ = euler(*hover_linearisation(params, 0.0), config.period)
        self.Bt = np.diag(1.0 / D_X) @ B @ np.diag(D_U)
        self._init_common()
        self.plan_x: np.ndarray | None = None  # (N, 11) predicted states x_1..x_N
        self.nominal: tuple[np.ndarray, np.ndarray] | None = None  # (x̂ (N, 11), û (N, 4))

    def _terminal_cost(self) -> np.ndarray:
        return self.Q

    def _stage(self) -> ca.Function:
        """(x̂_k, û_k, r_k) ↦ (Ã_k, c̃_k): stage k's model about the nominal."""
        return stage_linearisation(self.p, self.c.period)

    def _checked(self, x, xref, uref):
        """The arguments as arrays and the nominal trajectory, or None if not finite."""
        N = self.c.horizon
        x = np.asarray(x, dtype=float)
        xref, uref = np.asarray(xref, dtype=float), np.asarray(uref, dtype=float)
        if xref.shape != (N + 1, NX) or uref.shape != (N, NU):
            raise ValueError(f"the reference window must be ({N + 1}, {NX}) and ({N}, {NU})")
        if not (np.isfinite(x).all() and np.isfinite(xref).all() and np.isfinite(uref).all()):
            return None
        if self.nominal is None:
            self.nominal = (xref[:N].copy(), uref.copy())
        return (x, xref, uref, *self.nominal)

    def _accept(self, us: np.ndarray, xs: np.ndarray) -> np.ndarray:
        """Keep the plan (inputs u_0…u_{N−1}, states x_1…x_N); (6.36)–(6.37): the next
        nominal is this solution shifted by one step."""
        self.plan_u, self.plan_x = us, xs
        self.nominal = (xs.copy(), np.vstack([us[1:], us[-1:]]))
        return us[0].copy()

    def seed(self, plan_x: np.ndarray | None, plan_u: np.ndarray | None) -> None:
        """Take another controller's plan as the nominal trajectory (a switch mid-flight)."""
        N = self.c.horizon
        if plan_x is None or plan_u is None:
            self.nominal = None
            return
        idx = np.minimum(np.arange(N), len(plan_x) - 1)
        self.nominal = (plan_x[idx].copy(), plan_u[np.minimum(idx, len(plan_u) - 1)].copy())

    def _forget_warm_start(self) -> None:
        self.nominal = None


class _Stagewise(_LTVBase):
    """The QP kept stage-wise, in the block-banded layout HPIPM exploits."""

    def __init__(self, params: HeliParams, config: MPCConfig):
        if config.solver not in STAGEWISE_OPTIONS:
            raise ValueError(f"the stage-wise MPC runs on {sorted(STAGEWISE_OPTIONS)}")
        super().__init__(params, config)
        N = config.horizon
        self._layout()
        self._build_qp_data()
        opts = solver_options(STAGEWISE_OPTIONS, config.solver, config.solver_options)
        if config.solver == "hpipm":
            nc2 = 2 * len(CONSTRAINED)
            opts.update(N=N, nx=[NX] * (N + 1), nu=[NV] * N + [0], ng=[nc2] * N + [0])
        self.solver = ca.conic(
            "heli_ltv", config.solver, {"h": self.H.sparsity(), "a": self.A_sp}, opts
        )

    # -- the QP's fixed structure ------------------------------------------------------
    def _xi(self, k: int) -> int:
        return k * (NX + NV)

    def _layout(self) -> None:
        """Hessian, bounds and the constraint matrix' sparsity, with a map from its
        nonzeros to (constant entries | Ã_k entries) so a solve only refills numbers."""
        N = self.c.horizon
        self.nz = (N + 1) * NX + N * NV
        blocks = []
        for _ in range(N):
            blocks += [2 * self.Q, 2 * self.R, 2 * self.c.slack_quadratic * np.eye(NS)]
        self.H = _to_dm(sp.block_diag(blocks + [2 * self.P]))
        rows, cols, src = [], [], []  # src ≥ 0: index into the constants; < 0: into Ã
        consts: list[float] = []

        def const(r, c, v):
            rows.append(r)
            cols.append(c)
            src.append(len(consts))
            consts.append(v)

        sel = np.asarray(CONSTRAINED)
        row = 0
        for k in range(N):
            xk, uk, xn = self._xi(k), self._xi(k) + NX, self._xi(k + 1)
            for part, pick in (("dyn", np.arange(NX)), ("up", sel), ("low", sel)):
                for a, i in enumerate(pick):
                    for j in range(NX):  # Ã_k row i, dense: its entries change with k
                        rows.append(row + a)
                        cols.append(xk + j)
                        src.append(-1 - (k * NX * NX + i * NX + j))
                    for j in range(NU):
                        if self.Bt[i, j] != 0:
                            const(row + a, uk + j, self.Bt[i, j])
                    if part == "dyn":
                        const(row + a, xn + i, -1.0)
                    else:
                        const(row + a, uk + NU, -1.0 if part == "up" else 1.0)
                row += len(pick)
        nrow = row
        order = sp.csc_matrix(
            (np.arange(1, len(rows) + 1, dtype=float), (rows, cols)), shape=(nrow, self.nz)
        )
        perm = order.data.astype(int) - 1  # CSC position -> entry
        self.A_sp = ca.Sparsity(nrow, self.nz, order.indptr, order.indices)
        src = np.asarray(src)[perm]
        # Gather index into [constants, Ã_0 row-major, Ã_1, ...] for each nonzero.
        self._gather = np.where(src >= 0, src, len(consts) - 1 - src)
        self._consts = np.asarray(consts)
        self.nnz, self.nrow = len(rows), nrow
        lbx = np.full(self.nz, -np.inf)
        ubx = np.full(self.nz, np.inf)
        lo, hi = input_bounds(self.p, self.c.max_tilt, 1)
        for k in range(N):
            u = self._xi(k) + NX
            lbx[u : u + NU], ubx[u : u + NU] = lo, hi
            lbx[u + NU : u + NV] = 0.0
        self.lbx, self.ubx = lbx, ubx
        self.x_idx = np.concatenate(
            [np.arange(self._xi(k), self._xi(k) + NX) for k in range(N + 1)]
        )
        self.u_idx = np.concatenate(
            [np.arange(self._xi(k) + NX, self._xi(k) + NX + NU) for k in range(N)]
        )

    # -- one solve ---------------------------------------------------------------------
    def _build_qp_data(self) -> None:
        """One CasADi function from (x, references, nominal) to every vector of the QP and
        the constraint matrix' nonzeros, so a solve is two calls and no Python loops."""
        N, nc = self.c.horizon, len(CONSTRAINED)
        x = ca.SX.sym("x", NX)
        xref, uref = ca.SX.sym("xref", NX, N + 1), ca.SX.sym("uref", NU, N)
        xh, uh = ca.SX.sym("xh", NX, N), ca.SX.sym("uh", NU, N)
        stage = self._stage()
        Dx, sx = ca.DM(D_X), ca.DM(S_X)
        Q, R, P = (ca.DM(m) for m in (self.Q, self.R, self.P))
        entries, g, lba, uba = [ca.DM(self._consts)], [], [], []
        for k in range(N):
            Ak, ck = stage(xh[:, k], uh[:, k], xref[:3, k])
            entries.append(ca.vec(Ak.T))
            xt = (xref[:, k] - sx) / Dx
            xt[8:] = 0  # the integrators' reference is zero
            ut = (uref[:, k] - ca.DM(S_U)) / ca.DM(D_U)
            g += [-2 * Q @ xt, -2 * R @ ut, ca.DM([self.c.slack_linear] * NS)]
            sc = ck[CONSTRAINED.tolist()]
            lba += [-ck, -ca.DM.inf(nc), -1 - sc]
            uba += [-ck, 1 - sc, ca.DM.inf(nc)]
        xt = (xref[:, N] - sx) / Dx
        xt[8:] = 0
        g.append(-2 * P @ xt)
        a_nz = ca.vertcat(*entries)[self._gather.tolist()]
        x0 = (x - sx) / Dx
        lbx = ca.vertcat(x0, ca.DM(self.lbx[NX:]))
        ubx = ca.vertcat(x0, ca.DM(self.ubx[NX:]))
        self.qp_data = ca.Function(
            "heli_ltv_qp",
            [x, xref, uref, xh, uh],
            [a_nz, ca.vertcat(*g), lbx, ubx, ca.vertcat(*lba), ca.vertcat(*uba)],
        )

    def _solve_window(self, x: np.ndarray, xref: np.ndarray, uref: np.ndarray) -> np.ndarray:
        """Stick input for state x (11,), tracking x_ref (N+1, 11), u_ref (N, 4). A solver
        failure does not raise: the fallback input is returned and the failure logged."""
        N = self.c.horizon
        checked = self._checked(x, xref, uref)
        if checked is None:
            return self._fallback("non-finite state or reference")
        x, xref, uref, xh, uh = checked
        a_nz, g, lbx, ubx, lba, uba = self.qp_data(x, xref.T, uref.T, xh.T, uh.T)
        A = ca.DM(self.A_sp, a_nz)
        _, z = self._attempt(
            lambda: self.solver(h=self.H, a=A, g=g, lbx=lbx, ubx=ubx, lba=lba, uba=uba),
            self.solver.stats,
            lambda sol: sol["x"].full().ravel(),
        )
        if z is None:
            return self._fallback(f"{self.c.solver}: {self.last_status}")
        us = z[self.u_idx].reshape(N, NU) * D_U + S_U
        xs = z[self.x_idx].reshape(N + 1, NX) * D_X + S_X
        return self._accept(us, xs[1:])


class LTVMPC(_Stagewise):
    """`solve(x, x_ref, u_ref)` with the reference window (N+1, 11), (N, 4) → stick input."""

    def __init__(self, params: HeliParams, config: MPCConfig | None = None):
        super().__init__(params, ltv_config() if config is None else config)

    def solve(self, x: np.ndarray, xref: np.ndarray, uref: np.ndarray) -> np.ndarray:
        return self._solve_window(x, xref, uref)


class SparseLTIMPC(_Stagewise):
    """The LTI MPC (hover linearisation at the set point's yaw, DARE terminal cost) in
    the stage-wise form: `solve(x, reference)` like LTIMPC, for long horizons."""

    def __init__(self, params: HeliParams, config: MPCConfig | None = None, yaw: float = 0.0):
        self.yaw = yaw
        config = replace(MPCConfig(), solver="hpipm") if config is None else config
        self._hover = euler(*hover_linearisation(params, yaw), config.period)
        super().__init__(params, config)

    def _terminal_cost(self) -> np.ndarray:
        At, Bt, _ = scale_system(*self._hover)
        return solve_discrete_are(At, Bt, self.Q, self.R)

    def _stage(self) -> ca.Function:
        """The hover model at the set point's yaw for every stage; the integrators take r."""
        At, _, ct = scale_system(*self._hover)
        xh, uh, r = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("r", 3)
        c = ca.DM(ct) + ca.vertcat(ca.DM.zeros(8), -self.c.period * self.p.ki * r / ca.DM(D_X[8:]))
        return ca.Function("heli_hover_stage", [xh, uh, r], [ca.DM(At), c])

    def solve(self, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Stick input for state x (11,) and set point (x, y, z, ψ), as LTIMPC.solve."""
        N = self.c.horizon
        xr = np.zeros((N + 1, NX))
        xr[:, :4] = ref
        ur = np.tile([0.0, 0.0, self.p.hover_uz, 0.0], (N, 1))
        return self._solve_window(x, xr, ur)


class CondensedLTVMPC(_LTVBase):
    """The LTV MPC condensed every step onto the inputs (and one slack per constrained
    state over the horizon, as the condensed LTI MPC), solved by qpOASES.

    With x̃ = S_x x̃_0 + S_u ũ + w the prediction through the stage models, the QP is
    min ũᵀ(S_uᵀ Q̄ S_u + R̄)ũ + 2 ũᵀ(S_uᵀ Q̄ (S_x x̃_0 + w − x̃_ref) − R̄ ũ_ref) + slack terms,
    its Hessian and constraint matrix new at every solve (the stage models change). The
    matrices reach the solver through CasADi's zero-copy buffers: converting a dense
    numpy matrix to a CasADi one costs more than the solve.
    """

    def __init__(self, params: HeliParams, config: MPCConfig | None = None):
        config = ltv_config(solver="qpoases") if config is None else config
        if config.solver != "qpoases":
            raise ValueError("the condensed LTV MPC runs on qpoases")
        super().__init__(params, config)
        N, nc = config.horizon, len(CONSTRAINED)
        self.stages = self._stage().map(N)
        self._sel = np.asarray(CONSTRAINED, dtype=np.int64)
        self._s = np.zeros(N * nc)
        nv, na = N * NU + nc, 2 * N * nc
        self.nv = nv
        # Flat, column-major buffers the solver reads; H and A are views onto them.
        self._bufs = {
            "h": np.zeros(nv * nv),
            "a": np.zeros(na * nv),
            "g": np.zeros(nv),
            "lba": np.full(na, -np.inf),
            "uba": np.full(na, np.inf),
        }
        self.H = self._bufs["h"].reshape((nv, nv), order="F")
        self.A = self._bufs["a"].reshape((na, nv), order="F")
        self.H[N * NU :, N * NU :] = 2 * config.slack_quadratic * np.eye(nc)
        self.A[: N * nc, N * NU :] = -np.tile(np.eye(nc), (N, 1))
        self.A[N * nc :, N * NU :] = np.tile(np.eye(nc), (N, 1))
        self._bufs["g"][N * NU :] = config.slack_linear
        opts = solver_options(CONDENSED_OPTIONS, "qpoases", config.solver_options)
        solver = ca.conic(
            "heli_ltv_dense",
            "qpoases",
            {"h": ca.Sparsity.dense(nv, nv), "a": ca.Sparsity.dense(na, nv)},
            opts,
        )
        sym = {k: ca.MX.sym(k, len(v)) for k, v in self._bufs.items()}
        lo, hi = input_bounds(params, config.max_tilt, N)
        sol = solver(
            h=ca.reshape(sym["h"], nv, nv),
            a=ca.reshape(sym["a"], na, nv),
            g=sym["g"],
            lba=sym["lba"],
            uba=sym["uba"],
            lbx=np.concatenate([lo, np.zeros(nc)]),
            ubx=np.concatenate([hi, np.full(nc, np.inf)]),
        )
        self.step = ca.Function("heli_ltv_condensed", list(sym.values()), [sol["x"]])
        self._z = np.zeros(nv)
        self._buffer, self._eval = self.step.buffer()
        for i, v in enumerate(self._bufs.values()):
            self._buffer.set_arg(i, memoryview(v))
        self._buffer.set_res(0, memoryview(self._z))
        # The stage models straight into numpy buffers (CasADi's zero-copy call).
        self._xh = np.zeros((N, NX))  # row-major (N, 11) is CasADi's column-major (11, N)
        self._uh = np.zeros((N, NU))
        self._r3 = np.zeros((N, 3))
        self._AtT = np.zeros((N, NX, NX))
        self._ct = np.zeros((N, NX))
        self._stage_buf, self._stage_eval = self.stages.buffer()
        for k, a in enumerate((self._xh, self._uh, self._r3)):
            self._stage_buf.set_arg(k, memoryview(a))
        self._stage_buf.set_res(0, memoryview(self._AtT))
        self._stage_buf.set_res(1, memoryview(self._ct))
        self._q = np.diag(self.Q).copy()
        self._r = np.tile(np.diag(self.R), N)
        self._Su = np.zeros((N, NX, N * NU))
        self._free = np.zeros((N, NX))
        self._Huu = np.zeros((N * NU, N * NU))
        self._g = np.zeros(N * NU)
        self.prime()

    def prime(self) -> None:
        """One solve at hover when built: numba loads the compiled condensing and qpOASES
        makes its first (cold) start here, not in flight."""
        N = self.c.horizon
        hover = np.zeros(NX)
        hover[2] = 1.0
        self.solve(hover, np.tile(hover, (N + 1, 1)), np.tile(self.hover_input, (N, 1)))
        self.failures, self.plan_u, self.plan_x, self.nominal = 0, None, None, None

    def solve(self, x: np.ndarray, xref: np.ndarray, uref: np.ndarray) -> np.ndarray:
        N, nc = self.c.horizon, len(CONSTRAINED)
        checked = self._checked(x, xref, uref)
        if checked is None:
            return self._fallback("non-finite state or reference")
        x, xref, uref, xh, uh = checked
        self._xh[:], self._uh[:], self._r3[:] = xh, uh, xref[:N, :3]
        self._stage_eval()
        xt = (xref[1:] - S_X) / D_X
        xt[:, 8:] = 0.0
        ut = ((uref - S_U) / D_U).ravel()
        Su, free = self._Su, self._free
        condense(
            self._AtT,
            self.Bt,
            self._ct,
            (x - S_X) / D_X,
            self._q,
            self.P,
            xt,
            self._r,
            ut,
            Su,
            free,
            self._Huu,
            self._g,
        )
        b = self._bufs
        self.H[: N * NU, : N * NU] = self._Huu
        b["g"][: N * NU] = self._g
        s = self._s
        constrained_rows(Su, free, self._sel, self.A, s)
        b["uba"][: N * nc] = 1.0 - s
        b["lba"][N * nc :] = -1.0 - s
        _, z = self._attempt(self._eval, self._buffer.stats, lambda _: self._z)
        if z is None:
            return self._fallback(f"qpoases: {self.last_status}")
        us = z[: N * NU].reshape(N, NU) * D_U + S_U
        xs = (free.ravel() + Su.reshape(N * NX, -1) @ z[: N * NU]).reshape(N, NX) * D_X + S_X
        return self._accept(us, xs)
