"""The shipped flight controller's stability margin against the attitude dynamics (6.5)
leaves out: how far the cyclic's phase may turn its push before the hover loop fails, for
each flybar response and lateral gain (issue 32, part 3: weights from a stated robustness
analysis).

The loop is the shipped `MPCFlight` itself — its Kalman filter, delay prediction and MPC
— closed around a linear hover plant with what (6.5) neglects: the flybar's second-order
attitude response (ω_f, ζ_f = the model file's), the cyclic's push turned by θ, the rotors'
thrust lag, the lateral gains (g_bx, g_by) scaled by γ, and the lab's timing (pose 10 ms
after its exposure, the command acting 19.5 ms after it: the `lab` profile's DSM2 phase).
No noise, no gusts: from a 7-cm horizontal offset, a loop holds when its horizontal error
over 8–12 s has fallen below 5 % of its largest in the first 4 s (its slowest lateral mode
decays faster than 0.75 s⁻¹); θ* is the largest phase that holds, by bisection to 0.01 rad.
The height and heading loops are not this analysis' (the cyclic's phase does not reach
them at hover).

Printed: θ* per (ω_f, γ) for the weights asked, beside the posterior's largest phase and
smallest ω_f (scenarios/priors/mcx2_attitude_posterior.json), so a weight choice is read
off against the calibrated airframe, not tuned on one flight.

    python tools/heli_robustness.py [--kind ltv|lti] [--R 8,8,2,2] [--Q ...] [--particles]
        [--posterior priors/mcx2_attitude_posterior.json] [--flybar 12,17.7] [--gains 0.8,1.2]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

import rcsim  # noqa: F401
from controllers.common.roles import HeliContext
from controllers.heli.flight import MPCFlight, MPCFlightConfig, Weights
from controllers.heli.ltv import LTV_Q, LTV_R
from controllers.heli.model import U_HIGH, U_LOW, HeliParams
from controllers.heli.mpc import LTI_Q, LTI_R
from controllers.heli.trajectory import held_setpoints
from rcsim.config.heli import attitude_posterior
from rcsim.paths import scenarios_dir
from rcsim.world import heli_plant_values

G = 9.81
PERIOD, LATENCY, PHASE = 0.02, 0.01, 0.0195  # s: Vicon, pose latency, `lab`'s DSM2 phase
SUB = 10  # plant steps a period (RK4)
POSTERIOR = "priors/mcx2_attitude_posterior.json"


def plant_rates(x: np.ndarray, u: np.ndarray, a: dict) -> np.ndarray:
    """The linear hover plant: x = (p 3, ψ, v 3, ω, pitch, pitch rate, tilt_y, its rate,
    thrust acceleration); small angles, heading near 0."""
    dx = np.zeros_like(x)
    dx[0:4] = x[4:8]
    c, s = math.cos(a["theta"]), math.sin(a["theta"])
    ax, ay = a["gamma"] * a["bx"] * u[0], a["gamma"] * a["by"] * u[1]
    ax, ay = c * ax - s * ay, s * ax + c * ay
    wf, zf = a["wf"], a["zeta"]
    dx[4] = a["kx"] * x[4] + G * x[8]
    dx[5] = a["ky"] * x[5] + G * x[10]
    dx[6] = x[12] - G
    dx[7] = a["kpsi"] * x[7] + a["bpsi"] * u[3]
    dx[8], dx[9] = x[9], wf * wf * (ax / G - x[8]) - 2 * zf * wf * x[9]
    dx[10], dx[11] = x[11], wf * wf * (ay / G - x[10]) - 2 * zf * wf * x[11]
    dx[12] = (a["bz"] * u[2] - x[12]) / a["motor_lag"]
    return dx


def holds(params: HeliParams, config: MPCFlightConfig, a: dict, seconds: float = 12.0) -> bool:
    """Whether the shipped loop brings the plant `a` back from an offset (module doc)."""
    ref = held_setpoints([(0.0, 0.0, 0.0, 1.0, 0.0)], seconds + 1.0, PERIOD)
    context = HeliContext(PERIOD, np.array([0.0, 0.0, 1.0, 0.0]), params, ref, U_LOW, U_HIGH,
                          delay=PHASE, latency=LATENCY)  # fmt: skip
    flight = MPCFlight(config, context)
    x = np.zeros(13)
    x[:4] = (0.05, -0.05, 1.0, 0.0)
    x[12] = G
    u_now = u_next = np.array([0.0, 0.0, params.hover_uz, 0.0])
    h = PERIOD / SUB
    errors = []
    for k in range(round(seconds / PERIOD)):
        errors.append(float(np.hypot(x[0], x[1])))
        if not np.all(np.isfinite(x)) or errors[-1] > 5.0:
            return False
        u_next = np.clip(flight.step(x[:4].copy(), k * PERIOD + LATENCY), U_LOW, U_HIGH)
        for i in range(SUB):  # the last command until PHASE after the exposure, then this
            if abs(i * h - PHASE) < 1e-9 or (i * h < PHASE < (i + 1) * h):
                u_now = u_next
            k1 = plant_rates(x, u_now, a)
            k2 = plant_rates(x + 0.5 * h * k1, u_now, a)
            k3 = plant_rates(x + 0.5 * h * k2, u_now, a)
            k4 = plant_rates(x + h * k3, u_now, a)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    e = np.array(errors)
    n = round(4.0 / PERIOD)
    return bool(e[-n:].max() < 0.05 * e[:n].max())


def largest_phase(params, config, a: dict, hi: float = 1.2) -> float:
    """θ*: the largest cyclic phase the loop holds at (0 if it fails without one)."""
    if not holds(params, config, {**a, "theta": 0.0}):
        return 0.0
    lo = 0.0
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(params, config, {**a, "theta": mid}) else (lo, mid)
    return lo


def loop(kind: str, Q: tuple, R: tuple) -> tuple[HeliParams, MPCFlightConfig, dict]:
    """The shipped flight controller of `kind` with weights (Q, R), the identified model
    it reads, and the linear plant's values from the model file (all but ω_f, θ, γ)."""
    config = MPCFlightConfig(kind=kind, **{f"{kind}_weights": Weights(Q, R)})
    params = HeliParams.from_mapping(json.loads((scenarios_dir() / config_model()).read_text()))
    v = heli_plant_values()
    base = {"bx": v["gain_bx"], "by": v["gain_by"], "bz": v["gain_bz"], "bpsi": v["gain_bpsi"],
            "kx": v["drag_kx"], "ky": v["drag_ky"], "kpsi": v["yaw_damping"],
            "motor_lag": v["motor_lag"], "zeta": v["flybar_damping"]}  # fmt: skip
    return params, config, base


