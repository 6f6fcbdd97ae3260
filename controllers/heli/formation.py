"""Leader-follower formation (thesis §6.6.1, (6.41)–(6.43)).

The leader flies its own reference and sends its plan — the MPC's predicted states and
inputs — to its followers. A follower's reference over its horizon is that plan rotated by
Ω(φ) into the follower's heading frame (only the body velocities, and the cyclic inputs
that drive them, rotate: (6.42)) and offset by d(L,F) = (dx, dy, dz, dψ, 0, …) (6.41).
Ω is fixed at the nominal heading offset φ = −dψ, the thesis' choice (the follower's own
heading is not known before its solve). `FollowReference` offers the same `setpoint` /
`window` as a flat trajectory, so a follower is an ordinary FlightController. A leader
whose plan comes over a link may fall silent: when the newest plan is older than the plan
is long, the follower hovers at its place by the plan's last state and says so (`lost`).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.heli.model import NX, HeliParams


def omega(phi: float) -> np.ndarray:
    """(6.42): identity but for the rotation of (ẋ_B, ẏ_B) by the relative heading
    φ = ψ_L − ψ_F. With (6.5)'s heading (counter-clockwise, ẋ_I = cψ ẋ_B − sψ ẏ_B) the
    leader's heading-frame velocity is R(φ) v_L in the follower's frame; the thesis prints
    R(−φ), a sign slip under this convention (a test checks a quarter-turned follower)."""
    m = np.eye(NX)
    c, s = math.cos(phi), math.sin(phi)
    m[4:6, 4:6] = [[c, -s], [s, c]]
    return m


Offsets = list[tuple[float, float, float, float, float]]  # (t, dx, dy, dz, dψ), each held from t


def in_force(offsets: Offsets, t: np.ndarray) -> np.ndarray:
    """The index of the schedule's entry in force at each of the times t (the first
    before its time)."""
    times = np.array([o[0] for o in offsets])
    return np.maximum(np.searchsorted(times, np.asarray(t) + 1e-9, side="right") - 1, 0)


def held_over(offsets: Offsets, t: np.ndarray) -> np.ndarray:
    """The offset (dx, dy, dz, dψ) of a schedule in force at each of the times t: (len(t), 4)."""
    return np.array([o[1:] for o in offsets], dtype=float)[in_force(offsets, t)]


def offset_window(xs: np.ndarray, us: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(6.41): Ω(φ) x*_i + d for a plan's states (N+1, 11), its inputs (N, 4) rotated
    alike (φ = −dψ, held over the horizon); the integrators' reference is zero."""
    W = omega(-d[3])
    ref = xs @ W.T
    ref[:, :4] += d
    ref[:, 8:] = 0.0
    u = np.array(us, dtype=float)
    u[:, :2] = us[:, :2] @ W[4:6, 4:6].T
    return ref, u


class Composed:
    """An offset made of schedules: Σ c_k held_over(offsets_k, t). A follower re-assigned when
    its leader leaves keeps its place (its offset plus the leaver's); when the lead passes
    to a helicopter, the others' offsets are taken relative to it (minus its own), so every
    place stays where it was."""

    def __init__(self, terms: list[tuple[float, Offsets]]):
        self.terms = list(terms)

    def __call__(self, t: float) -> np.ndarray:
        return self.over(np.array([t]))[0]

    def over(self, t: np.ndarray) -> np.ndarray:
        """The offset at each of the times t: (len(t), 4)."""
        d = np.zeros((len(t), 4))
        for c, offsets in self.terms:
            d += c * held_over(offsets, t)
        return d

    def __add__(self, other: Composed) -> Composed:
        return Composed(self.terms + other.terms)

    def __neg__(self) -> Composed:
        return Composed([(-c, o) for c, o in self.terms])

    def __sub__(self, other: Composed) -> Composed:
        return self + (-other)


