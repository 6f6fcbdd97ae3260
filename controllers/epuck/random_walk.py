"""Random-walk high level: the stand-in planner of the thesis' tracking check (Fig. 4.12).

Every T_nav each robot gets a reference one step away in a uniformly random heading.
Candidates are redrawn until the Dubins path to the reference stays in the search space,
keeps clear of where the other robots will be over the period, and can be driven within
the period at the speed limits (the collision avoidance of §4.5.2, applied to a walk).
When no step is clear the robot stays and turns on the spot, away from its nearest
neighbour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.epuck.dubins import DubinsPath, shortest_path
from controllers.epuck.navigation import DubinsFollower, min_travel_time

# Positions compared along two robots' paths over one period.
SAMPLES_PER_PERIOD = 16


@dataclass(frozen=True)
class RandomWalkConfig:
    step: float  # m, v̄T of §4.5.3
    clearance: float  # m, least centre distance to any other robot during a period
    time_margin: float  # the path must be drivable in this fraction of T_nav
    tries: int  # headings drawn before the best of them is taken


def positions_over_period(path: DubinsPath) -> np.ndarray:
    """Where a robot on `path` is at SAMPLES_PER_PERIOD even times of the period, (K, 2).

    The follower drives a path at about one speed so that it ends with the period, so
    time and arc length run in proportion.
    """
    s = np.linspace(0.0, path.length, SAMPLES_PER_PERIOD)
    return np.array([path.pose_at(v)[:2] for v in s])


def swept_gap(track: np.ndarray, others: np.ndarray) -> float:
    """Least distance between the points of a track (K, 2) and any of `others` (m, 2)."""
    if not len(others):
        return np.inf
    d = track[:, None, :] - others[None, :, :]
    return float(np.sqrt(np.min(np.einsum("ijk,ijk->ij", d, d))))


def standing(position: np.ndarray) -> np.ndarray:
    """The (K, 2) track of a robot that stays where it is."""
    return np.repeat(np.asarray(position, float)[None, :2], SAMPLES_PER_PERIOD, axis=0)


def plan_in_turn(planners: list, poses: np.ndarray, removed=()) -> np.ndarray:
    """Each robot's next reference pose (n, 3) from its ReferencePlanner, robot by robot.

    Robots not yet replanned this period stand where they are; those replanned drive
    their new paths: each new path must keep clear of both. A robot in `removed` (taken
    off the table) is no one's obstacle and stays where it is.
    """
    refs = np.array(poses, dtype=float)
    tracks = {i: standing(p) for i, p in enumerate(poses) if i not in removed}
    for i, planner in enumerate(planners):
        if i in removed:
            continue
        others = [tr for j, tr in tracks.items() if j != i]
        others = np.array(others) if others else np.zeros((0, SAMPLES_PER_PERIOD, 2))
        refs[i], path = planner.next_reference(poses[i], others)
        tracks[i] = positions_over_period(path)
    return refs


class RandomWalkPlanner:
    """Draws the next reference pose of each robot (the ReferencePlanner role); `follower`
    is anything with the onboard follower's `radius`, `v_straight` and `v_arc`."""

    def __init__(
        self,
        rng: np.random.Generator,
        bounds: tuple[float, float, float, float],
        follower: DubinsFollower,
        period: float,
        config: RandomWalkConfig,
    ):
        self.rng = rng
        self.xmin, self.xmax, self.ymin, self.ymax = bounds
        self.follower = follower
        self.period = period
        self.config = config
        self.stops = 0  # periods a robot was held still for want of a clear step
        self.to_centre = 0  # steps towards the centre of a robot outside X

    def _inside(self, pts: np.ndarray) -> bool:
        x, y = pts[:, 0], pts[:, 1]
        return bool(
            np.all((x >= self.xmin) & (x <= self.xmax) & (y >= self.ymin) & (y <= self.ymax))
        )

    def next_reference(
        self, current: np.ndarray, others: np.ndarray
    ) -> tuple[np.ndarray, DubinsPath]:
        """Reference pose (x, y, θ) and its path for a robot at `current`.

        `others` (k, K, 2) are the other robots' positions over the coming period
        (their new paths, or where they stand until they are replanned).
        """
        cfg, f = self.config, self.follower
        best, best_score, best_gap = None, -np.inf, 0.0
        # Swept sets, not equal times: a follower runs ahead of or behind the nominal
        # motion (fast straights, slow arcs, a late start), so positions at the same
        # fraction of the period tell little; compared at equal times, robots touched.
        others = others.reshape(-1, 2)
        # Robots already closer than the clearance may not come closer, but may part:
        # otherwise a cluster of them would hold each other still for ever.
        now = swept_gap(current[None, :2], others)
        clearance = min(cfg.clearance, now - 1e-9)
        for _ in range(cfg.tries):
            th = self.rng.uniform(-np.pi, np.pi)
            ref = np.array(
                [current[0] + cfg.step * np.cos(th), current[1] + cfg.step * np.sin(th), th]
            )
            path = shortest_path(current, ref, f.radius)
            track = positions_over_period(path)
            if not self._inside(track):
                continue
            gap = swept_gap(track, others)
            late = min_travel_time(path, f.v_straight, f.v_arc) - cfg.time_margin * self.period
            if gap >= clearance and late <= 0.0:
                return ref, path
            score = min(gap, clearance) - max(0.0, late)
            if score > best_score:
                best, best_score, best_gap = (ref, path), score, gap
        if best is not None and best_gap >= clearance:
            return best  # clear of everyone, only slower than the period allows
        if best is None:
            # No step keeps its path inside X (the robot is outside it): head for the
            # centre, if that keeps clear too.
            centre = np.array([(self.xmin + self.xmax) / 2, (self.ymin + self.ymax) / 2])
            d = centre - current[:2]
            th = float(np.arctan2(d[1], d[0]))
            ref = np.array([*(current[:2] + cfg.step * np.array([np.cos(th), np.sin(th)])), th])
            path = shortest_path(current, ref, f.radius)
            if swept_gap(positions_over_period(path), others) >= clearance:
                self.to_centre += 1
                return ref, path
        # Every step would come too close to another robot: stay this period and turn on
        # the spot away from the nearest one, so the next step can part from it.
        self.stops += 1
        if len(others):
            near = others[np.argmin(np.hypot(*(others - current[:2]).T))]
            away = np.arctan2(current[1] - near[1], current[0] - near[0])
        else:
            away = current[2]
        th = away + self.rng.uniform(-np.pi / 4, np.pi / 4)
        ref = np.array([current[0], current[1], th])
        return ref, shortest_path(current, current, f.radius)