def phase_margins(kind: str, Q: tuple, R: tuple, flybars, gamma: float = 1.0) -> list[float]:
    """θ* at each flybar response ω_f (rad/s) for the loop of `kind` with weights (Q, R)."""
    params, config, base = loop(kind, Q, R)
    return [largest_phase(params, config, {**base, "wf": float(wf), "gamma": gamma})
            for wf in flybars]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", choices=("ltv", "lti"), default="ltv")
    ap.add_argument("--Q", help="11 weights (default: the shipped ones)")
    ap.add_argument("--R", help="4 weights (default: the shipped ones)")
    ap.add_argument("--flybar", default="12,17.7,25,37", help="ω_f (rad/s) to try")
    ap.add_argument("--gains", default="0.8,1.0,1.2", help="γ to try")
    ap.add_argument("--posterior", default=POSTERIOR, help="under scenarios/, or absolute")
    ap.add_argument("--particles", action="store_true",
                    help="whether the loop holds at each posterior particle, each γ")  # fmt: skip
    args = ap.parse_args()
    Q0, R0 = (LTV_Q, LTV_R) if args.kind == "ltv" else (LTI_Q, LTI_R)
    Q = tuple(map(float, args.Q.split(","))) if args.Q else Q0
    R = tuple(map(float, args.R.split(","))) if args.R else R0
    params, config, base = loop(args.kind, Q, R)
    post = attitude_posterior(args.posterior)
    j, k = post.names.index("cyclic_phase"), post.names.index("flybar_frequency")
    print(
        f"{args.kind.upper()} Q {Q} R {R}; the posterior's phase ≤ "
        f"{post.particles[:, j].max():.2f} rad, flybar ≥ {post.particles[:, k].min():.1f} rad/s"
    )
    gains = [float(g) for g in args.gains.split(",")]
    if args.particles:  # each particle's own flybar and phase (the pair is the posterior's)
        held = {g: 0.0 for g in gains}
        for values, weight in zip(post.particles, post.weights, strict=True):
            a = {**base, "wf": float(values[k]), "theta": float(values[j])}
            ok = {g: holds(params, config, {**a, "gamma": g}) for g in gains}
            for g in gains:
                held[g] += weight * ok[g]
            print(
                f"ω_f {values[k]:.1f} rad/s, θ {values[j]:.2f} rad (weight {weight:.3f}): "
                + ", ".join(f"γ {g} {'holds' if ok[g] else 'FAILS'}" for g in gains),
                flush=True,
            )
        print("posterior mass held: " + ", ".join(f"γ {g}: {held[g]:.2f}" for g in gains))
        return
    print("| ω_f (rad/s) | " + " | ".join(f"θ* at γ {g}" for g in args.gains.split(",")) + " |")
    print("|---|" + "---|" * len(args.gains.split(",")))
    for wf in map(float, args.flybar.split(",")):
        cells = [largest_phase(params, config, {**base, "wf": wf, "gamma": float(g)})
                 for g in args.gains.split(",")]  # fmt: skip
        print(f"| {wf:g} | " + " | ".join(f"{c:.2f}" for c in cells) + " |", flush=True)


def config_model() -> str:
    """The identified model file the bed's controller reads (the scenario default)."""
    from rcsim.config.heli import HeliControllerSection

    return HeliControllerSection().model


if __name__ == "__main__":
    main()
