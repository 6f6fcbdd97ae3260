"""Compiled step of the samplers (numba): one vehicle's step, and blocks of steps of many.

Both the vectorised engine and a single robot's planner call `vehicle_step`, so the two
forms run the same arithmetic on the same per-vehicle streams (streams.py) and give the
same samples. Invalid proposals are redrawn until valid (thesis §3.4.1).
Algorithm 3.1 with process and measurement noise, 4.1 (variable velocity), 4.2 (proposal
bias) and 4.4 (sharing the group's best measurement); docstrings of samplers.py give the
equations.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from controllers.mcmc.streams import (
    draw_in_disc,
    draw_normal,
    draw_uniform,
    load,
    store,
)

# Indices into the parameter vector P.
SPEED, PERIOD, RD, G1, G2, DELTA, BD1, BD2 = 0, 1, 2, 3, 4, 5, 6, 7
VV, VMIN, SIGV, BETAV = 8, 9, 10, 11
NH, SIGB, HD1, HD2, HEPS, SHARE = 12, 13, 14, 15, 16, 17
CLEAR = 18  # least distance to the obstacle segments (robots on the bed, §4.5.2)
N_PARAMS = 19
# Slots of one vehicle's state vector, which `vehicle_step` reads and overwrites: the
# position (on return the nominal next one, before process noise), the heading with its
# cosine and sine (kept with it: turns are rare), the speed, and the best measurement's
# position and value (x̄, ȳ); S_HOLD > 0 makes the vehicle stay where it is this step (a
# robot cornered by the others waits a period, §4.5.2), cleared by a successful step.
S_X, S_Y, S_TH, S_COS, S_SIN, S_V, S_BX, S_BY, S_BC, S_HOLD = range(10)
N_STATE = 10
# Domain kinds; field kinds.
DISC, RECT, POLY = 0, 1, 2
GAUSS, EXPO = 0, 1
# Status codes; proposals drawn before a vehicle is declared stuck (Xn cannot be empty
# under Assumption 3.6, so this only trips on a broken domain).
OK, NO_VALID_PROPOSAL = 0, 1
MAX_DRAWS = 100_000
# Uniform draws after which the heading grid is searched for any admissible heading, so a
# robot boxed in by the others fails fast instead of after MAX_DRAWS (no draws are taken).
GRID_CHECK = 1024
NO_OBSTACLES = np.zeros((0, 4))
# Biased proposals rejected before the truncated normal is drawn on a heading grid: when
# the bias points out of Xn with a narrow σ, the valid headings lie many σ away.
BIAS_DRAWS = 64
GRID = 720  # headings of that grid (0.5°)
CELL_CHUNK = 4096  # steps whose histogram cells a run buffers before counting them

TWO_PI = 2.0 * math.pi
FIELD_CUT = 100.0  # exponents beyond which a source's term is left out (field_value)
DECIDE_MARGIN = 1e-9  # bounds-only decisions keep this clear of the exact value (_below)
# Fast-math without contraction or reassociation: FMA fusion depends on the surrounding
# code, and the engine and a lone robot must compute the same bits (tests/test_mcmc_forms).
_FAST = {"afn", "nnan", "ninf", "nsz", "arcp"}
_jit = nb.njit(cache=True, fastmath=_FAST, error_model="numpy", inline="always")
_cold = nb.njit(cache=True, fastmath=_FAST, error_model="numpy")  # rare paths: called
# A chunk's loop is compiled on its own, not inlined into `run_block`: inlined, the parallel
# loop's passes ran over every step variant's code, and a cold compile took 413 s (147 s so).
_chunk = nb.njit(cache=True, fastmath=_FAST, error_model="numpy")


@_jit
def inside(kind, dpar, verts, px, py, margin):
    """Is (px, py) in the domain eroded by `margin`?"""
    if kind == DISC:
        r = dpar[0] - margin
        return px * px + py * py <= r * r
    if kind == RECT:
        return (dpar[0] + margin <= px <= dpar[1] - margin) and (
            dpar[2] + margin <= py <= dpar[3] - margin
        )
    n = verts.shape[0]
    crossings = 0
    dmin = 1e300  # not inf: fast-math `ninf` (see _truncated_on_grid)
    for a in range(n):
        b = (a + 1) % n
        ax, ay, bx, by = verts[a, 0], verts[a, 1], verts[b, 0], verts[b, 1]
        if (ay > py) != (by > py):
            if px < (bx - ax) * (py - ay) / (by - ay) + ax:
                crossings += 1
        ex, ey = bx - ax, by - ay
        t = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
        t = min(max(t, 0.0), 1.0)
        dx, dy = px - (ax + t * ex), py - (ay + t * ey)
        dmin = min(dmin, dx * dx + dy * dy)
    return crossings % 2 == 1 and dmin >= margin * margin


@_jit
def field_value(fkind, src, w, rates, px, py):
    """C(x) of (3.38) or (4.45). A source's term whose exponent is below −FIELD_CUT is
    left out without calling exp: e^−100 ≈ 4e-44 lies ~27 orders below the last bit of
    any measurement with sensor noise, and most of a study's steps are that far from
    every source (~85 % of the AUV study's beyond e^−60), so the field costs a few ns."""
    c = 0.0
    for j in range(src.shape[0]):
        dx, dy = px - src[j, 0], py - src[j, 1]
        d2 = dx * dx + dy * dy
        if fkind == GAUSS:
            e = rates[j] * d2
            if e < FIELD_CUT:
                c += w[j] * math.exp(-e)
        elif rates[j] * rates[j] * d2 < FIELD_CUT * FIELD_CUT:
            c += w[j] * math.exp(-rates[j] * math.sqrt(d2))
    return c


@_jit
def _sigmoid(z):
    return 0.5 * (1.0 + math.tanh(0.5 * z))


@_jit
def _below(u, a, b, z):
    """Is u < a + b σ(z) (b ≥ 0, σ the logistic)? Decided by bounds of σ from
    e^t ≥ 1 + t + t²/2 + t³/6 = D − 1 (t = |z|): σ(z) ≤ 1/D for z < 0, ≥ 1 − 1/D for
    z ≥ 0, where u lies clear of them by far more than the exact form's rounding
    (DECIDE_MARGIN); else −1, and the caller compares with the exact form. A decision
    therefore equals the exact comparison's (the chains do not change), and tanh is
    skipped on nearly every step (in the AUV study the band is ~1e-4 wide)."""
    t = abs(z)
    d = 2.0 + t * (1.0 + t * (0.5 + t * (1.0 / 6.0)))
    if z < 0.0:  # 0 < σ ≤ 1/d
        if u < a - DECIDE_MARGIN:
            return 1
        if (u - a - DECIDE_MARGIN) * d >= b:
            return 0
    else:  # 1 − 1/d ≤ σ < 1
        if u >= a + b + DECIDE_MARGIN:
            return 0
        if (a + b - DECIDE_MARGIN - u) * d > b:
            return 1
    return -1


@_jit
def _heading_factor(psi, d2):
    """f2 of (3.44): 1 for a heading at least π/2 + d2 away from the outward normal
    (ψ its angle to it, in [0, 2π)), ramping to 0 within d2 of pointing along it."""
    if psi < 0.5 * math.pi:
        return min(max((d2 - 0.5 * math.pi + psi) / d2, 0.0), 1.0)
    if psi < 1.5 * math.pi:
        return 1.0
    return min(max((d2 + 1.5 * math.pi - psi) / d2, 0.0), 1.0)


@_cold
def _rect_border(dpar, x, y, th, reach, d1, d2):
    """The disc's λ per edge of a rectangle, multiplied: f1 from the distance to that edge
    beyond `reach` (3.43), f2 from the heading against its outward normal (3.44), so a
    vehicle near an edge and heading out of it (near a corner, out of either) turns."""
    lam = 1.0
    for e in range(4):
        if e == 0:
            dist, normal = x - dpar[0], math.pi  # west edge, outward −x
        elif e == 1:
            dist, normal = dpar[1] - x, 0.0
        elif e == 2:
            dist, normal = y - dpar[2], -0.5 * math.pi
        else:
            dist, normal = dpar[3] - y, 0.5 * math.pi
        f1 = min(max((dist - reach) / d1, 0.0), 1.0)
        if f1 < 1.0:
            f2 = _heading_factor((th - normal) % TWO_PI, d2)
            lam *= 1.0 - (1.0 - f1) * (1.0 - f2)
    return lam


@_jit
def border(kind, dpar, x, y, th, step, rd, d1, d2, keep):
    """λ(s): (3.42)–(3.44) on a disc, and on a rectangle with its border on (dpar[4]);
    0 wherever keeping θ leaves Xn (`keep` False)."""
    if not keep:
        return 0.0
    if kind == RECT and dpar.shape[0] > 4 and dpar[4] > 0.0:
        return _rect_border(dpar, x, y, th, 2.0 * (step + rd), d1, d2)
    if kind != DISC:
        return 1.0
    edge = dpar[0] - 2.0 * (step + rd)
    r2 = x * x + y * y
    inner = edge - d1
    if inner > 0.0 and r2 < inner * inner:
        return 1.0  # f1 = 1: deep inside, every heading is safe
    f1 = min(max((edge - math.sqrt(r2)) / d1, 0.0), 1.0)
    f2 = _heading_factor((th - math.atan2(y, x)) % TWO_PI, d2)
    return 1.0 - (1.0 - f1) * (1.0 - f2)


@_jit
def turn_probability(P, meas, lam):
    """α = 1 − (1 − 1/(1 + e^{−g1 (ȳ − g2)})) λ / (1 + δ), thesis (3.40); α ≥ 1 − 1/(1+δ)."""
    return 1.0 - (1.0 - _sigmoid(P[G1] * (meas - P[G2]))) * lam / (1.0 + P[DELTA])


@_jit
def turns(P, meas, lam, u):
    """u < α of (3.40) (a U[0, 1) draw u: the turn is taken), without tanh unless u lies
    within ~1e-4 of α (`_below`)."""
    a = lam / (1.0 + P[DELTA])  # α = (1 − a) + a σ(z)
    below = _below(u, 1.0 - a, a, P[G1] * (meas - P[G2]))
    if below < 0:
        return u < turn_probability(P, meas, lam)
    return below == 1


@_cold
def _truncated_on_grid(
    kind, dpar, verts, nx, ny, step, margin, bias, sigma, u, obs, length, clearance
):
    """Inverse-CDF draw of N(bias, σ²), wrapped, restricted to the valid headings of a
    0.5° grid (log-weights, so tails 30 σ out still count). Returns (found, heading).

    No infinity or NaN marks an invalid heading: the kernel is compiled with fast-math
    (`ninf`, `nnan`), under which comparisons with them are undefined — a mask does.
    """
    ok = np.zeros(GRID, dtype=np.bool_)
    logw = np.zeros(GRID)
    top, any_ok = 0.0, False
    for j in range(GRID):
        c = -math.pi + TWO_PI * (j + 0.5) / GRID
        if _valid(kind, dpar, verts, nx, ny, step, c, margin, obs, length, clearance):
            d = (c - bias + math.pi) % TWO_PI - math.pi
            logw[j] = -0.5 * (d / sigma) ** 2
            ok[j] = True
            if not any_ok or logw[j] > top:
                top, any_ok = logw[j], True
    if not any_ok:
        return False, 0.0
    total = 0.0
    for j in range(GRID):
        if ok[j]:
            total += math.exp(logw[j] - top)
    target, acc = u * total, 0.0
    last = 0
    for j in range(GRID):
        if ok[j]:
            acc += math.exp(logw[j] - top)
            last = j
            if acc >= target:
                return True, -math.pi + TWO_PI * (j + 0.5) / GRID
    return True, -math.pi + TWO_PI * (last + 0.5) / GRID


@_jit
def cos_sin(th):
    """cos θ, sin θ: one implementation for the engine and the robot, so bits agree."""
    return math.cos(th), math.sin(th)


@_jit
def _point_segment2(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    s = 0.0
    if ee > 0.0:
        s = min(max(((px - ax) * ex + (py - ay) * ey) / ee, 0.0), 1.0)
    dx, dy = px - (ax + s * ex), py - (ay + s * ey)
    return dx * dx + dy * dy


@_jit
def _crosses(ax, ay, bx, by, cx, cy, dx, dy):
    """Do segments a-b and c-d properly intersect (orientation signs differ both ways)?"""
    d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


@_cold
def clear_of(obs, ax, ay, bx, by, clearance):
    """Does the segment a→b keep `clearance` from every obstacle segment of `obs` (M, 4)
    (a standing robot is a segment of zero length)? Swept sets are compared, not
    positions at equal times: a robot on its Dubins path runs ahead of or behind the
    nominal motion by much more than it strays from the segment (mcmc_planner.py).
    Two robots already closer than `clearance` (tracking errors, a wait) may part but
    not come closer: against such a neighbour the clearance is the distance between
    the segments' starts, else no heading would ever be admissible for either."""
    c2 = clearance * clearance
    for j in range(obs.shape[0]):
        cx, cy, dx, dy = obs[j, 0], obs[j, 1], obs[j, 2], obs[j, 3]
        if _crosses(ax, ay, bx, by, cx, cy, dx, dy):
            return False
        d = min(
            min(_point_segment2(ax, ay, cx, cy, dx, dy), _point_segment2(bx, by, cx, cy, dx, dy)),
            min(_point_segment2(cx, cy, ax, ay, bx, by), _point_segment2(dx, dy, ax, ay, bx, by)),
        )
        now = (ax - cx) * (ax - cx) + (ay - cy) * (ay - cy)
        if d < min(c2, now * (1.0 - 1e-9)):
            return False
    return True


@_jit
def _valid(kind, dpar, verts, nx, ny, step, c, margin, obs, length, clearance):
    """θ̃ = c admissible (3.15): the next-next position in Xn and, on the bed, the next
    segment (of `length`) clear of the other robots' (§4.5.2)."""
    cc, sc = math.cos(c), math.sin(c)
    if not inside(kind, dpar, verts, nx + step * cc, ny + step * sc, margin):
        return False
    return obs.shape[0] == 0 or clear_of(obs, nx, ny, nx + length * cc, ny + length * sc, clearance)


@_cold
def _any_valid(kind, dpar, verts, nx, ny, step, margin, obs, length, clearance):
    for j in range(GRID):
        c = -math.pi + TWO_PI * (j + 0.5) / GRID
        if _valid(kind, dpar, verts, nx, ny, step, c, margin, obs, length, clearance):
            return True
    return False


@_jit
def vehicle_step(P, dom, s, meas, ps, i, gx, gy, gc, obs):
    """One step of one vehicle with measurement `meas` at its position: its state vector
    `s` (slots S_*) becomes the next state, the position the nominal next one.

    `dom` is the encoded domain (kind, parameters, vertices). Draws come from planner
    stream i of the state array `ps` (stored back whatever the status); (gx, gy, gc) is
    the group's best current measurement, for sharing (Alg. 4.4). `obs` (M, 4) are the
    other robots' segments over the next period (§4.5.2; none for point vehicles): a
    heading whose next segment comes within P[CLEAR] of one is not admissible, and keeping
    the heading then forces the turn, as leaving Xn does (Assumption 3.3). Returns a
    status code; on NO_VALID_PROPOSAL `s` is unchanged.
    """
    code, nx, ny, th, ct, st, v, bx, by, bc, g = step(
        P, dom, s[S_X], s[S_Y], s[S_TH], s[S_COS], s[S_SIN], s[S_V], s[S_BX], s[S_BY],
        s[S_BC], s[S_HOLD] > 0.0, meas, load(ps, i), gx, gy, gc, obs,
    )  # fmt: skip
    store(ps, i, g)
    if code == OK:
        s[S_X], s[S_Y], s[S_TH], s[S_COS], s[S_SIN], s[S_V] = nx, ny, th, ct, st, v
        s[S_BX], s[S_BY], s[S_BC] = bx, by, bc
        s[S_HOLD] = 0.0
    return code


@_jit
def step(P, dom, x, y, th, ct, st, v, bx, by, bc, hold, meas, g, gx, gy, gc, obs):
    """`vehicle_step` on the state's values and the planner generator g held in values
    (streams.draw): returns (status, x, y, θ, cos θ, sin θ, v, position of x̄ (2 values),
    C̄) of the next state (the position the nominal next one), and the next g: the
    engine's loop passes its state as values, the robot's planner as a vector."""
    kind, dpar, verts = dom
    step_max = P[SPEED] * P[PERIOD]
    margin = 2.0 * P[RD]
    if hold:
        nx, ny = x, y
    else:
        nx = x + v * P[PERIOD] * ct
        ny = y + v * P[PERIOD] * st
    new_v = v
    if P[VV] > 0.0:  # Alg. 4.1: speed proposal first, truncated Gaussian, accepted with β
        mean = P[VMIN] + (P[SPEED] - P[VMIN]) * (1.0 - meas)
        for _ in range(MAX_DRAWS):
            z, g = draw_normal(g)
            c = mean + P[SIGV] * z
            if P[VMIN] <= c <= P[SPEED]:
                break
        u, g = draw_uniform(g)
        if u < P[BETAV]:
            new_v = c
    # Turn decision from y(x_k) and λ(s_k) (3.40), before any proposal is drawn.
    length = new_v * P[PERIOD]
    clearance = P[CLEAR]
    keep = inside(kind, dpar, verts, nx + step_max * ct, ny + step_max * st, margin)
    if keep and obs.shape[0] > 0:
        keep = clear_of(obs, nx, ny, nx + length * ct, ny + length * st, clearance)
    lam = border(kind, dpar, x, y, th, step_max, P[RD], P[BD1], P[BD2], keep)
    new_th, nct, nst = th, ct, st
    u, g = draw_uniform(g)
    if turns(P, meas, lam, u):
        found = False
        if P[NH] > 0.0:  # Alg. 4.2: N(θ_bias, σ²) truncated to the valid headings
            bias = math.atan2(by - y, bx - x)  # (4.22): towards x̄_k, from x_k
            for _ in range(BIAS_DRAWS):
                z, g = draw_normal(g)
                c = bias + P[SIGB] * z
                if _valid(kind, dpar, verts, nx, ny, step_max, c, margin, obs, length, clearance):
                    found = True
                    break
            if not found:  # the valid headings lie far in the normal's tail: draw on a grid
                u, g = draw_uniform(g)
                found, c = _truncated_on_grid(
                    kind, dpar, verts, nx, ny, step_max, margin, bias, P[SIGB], u, obs,
                    length, clearance,
                )  # fmt: skip
        else:  # Alg. 3.1: uniform on the valid headings (3.14)
            for n in range(MAX_DRAWS):
                u, g = draw_uniform(g)
                c = -math.pi + TWO_PI * u
                if _valid(kind, dpar, verts, nx, ny, step_max, c, margin, obs, length, clearance):
                    found = True
                    break
                if n == GRID_CHECK and not _any_valid(
                    kind, dpar, verts, nx, ny, step_max, margin, obs, length, clearance
                ):
                    break
        if not found:
            return NO_VALID_PROPOSAL, x, y, th, ct, st, v, bx, by, bc, g
        new_th = (c + math.pi) % TWO_PI - math.pi
        nct, nst = cos_sin(new_th)
    nbx, nby, nbc = bx, by, bc
    if P[NH] > 0.0:  # memory h: own (x_k, ȳ_k), or the group's best (Alg. 4.4)
        if P[SHARE] > 0.0:
            cx, cy, cc = gx, gy, gc
        else:
            cx, cy, cc = x, y, meas
        u, g = draw_uniform(g)
        z = P[HD2] * (cc - bc)
        take = _below(u, P[HEPS], P[HD1] - P[HEPS], z)
        if take < 0:
            take = u < (P[HD1] - P[HEPS]) * _sigmoid(z) + P[HEPS]
        if take:
            nbx, nby, nbc = cx, cy, cc
    return OK, nx, ny, new_th, nct, nst, new_v, nbx, nby, nbc, g


@_jit
def step_disc(P, dpar, x, y, th, ct, st, meas, g):
    """`step` for the case most studies run: Algorithm 3.1 on a disc, a point vehicle at
    v̄ (no VV, NH, obstacles or wait). The same arithmetic in the same order, so the same
    bits (tests/test_mcmc_forms checks the engine against the robot's general step);
    without the general step's branches the engine's loop runs ~12 % faster. Draws come
    from the planner generator g held in values (streams.draw). Returns (status, nominal
    next x, y, θ, cos θ, sin θ, the next g)."""
    step_max = P[SPEED] * P[PERIOD]
    nx, ny = x + step_max * ct, y + step_max * st
    r_in = dpar[0] - 2.0 * P[RD]  # Xn's radius (3.15)
    px, py = nx + step_max * ct, ny + step_max * st
    keep = px * px + py * py <= r_in * r_in
    inner = dpar[0] - 2.0 * (step_max + P[RD]) - P[BD1]  # as `border` has it
    if keep and inner > 0.0 and x * x + y * y < inner * inner:
        lam = 1.0
    else:
        lam = border(DISC, dpar, x, y, th, step_max, P[RD], P[BD1], P[BD2], keep)
    u, g = draw_uniform(g)
    if not turns(P, meas, lam, u):
        return OK, nx, ny, th, ct, st, g
    for _ in range(MAX_DRAWS):  # uniform on the valid headings (3.14)
        u, g = draw_uniform(g)
        c = -math.pi + TWO_PI * u
        px, py = nx + step_max * math.cos(c), ny + step_max * math.sin(c)
        if px * px + py * py <= r_in * r_in:
            new_th = (c + math.pi) % TWO_PI - math.pi
            nct, nst = cos_sin(new_th)
            return OK, nx, ny, new_th, nct, nst, g
    return NO_VALID_PROPOSAL, x, y, th, ct, st, g


@_jit
def _measure_g(fld, r, sigma, g, x, y):
    """ȳ = clip(C(x) + η, 0, 1) (3.22), (3.23), η drawn from the environment generator g
    held in values: (ȳ, the next g)."""
    fkind, src, w, rates = fld
    eta, g = draw_normal(g)
    c = field_value(fkind, src[r], w, rates, x, y) + sigma * eta
    return min(max(c, 0.0), 1.0), g


@_jit
def _measure(fld, r, sigma, es, i, x, y):
    """`_measure_g` on environment stream i of the state array es."""
    meas, g = _measure_g(fld, r, sigma, load(es, i), x, y)
    store(es, i, g)
    return meas


@_jit
def _advance(P, dom, x, y, th, ct, st, sp, hx, hy, hc, meas, ge, gp, gx, gy, gc):
    """One vehicle's step and its process noise w, uniform on the disc of radius r_D
    (3.12), from its environment and planner generators ge, gp held in values: (status,
    x, y, θ, cos θ, sin θ, v, x̄ (2 values), C̄) of the next state, the position the true
    one, and the next ge, gp."""
    code, nx, ny, th, ct, st, sp, hx, hy, hc, gp = step(
        P, dom, x, y, th, ct, st, sp, hx, hy, hc, False, meas, gp, gx, gy, gc, NO_OBSTACLES
    )
    wx, wy, ge = draw_in_disc(ge, P[RD])
    return code, nx + wx, ny + wy, th, ct, st, sp, hx, hy, hc, ge, gp


@_jit
def cell_of(bounds, grid, sx, sy, px, py):
    """The histogram cell of (px, py), clamped to the grid (sx, sy: cells a metre); cells
    are x-major, as `metrics.bin_index` numbers them."""
    ix = min(max(int((px - bounds[0]) * sx), 0), grid[0] - 1)
    iy = min(max(int((py - bounds[2]) * sy), 0), grid[1] - 1)
    return ix * grid[1] + iy


@_chunk
def _chunk_alone(
    plain, P, dom, fld, r, sigma, es, ps, i0, state, bounds, grid, cells, k0, n, status, trace
):
    """Steps k0 … k0 + n − 1 of a run whose vehicles are independent (no shared best,
    Alg. 4.4): one vehicle at a time through the chunk, its state and its generators in
    registers (1.3x on one core: the step's arithmetic no longer waits on stores to
    arrays). Each vehicle draws from its own streams in the same order as in
    `_chunk_shared`, so the numbers are the same.

    `plain` (a literal: each value compiles on its own, the other branch pruned) takes
    `step_disc`'s case, where speed and best measurement do not change. The generators are
    held in values through the chunk and stored at its end: with the stream arrays passed
    into each draw, the compiled loop took and released an atomic reference count on them
    around the measurement and the step, and stored the state after every draw (51.9 →
    43.6 ns a step in `step_disc`'s case, one thread)."""
    nb.literally(plain)
    x, y, th, ct, st, sp, hx, hy, hc = state
    sx = grid[0] / (bounds[1] - bounds[0])
    sy = grid[1] / (bounds[3] - bounds[2])
    for j in range(x.shape[0]):
        i = i0 + j
        a, b, t, c, s, v, p, q, m = x[j], y[j], th[j], ct[j], st[j], sp[j], hx[j], hy[j], hc[j]
        ge, gp = load(es, i), load(ps, i)
        for k in range(n):
            meas, ge = _measure_g(fld, r, sigma, ge, a, b)
            if plain:
                code, a, b, t, c, s, gp = step_disc(P, dom[1], a, b, t, c, s, meas, gp)
                wx, wy, ge = draw_in_disc(ge, P[RD])
                a, b = a + wx, b + wy
            else:
                code, a, b, t, c, s, v, p, q, m, ge, gp = _advance(
                    P, dom, a, b, t, c, s, v, p, q, m, meas, ge, gp, 0.0, 0.0, -1.0
                )
            if code != OK:  # stuck: the caller raises, so stop drawing
                status[i] = code
                break
            cells[k, j] = cell_of(bounds, grid, sx, sy, a, b)
            if trace.shape[0] > 0:
                trace[k0 + k, j, 0], trace[k0 + k, j, 1] = a, b
        store(es, i, ge)
        store(ps, i, gp)
        if status[i] != OK:
            return
        x[j], y[j], th[j], ct[j], st[j], sp[j], hx[j], hy[j], hc[j] = a, b, t, c, s, v, p, q, m


@_chunk
def _chunk_shared(
    P, dom, fld, r, sigma, es, ps, i0, state, bounds, grid, cells, k0, n, status, trace
):
    """`_chunk_alone` for a group that shares its best measurement (Alg. 4.4): all its
    vehicles measure before any moves, step by step."""
    x, y, th, ct, st, sp, hx, hy, hc = state
    sx = grid[0] / (bounds[1] - bounds[0])
    sy = grid[1] / (bounds[3] - bounds[2])
    V = x.shape[0]
    meas = np.empty(V)
    for k in range(n):
        gbest, gj = -1.0, 0
        for j in range(V):
            meas[j] = _measure(fld, r, sigma, es, i0 + j, x[j], y[j])
            if meas[j] > gbest:
                gbest, gj = meas[j], j
        gx, gy = x[gj], y[gj]
        for j in range(V):
            i = i0 + j
            code, x[j], y[j], th[j], ct[j], st[j], sp[j], hx[j], hy[j], hc[j], ge, gp = _advance(
                P, dom, x[j], y[j], th[j], ct[j], st[j], sp[j], hx[j], hy[j], hc[j],
                meas[j], load(es, i), load(ps, i), gx, gy, gbest,
            )  # fmt: skip
            store(es, i, ge)
            store(ps, i, gp)
            if code != OK:
                status[i] = code
                return
            cells[k, j] = cell_of(bounds, grid, sx, sy, x[j], y[j])
            if trace.shape[0] > 0:
                trace[k0 + k, j, 0], trace[k0 + k, j, 1] = x[j], y[j]


@nb.njit(cache=True, parallel=True, fastmath=_FAST, error_model="numpy")
def run_block(
    P, dom, fld, sigma, chains, es, ps, bounds, grid, counts, vehicles, nsteps, status, trace
):
    """Advance every run `nsteps` steps; count visits into `counts` (R, bx·by) of the
    grid (bx, by) over `bounds`.

    Vehicles are run-major, `vehicles` per run; es, ps (N, 4) their environment and
    planner streams. `trace` (nsteps, V, 2) receives run 0's positions when it has rows.
    """
    X, TH, SP, BX, BY, BC = chains  # positions, headings, speeds, best (x, y, value)
    plain = dom[0] == DISC and P[VV] == 0.0 and P[NH] == 0.0  # step_disc's case
    no_trace = trace[:0]
    for r in nb.prange(counts.shape[0]):
        V = vehicles
        i0 = r * V
        # The run's state in local arrays, written back after the block, and its cells
        # in a buffer counted after each chunk: stores to the caller's arrays would make
        # every later load wait on them (the counts' stores had cost a sixth of a step).
        # A chunk's buffer and the run's row of counts stay in cache through the block.
        run = slice(i0, i0 + V)
        ct, st = np.empty(V), np.empty(V)
        for j in range(V):
            ct[j], st[j] = cos_sin(TH[i0 + j])
        state = (
            X[run, 0].copy(), X[run, 1].copy(), TH[run].copy(), ct, st, SP[run].copy(),
            BX[run].copy(), BY[run].copy(), BC[run].copy(),
        )  # fmt: skip
        cells = np.empty((min(nsteps, CELL_CHUNK), V), dtype=np.int32)
        cr = counts[r]
        tr = trace if r == 0 else no_trace
        for k0 in range(0, nsteps, CELL_CHUNK):
            n = min(nsteps - k0, CELL_CHUNK)
            if P[SHARE] > 0.0:
                _chunk_shared(P, dom, fld, r, sigma, es, ps, i0, state, bounds, grid,
                              cells, k0, n, status, tr)  # fmt: skip
            elif plain:
                _chunk_alone(True, P, dom, fld, r, sigma, es, ps, i0, state, bounds, grid,
                             cells, k0, n, status, tr)  # fmt: skip
            else:
                _chunk_alone(False, P, dom, fld, r, sigma, es, ps, i0, state, bounds, grid,
                             cells, k0, n, status, tr)  # fmt: skip
            if status[i0 : i0 + V].any():
                break  # the chunk stopped where a vehicle found no valid heading
            for k in range(n):
                for j in range(V):
                    cr[cells[k, j]] += 1
        x, y, th, _, _, sp, hx, hy, hc = state
        X[run, 0], X[run, 1], TH[run], SP[run] = x, y, th, sp
        BX[run], BY[run], BC[run] = hx, hy, hc
