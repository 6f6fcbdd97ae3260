"""Rotor downwash between helicopters: the wake of one pushes down a helicopter below it.

Momentum theory gives a hovering rotor of thrust T and disc area A = πR² the induced
velocity v = √(T / 2ρA) and, after the wake's contraction, 2v in a jet carrying the
momentum flux T. Below that the wake is a round turbulent jet: a Gaussian profile
U(r) = U_c exp(−r² / b²) whose width grows linearly with depth, b = R + k h (k ≈ 0.1,
the spreading rate of round jets: Pope, Turbulent Flows, §5.1; b = R at the disc makes
the profile carry T at the contracted speed 2v), so U_c² = 2T / (ρπb²) and the momentum
flux ρU² stays T in all. A helicopter below takes the flux through its own rotor disc
as a downward force: T (1 − e^{−2R²/b²}) directly beneath and the rotor tip under the
wake, falling off with its horizontal offset. The wake is taken vertical (the formation
flies at under 0.5 m/s against a wake of 2–4 m/s) and the lower rotor's effect on the
upper one is left out.
"""

from __future__ import annotations

import numpy as np

# Polar quadrature nodes on the unit disc (3 rings × 8, area-weighted): the flux through
# a disc offset from the wake's axis, which has no closed form.
_RINGS = np.sqrt((np.arange(3) + 0.5) / 3)
_ANGLES = np.arange(8) * (np.pi / 4)
NODES = np.stack(
    [np.outer(_RINGS, np.cos(_ANGLES)).ravel(), np.outer(_RINGS, np.sin(_ANGLES)).ravel()],
    axis=1,
)  # (24, 2): each node carries 1/24 of the disc's area


def downwash_forces(
    rotors: np.ndarray, thrusts: np.ndarray, radius: float, density: float, spreading: float
) -> np.ndarray:
    """(n,) the downward force (N) on each helicopter from the wakes of those above it;
    `rotors` (n, 3) the rotor hubs' positions, `thrusts` (n,) each rotor's thrust (N)."""
    n = len(rotors)
    out = np.zeros(n)
    area = np.pi * radius * radius
    hubs = np.asarray(rotors, dtype=float).tolist()  # floats: this runs every physics step
    for i, (xi, yi, zi) in enumerate(hubs):  # the wake of helicopter i
        if thrusts[i] <= 0.0:
            continue
        for j, (xj, yj, zj) in enumerate(hubs):
            depth = zi - zj
            if depth <= 0.0:
                continue
            b = radius + spreading * depth
            if (xj - xi) ** 2 + (yj - yi) ** 2 > (radius + 2.0 * b) ** 2:
                continue  # the disc lies where the wake's flux is below e^-8 of its axis'
            uc2 = 2.0 * thrusts[i] / (density * np.pi * b * b)
            r = np.array([xj - xi, yj - yi]) + radius * NODES  # the lower disc's nodes
            flux = uc2 * np.exp(-2.0 * np.sum(r * r, axis=1) / (b * b))
            out[j] += density * area * float(flux.mean())
    return out