class LeadReference:
    """The mission's trajectory offset by d(t): what a helicopter handed the lead flies —
    the place it held beside the old leader, so the formation keeps its shape."""

    def __init__(self, trajectory, offset: Composed):
        self.trajectory, self.offset = trajectory, offset
        self.w = trajectory.w

    def setpoint(self, t: float) -> np.ndarray:
        return self.trajectory.setpoint(t) + self.offset(t)

    def window(self, p: HeliParams, t: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        xs, us = self.trajectory.window(p, t, horizon)
        return offset_window(xs, us, self.offset(t))


class FollowReference:
    """The follower's reference from its leader's controller: its state estimate and plan
    (the shipped FlightController's `last_x`, `mpc.plan_x`, `mpc.plan_u`). A leader flown
    by a controller without them (a user's) is followed from its last measured pose
    `leader_pose()`, as if hovering there: the followers keep their places, (6.41) without
    the leader's prediction."""

    def __init__(
        self,
        leader,
        offsets: Offsets,
        params: HeliParams,
        leader_pose=None,
    ):
        if not offsets or offsets[0][0] != 0.0:
            raise ValueError("a follower's offsets start at t = 0")
        self.leader, self.offsets, self.p = leader, offsets, params
        self.offset = Composed([(1.0, offsets)])  # replaced when its leader changes
        self.leader_pose = leader_pose
        self.u_hover = np.array([0.0, 0.0, params.hover_uz, 0.0])
        self.has_plan = hasattr(leader, "last_x") and hasattr(leader, "mpc")
        self.lost = False  # the leader's plan ran out before a new one came: hovering
        if not self.has_plan and leader_pose is None:
            raise ValueError("a leader without a plan needs leader_pose")

    def follow(self, leader, leader_pose=None, offset: Composed | None = None) -> None:
        """From now on, keep the offset (this one's, or `offset`) from another leader (a
        run-time reassignment)."""
        self.leader, self.leader_pose = leader, leader_pose or self.leader_pose
        if offset is not None:
            self.offset = offset
        self.has_plan = hasattr(leader, "last_x") and hasattr(leader, "mpc")
        self.lost = False

    def _state(self) -> np.ndarray:
        if self.has_plan:
            return self.leader.last_x.copy()
        x = np.zeros(NX)
        x[:4] = self.leader_pose()
        return x

    def _leader(self, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """The leader's state and plan: states x_0…x_N (N+1, 11), inputs (N, 4); before
        its first solve, hovering where it is. A plan `plan_steps` periods old (the
        leader's `plan_steps`, when it came over a link) is read that far on: its state
        now is the plan's step k, its future the rows after."""
        x0 = self._state()
        plan_x, plan_u = (
            (self.leader.mpc.plan_x, self.leader.mpc.plan_u) if self.has_plan else (None, None)
        )
        if plan_x is None or plan_u is None:
            xs = np.tile(x0, (horizon + 1, 1))
            xs[:, 4:8] = 0.0
            return xs, np.tile(self.u_hover, (horizon, 1))
        k = int(getattr(self.leader, "plan_steps", 0))
        self.lost = k >= len(plan_x)
        if self.lost:  # no news for a whole plan: hover where the leader was last planned
            xs = np.tile(plan_x[-1], (horizon + 1, 1))
            xs[:, 4:8] = 0.0
            return xs, np.tile(self.u_hover, (horizon, 1))
        if k > 0:  # x_k of the plan (rows are x_1…x_N): the leader's state now
            x0 = plan_x[k - 1].copy()
        rows = np.minimum(k + np.arange(horizon), len(plan_x) - 1)
        xs = np.vstack([x0, plan_x[rows]])
        us = plan_u[np.minimum(k + np.arange(horizon), len(plan_u) - 1)]
        return xs, us

    def setpoint(self, t: float) -> np.ndarray:
        return self._state()[:4] + self.offset(t)

    def window(self, p: HeliParams, t: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """(6.41): Ω(φ) x*_L,i + d for the states, the rotated leader inputs for u."""
        return offset_window(*self._leader(horizon), self.offset(t))
