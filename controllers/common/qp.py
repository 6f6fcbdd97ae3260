"""The QP pieces every MPC shares: solver options and the one solve-or-fallback check.

CasADi's conic interfaces report a failed solve three ways — a raised RuntimeError (some
plugins), `success: False` in the stats, or a non-finite solution — and an MPC must treat
all three alike: apply its documented fallback and count it, never fly a NaN.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

# qpOASES' own MPC settings (its Options::setToMPC): no ramping, flipping bounds or
# null-space curvature tests, no refinement; the same solutions, a steadier solve time.
QPOASES_MPC = {
    "printLevel": "none",
    "enableRamping": False,
    "enableFlippingBounds": False,
    "enableNZCTests": False,
    "enableDriftCorrection": 0,
    "numRefinementSteps": 0,
    "enableFarBounds": True,
}
OSQP_TIGHT = {
    "osqp": {"verbose": False, "eps_abs": 1e-6, "eps_rel": 1e-6, "polish": True},
    "warm_start_primal": True,
    "warm_start_dual": True,
}
# Options of the condensed (dense) problems, by solver.
CONDENSED_OPTIONS = {"qpoases": QPOASES_MPC, "osqp": OSQP_TIGHT}
# Options of the stage-wise (block-banded) problems, by solver. HPIPM's `speed_abs`:
# relative tolerances stalled at ψ ≈ 3π (docs/heli.md).
STAGEWISE_OPTIONS = {
    "hpipm": {"hpipm": {"iter_max": 50, "mode": "speed_abs", "warm_start": 0}},
    "osqp": OSQP_TIGHT,
}


def solver_options(table: dict[str, dict], solver: str, overrides: dict) -> dict:
    """A solver's options from `table`, the caller's overrides on top; failures reported,
    not raised (`error_on_fail: False`), so the MPC's fallback handles them."""
    opts = {**table.get(solver, {}), **overrides}
    opts.setdefault("error_on_fail", False)
    return opts


def attempt(
    call: Callable[[], Any], stats: Callable[[], dict], primal: Callable[[Any], np.ndarray]
) -> tuple[Any, np.ndarray | None, str]:
    """Run a solve: `call()` solves, `stats()` reads the solver's stats after it,
    `primal(result)` the solution vector. Returns (result, z, status); z is None when the
    solver raised, reported no success, or returned a non-finite vector."""
    try:
        result = call()
    except RuntimeError as e:
        return None, None, str(e)
    s = stats()
    status = str(s.get("return_status", ""))
    z = primal(result)
    if not s.get("success", False) or not np.all(np.isfinite(z)):
        return result, None, status
    return result, z, status
