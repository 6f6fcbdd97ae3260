"""Condensing a stage-wise MPC problem onto its inputs, compiled (numba).

With x̃_{k+1} = Ã_k x̃_k + B̃ ũ_k + c̃_k, the predicted states are x̃ = S_u ũ + w, block
row k of S_u holding x̃_{k+1}'s dependence on ũ_0 … ũ_k (zero beyond) and w the free
response from x̃_0. The QP's Hessian block 2(S_uᵀ Q̄ S_u + R̄) and gradient
2 S_uᵀ Q̄ (w − x̃_ref) − 2 R̄ ũ_ref follow, Q̄ = diag(Q, …, Q, P) with Q diagonal, by a
backward (Riccati-like) recursion rather than the product, skipping Ã's zeros; compiled
because numpy spent more on calls than on arithmetic at these sizes.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def condense(AtT, Bt, ct, x0, q, P, xt, r, ut, Su, free, H, g):
    """Fill Su (N, nx, N nu), free (N, nx), H (N nu, N nu) and g (N nu) in place.

    AtT[k] is Ã_kᵀ (CasADi's column-major output read row-major): AtT[k, j, i] = Ã_k[i, j].
    """
    N, nx, _ = AtT.shape
    nu = Bt.shape[1]
    Su[:] = 0.0
    xk = x0.copy()
    for k in range(N):
        for i in range(nx):
            acc = ct[k, i]
            for j in range(nx):
                acc += AtT[k, j, i] * xk[j]
            free[k, i] = acc
        xk = free[k].copy()
        if k > 0:
            for i in range(nx):
                for j in range(nx):
                    a = AtT[k, j, i]
                    if a != 0.0:
                        for c in range(k * nu):
                            Su[k, i, c] += a * Su[k - 1, j, c]
        for i in range(nx):
            for c in range(nu):
                Su[k, i, k * nu + c] = Bt[i, c]
    # Hessian and gradient by a backward recursion (no S_uᵀ Q̄ S_u product): with
    # M_j = W_j + Ã_{j+1}ᵀ M_{j+1} Ã_{j+1} (M_{N−1} = P), block (i, j ≥ i) of S_uᵀ Q̄ S_u is
    # S_u[j, :, i]ᵀ M_j B̃, and with μ_j = W_j e_j + Ã_{j+1}ᵀ μ_{j+1} the gradient block j
    # is B̃ᵀ μ_j (e the free response's error to the reference).
    n = N * nu
    M = P.copy()
    T = np.empty((nx, nx))
    MB = np.empty((nx, nu))
    mu = np.zeros(nx)
    mu_next = np.zeros(nx)
    for jj in range(N):
        j = N - 1 - jj
        if j < N - 1:
            # T = M Ã_{j+1}; M ← diag(q) + Ã_{j+1}ᵀ T (Ã[i, b] = AtT[j + 1, b, i])
            for a in range(nx):
                for b in range(nx):
                    T[a, b] = 0.0
            for i in range(nx):
                for b in range(nx):
                    v = AtT[j + 1, b, i]
                    if v != 0.0:
                        for a in range(nx):
                            T[a, b] += M[a, i] * v
            for a in range(nx):
                for b in range(nx):
                    M[a, b] = 0.0
                M[a, a] = q[a]
            for i in range(nx):
                for a in range(nx):
                    v = AtT[j + 1, a, i]
                    if v != 0.0:
                        for b in range(nx):
                            M[a, b] += v * T[i, b]
            # μ_j = q e_j + Ã_{j+1}ᵀ μ_{j+1}
            for a in range(nx):
                acc = q[a] * (free[j, a] - xt[j, a])
                for i in range(nx):
                    acc += AtT[j + 1, a, i] * mu_next[i]
                mu[a] = acc
        else:
            for a in range(nx):
                acc = 0.0
                for i in range(nx):
                    acc += P[a, i] * (free[j, i] - xt[j, i])
                mu[a] = acc
        for a in range(nx):
            for c in range(nu):
                acc = 0.0
                for i in range(nx):
                    acc += M[a, i] * Bt[i, c]
                MB[a, c] = acc
        for i in range(j + 1):
            for a in range(nu):
                for c in range(nu):
                    acc = 0.0
                    for b in range(nx):
                        acc += Su[j, b, i * nu + a] * MB[b, c]
                    H[i * nu + a, j * nu + c] = 2.0 * acc
        for c in range(nu):
            acc = 0.0
            for i in range(nx):
                acc += Bt[i, c] * mu[i]
            g[j * nu + c] = 2.0 * acc
        mu_next[:] = mu
    for a in range(n):
        H[a, a] += 2.0 * r[a]
        g[a] -= 2.0 * r[a] * ut[a]
        for b in range(a + 1, n):
            H[b, a] = H[a, b]


@nb.njit(cache=True)
def constrained_rows(Su, free, sel, A, s):
    """The soft-box rows: A's upper and lower halves get S_u's rows of the constrained
    states (sel) of every stage, s their free responses."""
    N, _, n = Su.shape
    nc = len(sel)
    for k in range(N):
        for a in range(nc):
            row = k * nc + a
            s[row] = free[k, sel[a]]
            for c in range(n):
                v = Su[k, sel[a], c]
                A[row, c] = v
                A[N * nc + row, c] = v
