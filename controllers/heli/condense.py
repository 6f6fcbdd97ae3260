"""Condensing a stage-wise MPC problem onto its inputs, compiled (numba).

With x̃_{k+1} = Ã_k x̃_k + B̃ ũ_k + c̃_k, the predicted states are x̃ = S_u ũ + w, block
row k of S_u holding x̃_{k+1}'s dependence on ũ_0 … ũ_k (zero beyond) and w the free
response from x̃_0. The QP's Hessian block 2(S_uᵀ Q̄ S_u + R̄) and gradient
2 S_uᵀ Q̄ (w − x̃_ref) − 2 R̄ ũ_ref follow; Q̄ = diag(Q, …, Q, P) with Q diagonal. The
loops skip S_u's zero blocks, the reason to compile them: numpy spent more on calls than
on arithmetic at these sizes.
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
    n = N * nu
    H[:n, :n] = 0.0
    g[:n] = 0.0
    QS = np.empty((nx, n))
    e = np.empty(nx)
    for k in range(N):
        m = (k + 1) * nu  # the nonzero columns of block row k
        for i in range(nx):
            e[i] = free[k, i] - xt[k, i]
        for i in range(nx):
            for c in range(m):
                if k < N - 1:
                    QS[i, c] = q[i] * Su[k, i, c]
                else:
                    acc = 0.0
                    for j in range(nx):
                        acc += P[i, j] * Su[k, j, c]
                    QS[i, c] = acc
        for i in range(nx):
            for a in range(m):
                sa = 2.0 * Su[k, i, a]
                if sa != 0.0:
                    for b in range(a, m):
                        H[a, b] += sa * QS[i, b]
                g[a] += 2.0 * QS[i, a] * e[i]
    for a in range(n):
        H[a, a] += 2.0 * r[a]
        g[a] -= 2.0 * r[a] * ut[a]
        for b in range(a + 1, n):
            H[b, a] = H[a, b]
