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

from controllers.mcmc.streams import in_disc, normal, uniform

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

TWO_PI = 2.0 * math.pi
# Fast-math without contraction or reassociation: FMA fusion depends on the surrounding
# code, and the engine and a lone robot must compute the same bits (tests/test_mcmc_forms).
_FAST = {"afn", "nnan", "ninf", "nsz", "arcp"}
_jit = nb.njit(cache=True, fastmath=_FAST, error_model="numpy", inline="always")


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
    c = 0.0
    for j in range(src.shape[0]):
        dx, dy = px - src[j, 0], py - src[j, 1]
        if fkind == GAUSS:
            c += w[j] * math.exp(-rates[j] * (dx * dx + dy * dy))
        else:
            c += w[j] * math.exp(-rates[j] * math.sqrt(dx * dx + dy * dy))
    return c


@_jit
def _sigmoid(z):
    return 0.5 * (1.0 + math.tanh(0.5 * z))


@_jit
def _heading_factor(psi, d2):
    """f2 of (3.44): 1 for a heading at least π/2 + d2 away from the outward normal
    (ψ its angle to it, in [0, 2π)), ramping to 0 within d2 of pointing along it."""
    if psi < 0.5 * math.pi:
        return min(max((d2 - 0.5 * math.pi + psi) / d2, 0.0), 1.0)
    if psi < 1.5 * math.pi:
        return 1.0
    return min(max((d2 + 1.5 * math.pi - psi) / d2, 0.0), 1.0)


@_jit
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


@_jit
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