@dataclass(frozen=True)
class DriveLimits:
    """What the planner knows of the onboard followers (navigation.DubinsFollower's)."""

    radius: float  # m, Dubins radius
    v_straight: float  # m/s
    v_arc: float  # m/s


class RandomWalk:
    """The random walk as the bed's planner role (GroupPlanner, rcsim/user_code.py): one
    walk for every robot, planned in turn. Its draws come from its own stream of the
    scenario's seed, apart from the bed's (start poses, the operator's guesses)."""

    Config = RandomWalkConfig

    def __init__(self, config: RandomWalkConfig, context):
        drive = DriveLimits(context.turn_radius, context.v_max, context.v_arc)
        rng = np.random.default_rng([context.seed, 2])
        self.walk = RandomWalkPlanner(rng, context.search_bounds, drive, context.period, config)
        self.removed: set[int] = set()

    def plan(self, poses: np.ndarray, measurements=None, share: bool = False) -> np.ndarray:
        return plan_in_turn([self.walk] * len(poses), poses, self.removed)

    def remove(self, i: int) -> None:
        """Robot i was taken off the table: plan the others without it."""
        self.removed.add(i)

    def report(self) -> dict:
        return {"planner_stops": self.walk.stops, "planner_to_centre": self.walk.to_centre}
