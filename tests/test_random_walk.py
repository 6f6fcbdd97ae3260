"""The random-walk high level: references in X, clear of other robots, never deadlocked."""

import numpy as np

from conftest import configs
from controllers.epuck.navigation import DubinsFollower, min_travel_time
from controllers.epuck.random_walk import (
    RandomWalkConfig,
    RandomWalkPlanner,
    positions_over_period,
    standing,
)
from controllers.epuck.wheels import DiffDriveGeometry
from rcsim.world import epuck_geometry, platform_geometry


def planner(seed: int = 0) -> RandomWalkPlanner:
    g = epuck_geometry()
    follower = DubinsFollower(
        DiffDriveGeometry(g.wheel_radius, g.axle_length), configs()["navigation"]
    )
    return RandomWalkPlanner(
        np.random.default_rng(seed),
        platform_geometry().search_bounds,
        follower,
        3.125,
        RandomWalkConfig(0.2, 0.12, 0.9, 64),
    )


def test_steps_stay_in_x_are_drivable_and_keep_clear():
    p = planner()
    xmin, xmax, ymin, ymax = p.xmin, p.xmax, p.ymin, p.ymax
    rng = np.random.default_rng(1)
    for _ in range(200):
        # Away from the edges, where a step can always stay inside X.
        cur = np.array(
            [
                rng.uniform(xmin + 0.15, xmax - 0.15),
                rng.uniform(ymin + 0.15, ymax - 0.15),
                rng.uniform(-3, 3),
            ]
        )
        other = cur[:2] + rng.uniform(0.15, 0.4) * np.array([1.0, 0.0])
        ref, path = p.next_reference(cur, np.array([standing(other)]))
        track = positions_over_period(path)
        step = np.hypot(*(ref[:2] - cur[:2]))
        if path.length == 0.0:
            assert step == 0.0  # held still, turning on the spot
            continue
        assert step == np.float64(0.2) or np.isclose(step, 0.2)
        assert p._inside(track)
        assert np.min(np.hypot(*(track - other).T)) >= 0.12 - 1e-9
        assert min_travel_time(path, p.follower.v_straight, p.follower.v_arc) <= 0.9 * 3.125


def test_robots_closer_than_the_clearance_move_apart_instead_of_freezing():
    p = planner(2)
    # Three robots 8 cm apart, each facing away from the group.
    cluster = np.array([[0.0, 0.0, -2.6], [0.08, 0.0, -0.5], [0.04, 0.075, 1.57]])
    tracks = [standing(c) for c in cluster]
    for i, cur in enumerate(cluster):
        others = np.array(tracks[:i] + tracks[i + 1 :])
        _, path = p.next_reference(cur, others)
        assert path.length > 0.0  # it moves
        track = positions_over_period(path)
        now = np.min(np.hypot(*(others[:, 0] - cur[:2]).T))
        assert np.min(np.hypot(*(others - track[None]).T)) >= now - 1e-9  # never closer
        tracks[i] = track
    assert p.stops == 0


def test_a_robot_facing_another_turns_on_the_spot():
    p = planner(3)
    cur = np.array([0.0, 0.0, 0.0])
    other = np.array([[0.08, 0.0]])  # right in front of it, 1 cm between the bodies
    ref, path = p.next_reference(cur, np.array([standing(other[0])]))
    assert path.length == 0.0 and np.allclose(ref[:2], cur[:2]) and p.stops == 1
    assert np.cos(ref[2]) <= -np.cos(np.pi / 4) + 1e-9  # within 45° of straight away (−x)
    f = p.follower
    f.set_reference(cur, ref, 3.125)
    left, right = f.step((0, 0), 0.02)
    assert left == -right != 0  # turning in place
