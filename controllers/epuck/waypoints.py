"""Evaders of AuRoPaS (thesis §5.4.1): straight lines between way-points, the next one
drawn at random by the way-points' likelihoods.

Each period the reference is `step` further along the straight line to the current
way-point (or the way-point itself), heading along the line, so the Dubins follower
drives the line; on arrival (within `reach`) the next way-point is drawn, never the same
one twice in a row. A step whose path would pass within `clearance` of another robot's
track turns aside (±30°, ±60°, ±90°) or, with none clear, the robot waits turning away
from the nearest, as the random walk does: robots pushing each other blind the tracker.
The "smart" evader of the thesis' open question (§5.4.3) gets `avoid`: the discs (x, y,
r) it sees watched now (where the cameras look, and where an RLP camera is heading); it
picks way-points outside them and steers its steps around them like around a robot. It
must still do its job: after `patience` periods of waiting on the cameras it goes on to
its way-point anyway, heeding only the other robots, until it arrives. A period counts as
waiting when the cameras alone keep it off the straight step to its way-point, whether
it stands or walks round.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.epuck.dubins import DubinsPath, shortest_path
from controllers.epuck.random_walk import positions_over_period

ASIDE = np.radians([0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0])


class WaypointPlanner:
    """One evader's high level (the ReferencePlanner role)."""

    def __init__(
        self,
        points: np.ndarray,
        likelihoods: np.ndarray,
        rng: np.random.Generator,
        radius: float,
        step: float,
        clearance: float,
        bounds: tuple[float, float, float, float],
        reach: float = 0.03,
        avoid=None,
        patience: int | None = None,
    ):
        p = np.asarray(likelihoods, dtype=float)
        if len(points) < 2 or np.any(p < 0) or np.count_nonzero(p) < 2:
            raise ValueError("evaders need two or more way-points with positive likelihood")
        self.points = np.asarray(points, dtype=float)
        self.p = p / p.sum()
        self.rng, self.radius, self.step, self.reach = rng, radius, step, reach
        self.clearance, self.bounds, self.avoid = clearance, bounds, avoid
        self.target = self._draw(-1)
        self.arrivals = 0
        self.stops = 0
        self.patience = patience  # periods of waiting on the cameras; None: for ever
        self.waited = 0  # periods waited on the cameras in a row
        self.bold = False  # going on to the way-point whatever watches it
        self.gave_up_waiting = 0

    def _watched(self) -> np.ndarray:
        return np.zeros((0, 3)) if self.avoid is None else np.asarray(self.avoid()).reshape(-1, 3)

    def _draw(self, current: int) -> int:
        p = self.p.copy()
        if current >= 0:
            p[current] = 0.0
        discs = self._watched()
        if len(discs):
            d = np.hypot(*(self.points[:, None] - discs[None, :, :2]).transpose(2, 0, 1))
            unwatched = np.where(np.any(d < discs[None, :, 2], axis=1), 0.0, p)
            if unwatched.sum() > 0:
                p = unwatched
        return int(self.rng.choice(len(p), p=p / p.sum()))

    def next_reference(self, pose: np.ndarray, others: np.ndarray) -> tuple[np.ndarray, DubinsPath]:
        d = self.points[self.target] - pose[:2]
        if math.hypot(*d) < self.reach:
            self.target = self._draw(self.target)
            self.arrivals += 1
            self.bold = False
            d = self.points[self.target] - pose[:2]
        dist = math.hypot(*d)
        pose = np.asarray(pose, dtype=float)
        now = np.min(np.hypot(*(others[:, 0] - pose[:2]).T)) if len(others) else np.inf
        clearance = min(self.clearance, now - 1e-9)  # robots already close may part
        xmin, xmax, ymin, ymax = self.bounds
        discs = np.zeros((0, 3)) if self.bold else self._watched()
        for turn in ASIDE:
            heading = math.atan2(d[1], d[0]) + turn
            length = min(self.step, dist) if turn == 0 else self.step
            xy = pose[:2] + length * np.array([math.cos(heading), math.sin(heading)])
            ref = np.array([xy[0], xy[1], heading])
            path = shortest_path(pose, ref, self.radius)
            track = positions_over_period(path)
            inside = np.all((track[:, 0] >= xmin) & (track[:, 0] <= xmax)) and np.all(
                (track[:, 1] >= ymin) & (track[:, 1] <= ymax)
            )
            gap = np.min(np.hypot(*(others - track[None]).T)) if len(others) else np.inf
            seen = len(discs) and np.any(
                np.hypot(*(track[:, None] - discs[None, :, :2]).transpose(2, 0, 1))
                < discs[None, :, 2]
            )
            if turn == 0:
                if inside and gap >= clearance:  # the cameras alone can hold it off it
                    self.waited = self.waited + 1 if seen else 0
                self._lose_patience()
                if self.bold:
                    seen = False
            if inside and gap >= clearance and not seen:
                return ref, path
        self.stops += 1
        if len(others):
            near = others[np.argmin(np.hypot(*(others[:, 0] - pose[:2]).T)), 0]
        else:
            near = pose[:2] - np.array([math.cos(pose[2]), math.sin(pose[2])])
        away = math.atan2(pose[1] - near[1], pose[0] - near[0])
        ref = np.array([pose[0], pose[1], away])
        return ref, shortest_path(pose, pose, self.radius)

    def _lose_patience(self) -> None:
        if self.patience is not None and self.waited >= self.patience and not self.bold:
            self.bold, self.waited = True, 0
            self.gave_up_waiting += 1