@_jit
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
    stream i of the state array `ps`; (gx, gy, gc) is the group's best current
    measurement, for sharing (Alg. 4.4). `obs` (M, 4) are the other robots' segments over
    the next period (§4.5.2; none for point vehicles): a heading whose next segment comes
    within P[CLEAR] of one is not admissible, and keeping the heading then forces the
    turn, as leaving Xn does (Assumption 3.3). Returns a status code; on
    NO_VALID_PROPOSAL `s` is unchanged.
    """
    kind, dpar, verts = dom
    x, y, th, ct, st, v = s[S_X], s[S_Y], s[S_TH], s[S_COS], s[S_SIN], s[S_V]
    bx, by, bc = s[S_BX], s[S_BY], s[S_BC]
    step_max = P[SPEED] * P[PERIOD]
    margin = 2.0 * P[RD]
    if s[S_HOLD] > 0.0:
        nx, ny = x, y
    else:
        nx = x + v * P[PERIOD] * ct
        ny = y + v * P[PERIOD] * st
    new_v = v
    if P[VV] > 0.0:  # Alg. 4.1: speed proposal first, truncated Gaussian, accepted with β
        mean = P[VMIN] + (P[SPEED] - P[VMIN]) * (1.0 - meas)
        for _ in range(MAX_DRAWS):
            c = mean + P[SIGV] * normal(ps, i)
            if P[VMIN] <= c <= P[SPEED]:
                break
        if uniform(ps, i) < P[BETAV]:
            new_v = c
    # Turn decision from y(x_k) and λ(s_k) (3.40), before any proposal is drawn.
    length = new_v * P[PERIOD]
    clearance = P[CLEAR]
    keep = inside(kind, dpar, verts, nx + step_max * ct, ny + step_max * st, margin)
    if keep and obs.shape[0] > 0:
        keep = clear_of(obs, nx, ny, nx + length * ct, ny + length * st, clearance)
    lam = border(kind, dpar, x, y, th, step_max, P[RD], P[BD1], P[BD2], keep)
    alpha = turn_probability(P, meas, lam)
    new_th, nct, nst = th, ct, st
    if uniform(ps, i) < alpha:
        found = False
        if P[NH] > 0.0:  # Alg. 4.2: N(θ_bias, σ²) truncated to the valid headings
            bias = math.atan2(by - y, bx - x)  # (4.22): towards x̄_k, from x_k
            for _ in range(BIAS_DRAWS):
                c = bias + P[SIGB] * normal(ps, i)
                if _valid(kind, dpar, verts, nx, ny, step_max, c, margin, obs, length, clearance):
                    found = True
                    break
            if not found:  # the valid headings lie far in the normal's tail: draw on a grid
                found, c = _truncated_on_grid(
                    kind, dpar, verts, nx, ny, step_max, margin, bias, P[SIGB], uniform(ps, i),
                    obs, length, clearance,
                )  # fmt: skip
        else:  # Alg. 3.1: uniform on the valid headings (3.14)
            for n in range(MAX_DRAWS):
                c = -math.pi + TWO_PI * uniform(ps, i)
                if _valid(kind, dpar, verts, nx, ny, step_max, c, margin, obs, length, clearance):
                    found = True
                    break
                if n == GRID_CHECK and not _any_valid(
                    kind, dpar, verts, nx, ny, step_max, margin, obs, length, clearance
                ):
                    break
        if not found:
            return NO_VALID_PROPOSAL
        new_th = (c + math.pi) % TWO_PI - math.pi
        nct, nst = cos_sin(new_th)
    nbx, nby, nbc = bx, by, bc
    if P[NH] > 0.0:  # memory h: own (x_k, ȳ_k), or the group's best (Alg. 4.4)
        if P[SHARE] > 0.0:
            cx, cy, cc = gx, gy, gc
        else:
            cx, cy, cc = x, y, meas
        beta = (P[HD1] - P[HEPS]) * _sigmoid(P[HD2] * (cc - bc)) + P[HEPS]
        if uniform(ps, i) < beta:
            nbx, nby, nbc = cx, cy, cc
    s[S_X], s[S_Y], s[S_TH], s[S_COS], s[S_SIN], s[S_V] = nx, ny, new_th, nct, nst, new_v
    s[S_BX], s[S_BY], s[S_BC] = nbx, nby, nbc
    s[S_HOLD] = 0.0
    return OK


@nb.njit(cache=True, parallel=True, fastmath=_FAST, error_model="numpy")
def run_block(
    P, dom, fld, sigma, chains, es, ps, bounds, grid, counts, vehicles, nsteps, status, trace
):
    """Advance every run `nsteps` steps; count visits into `counts` (R, bx·by) of the
    grid (bx, by) over `bounds`.

    Vehicles are run-major, `vehicles` per run; es, ps (N, 4) their environment and
    planner streams. `trace` (nsteps, V, 2) receives run 0's positions when it has rows.
    """
    fkind, src, w, rates = fld  # field kind, per-run sources, weights, rates
    X, TH, SP, BX, BY, BC = chains  # positions, headings, speeds, best (x, y, value)
    R = counts.shape[0]
    bx, by = grid
    sx = bx / (bounds[1] - bounds[0])
    sy = by / (bounds[3] - bounds[2])
    for r in nb.prange(R):
        V = vehicles
        meas = np.empty(V)
        s = np.empty(N_STATE)
        src_r = src[r]
        ct = np.empty(V)
        st = np.empty(V)
        for j in range(V):
            ct[j], st[j] = cos_sin(TH[r * V + j])
        for k in range(nsteps):
            gbest = -1.0
            gi = r * V
            for j in range(V):
                i = r * V + j
                c = field_value(fkind, src_r, w, rates, X[i, 0], X[i, 1]) + sigma * normal(es, i)
                c = min(max(c, 0.0), 1.0)
                meas[j] = c
                if c > gbest:
                    gbest, gi = c, i
            gx, gy = X[gi, 0], X[gi, 1]
            for j in range(V):
                i = r * V + j
                s[S_X], s[S_Y], s[S_TH], s[S_COS], s[S_SIN] = X[i, 0], X[i, 1], TH[i], ct[j], st[j]
                s[S_V], s[S_BX], s[S_BY], s[S_BC] = SP[i], BX[i], BY[i], BC[i]
                s[S_HOLD] = 0.0
                code = vehicle_step(P, dom, s, meas[j], ps, i, gx, gy, gbest, NO_OBSTACLES)
                if code != OK:
                    status[i] = code
                TH[i], SP[i], BX[i], BY[i], BC[i] = s[S_TH], s[S_V], s[S_BX], s[S_BY], s[S_BC]
                ct[j], st[j] = s[S_COS], s[S_SIN]
                wx, wy = in_disc(es, i, P[RD])  # w uniform on the disc of radius r_D (3.12)
                X[i, 0] = s[S_X] + wx
                X[i, 1] = s[S_Y] + wy
                ix = min(max(int((X[i, 0] - bounds[0]) * sx), 0), bx - 1)
                iy = min(max(int((X[i, 1] - bounds[2]) * sy), 0), by - 1)
                counts[r, ix * by + iy] += 1
                if r == 0 and trace.shape[0] > 0:
                    trace[k, j, 0], trace[k, j, 1] = X[i, 0], X[i, 1]
