"""Bayesian linear regression on Gaussian radial basis functions, thesis (4.29)–(4.41).

The building block of the virtual MCMC (Alg. 4.3): the approximation Ĉ(x) = μᵀΦ(x) of the
field and the confidence E(x) = σ_η² + Φ(x)ᵀ Σ Φ(x), updated recursively with every
measurement. `BayesianRegression` is the exact recursion (a rank-one update of Σ per
measurement, Sherman–Morrison), `batch_posterior` the closed form it must equal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.mcmc.domains import Domain


@dataclass(frozen=True)
class RBFBasis:
    """Φ(x) = [1, φ_1(x), …, φ_{M−1}(x)], φ_m = exp(−‖x − μ_m‖² / (2 σ_b²)) (4.30), (4.31)."""

    centres: np.ndarray  # (M − 1, 2)
    sigma: float  # σ_b, m

    @property
    def size(self) -> int:
        return len(self.centres) + 1

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Φ at points (..., 2): (..., M)."""
        d = np.asarray(x)[..., None, :] - self.centres
        phi = np.exp(-np.einsum("...i,...i->...", d, d) / (2.0 * self.sigma**2))
        return np.concatenate([np.ones((*phi.shape[:-1], 1)), phi], axis=-1)


def grid_centres(domain: Domain, count: int) -> np.ndarray:
    """Centres on a regular square grid over X, as close to `count` of them inside X as the
    grid allows (the thesis' M = 2053 bases incl. the constant on the AUV disc)."""
    xmin, xmax, ymin, ymax = domain.bounds

    def centres(h: float) -> np.ndarray:
        xs = np.arange(xmin + h / 2, xmax, h)
        ys = np.arange(ymin + h / 2, ymax, h)
        g = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
        return g[domain.contains(g)]

    lo, hi = 1e-6 * (xmax - xmin), xmax - xmin
    for _ in range(60):  # bisection on the spacing: fewer points for a wider grid
        mid = 0.5 * (lo + hi)
        if len(centres(mid)) > count:
            lo = mid
        else:
            hi = mid
    return centres(hi)


class BayesianRegression:
    """The weights' posterior N(μ, Σ) from prior N(0, σ_z² I) (4.32) and measurements
    y = zᵀΦ(x) + η, η ~ N(0, σ_η²) (4.33)–(4.34), one at a time ((4.37)–(4.38) with N = 1)."""

    def __init__(self, basis: RBFBasis, sigma_z: float, sigma_eta: float):
        if sigma_z <= 0 or sigma_eta <= 0:
            raise ValueError("σ_z and σ_η must be positive")
        self.basis, self.noise = basis, sigma_eta**2
        self.mean = np.zeros(basis.size)
        self.cov = np.eye(basis.size) * sigma_z**2

    def update(self, x: np.ndarray, y: float) -> None:
        """Condition on one measurement: Σ⁻¹ ← Σ⁻¹ + ΦΦᵀ/σ_η², μ ← Σ(Σ_old⁻¹ μ + Φ y/σ_η²)."""
        phi = self.basis(np.asarray(x, dtype=float))
        s_phi = self.cov @ phi
        s = self.noise + phi @ s_phi
        gain = s_phi / s
        self.mean += gain * (y - phi @ self.mean)
        self.cov -= np.outer(gain, s_phi)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Ĉ(x) = μᵀΦ(x) (4.39)."""
        return self.basis(x) @ self.mean

    def confidence(self, x: np.ndarray) -> np.ndarray:
        """E(x) = σ_p²(x) = σ_η² + Φ(x)ᵀ Σ Φ(x) (4.41): at least σ_η², high where unknown."""
        phi = self.basis(x)
        return self.noise + np.einsum("...i,ij,...j->...", phi, self.cov, phi)


def batch_posterior(
    basis: RBFBasis, x: np.ndarray, y: np.ndarray, sigma_z: float, sigma_eta: float
) -> tuple[np.ndarray, np.ndarray]:
    """(μ_N, Σ_N) from all N measurements at once, (4.37)–(4.38)."""
    phi = basis(x)  # (N, M)
    precision = np.eye(basis.size) / sigma_z**2 + phi.T @ phi / sigma_eta**2
    cov = np.linalg.inv(precision)
    return cov @ (phi.T @ y) / sigma_eta**2, cov
