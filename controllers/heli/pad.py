"""Joining a formation from the floor and leaving it to land (the lab software added and
removed agents during operation, thesis §6.3).

A helicopter that joins late waits on its pad, rotors still; at its join time it climbs
straight up to the height of its place, then moves over to its place, which by then is
wherever its leader has taken it. One that leaves flies from where its place was at
that moment to above its pad and sinks onto it. Each leg is a quintic smooth step (zero
velocity and acceleration at both ends), so the reference has no jump in position or
speed; the MPC tracks it like any other window. Below the geofence's floor only the pad's
column is flown, and only on these legs.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.heli.model import NX, HeliParams

CLIMB = 0.3  # m/s, the legs' peak vertical speed
SPEED = 0.3  # m/s, the legs' peak horizontal speed
PRESS = 0.01  # m: a landing's reference ends this far below the skids' rest, to sit down


def smooth(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The quintic smooth step 10s³ − 15s⁴ + 6s⁵ on [0, 1] and its derivative in s."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2


def leg_time(distance: float, peak: float) -> float:
    """The smooth step's duration for a distance at a peak speed (its peak is 15/8 of
    the mean), at least one second."""
    return max(1.0, 1.875 * distance / peak)


class PadTransit:
    """A helicopter's reference around its time in the formation: `inner` (its place:
    a FencedReference) once it has joined and until it leaves; the take-off and landing
    legs from and to `pad` (x, y, z at rest on its skids, ψ) outside that time.

    `takeoff(t, place)` starts the climb, `land(t, place)` the way down, each from the
    place at that moment; `phase(t)` says where it is: "parked", "joining", "flying",
    "leaving", "landed" (the reference on the floor: the bed cuts the rotors on touch).
    """

    def __init__(self, inner, pad, hover_uz: float, period: float, joined: bool = True):
        self.inner, self.period = inner, period
        self.pad = np.asarray(pad, dtype=float)
        self.u_hover = np.array([0.0, 0.0, hover_uz, 0.0])
        self._legs: list[tuple[float, float, np.ndarray, np.ndarray]] = []  # t0, t1, a, b
        self._joined_at = 0.0 if joined else math.inf  # when it reaches its place
        self._left_at = math.inf

    def __getattr__(self, name: str):
        if name == "inner":  # not yet set (a copy being built): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    def takeoff(self, t: float, place: np.ndarray) -> None:
        """Climb from the pad to the place's height, then over to the place (which moves)."""
        up = self.pad.copy()
        up[2] = place[2]
        t1 = t + leg_time(up[2] - self.pad[2], CLIMB)
        t2 = t1 + leg_time(float(np.linalg.norm(place[:2] - up[:2])), SPEED)
        self._legs = [(t, t1, self.pad, up), (t1, t2, up, None)]  # None: the moving place
        self._joined_at = t2

    def land(self, t: float, place: np.ndarray) -> None:
        """From the place now to above the pad, then down onto it."""
        here = np.asarray(place[:4], dtype=float)
        over = self.pad.copy()
        over[2], over[3] = here[2], here[3]
        down = self.pad.copy()
        down[2] -= PRESS
        down[3] = here[3]
        t1 = t + leg_time(float(np.linalg.norm(over[:2] - here[:2])), SPEED)
        t2 = t1 + leg_time(here[2] - down[2], CLIMB)
        self._legs = [(t, t1, here, over), (t1, t2, over, down)]
        self._left_at = t

    @property
    def joined_at(self) -> float | None:
        """When it reached its place (s); None before its take-off."""
        return self._joined_at if math.isfinite(self._joined_at) else None

    @property
    def landing_ends(self) -> float | None:
        """When its landing leg ends (s); None before it leaves."""
        return self._legs[-1][1] if math.isfinite(self._left_at) else None

    def phase(self, t: float) -> str:
        if t >= self._left_at:
            return "landed" if t >= self._legs[-1][1] else "leaving"
        if t >= self._joined_at:
            return "flying"
        return "joining" if self._legs and t >= self._legs[0][0] else "parked"

    def _row(self, tau: float, place_row, place_u):
        """The reference state (11) and input (4) at time tau on a leg, or None in the
        formation."""
        if self._left_at > tau >= self._joined_at:
            return None
        legs = self._legs
        if not legs or tau < legs[0][0]:  # waiting on the pad
            return self._still(self.pad), self.u_hover
        leg = next((leg for leg in legs if tau < leg[1]), None)
        if leg is None:  # after the last leg: at its end
            end = legs[-1][3]
            return self._still(place_row if end is None else end), self.u_hover
        t0, t1, a, b = leg
        s, ds = smooth(np.array((tau - t0) / (t1 - t0)))
        ds = float(ds) / (t1 - t0)
        s = float(s)
        row = np.zeros(NX)
        if b is None:  # onto the moving place: blend the place's row in
            target, v_target, u_target = place_row[:4], place_row[4:8], place_u
        else:
            target, v_target, u_target = b[:4], np.zeros(4), self.u_hover
        row[:4] = (1 - s) * a[:4] + s * target
        # The blend's own velocity in the heading frame (6.5), plus the target's share.
        d = ds * (target - a[:4])
        c, sn = math.cos(row[3]), math.sin(row[3])
        row[4:8] = s * v_target + np.array([c * d[0] + sn * d[1], -sn * d[0] + c * d[1],
                                            d[2], d[3]])  # fmt: skip
        return row, (1 - s) * self.u_hover + s * u_target

    def _still(self, pose) -> np.ndarray:
        row = np.zeros(NX)
        row[:4] = pose[:4]
        return row

    def leg(self, t: float) -> np.ndarray | None:
        """Its reference pose on a take-off or landing leg (or waiting on the pad) at t;
        None in the formation."""
        if self.phase(t) == "flying":
            return None
        place = self.inner.place(t)  # not counted as a clip (the controller's call is)
        return self._row(t, np.r_[place, np.zeros(NX - 4)], self.u_hover)[0][:4]

    def setpoint(self, t: float) -> np.ndarray:
        place = self.inner.setpoint(t)
        got = self._row(t, np.r_[place, np.zeros(NX - 4)], self.u_hover)
        return place if got is None else got[0][:4]

    def window(self, p: HeliParams, t: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        ref, u = self.inner.window(p, t, horizon)
        if self._left_at > t + horizon * self.period and t >= self._joined_at:
            return ref, u
        ref, u = ref.copy(), np.array(u, dtype=float)
        for i in range(horizon + 1):
            got = self._row(t + i * self.period, ref[i], u[min(i, horizon - 1)])
            if got is not None:
                ref[i] = got[0]
                if i < horizon:
                    u[i] = got[1]
        return ref, u
