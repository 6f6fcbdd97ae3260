"""Onboard navigation: Dubins follower driving the MuJoCo e-puck to its reference."""

import numpy as np
import pytest

from conftest import configs
from controllers.common.angles import wrap_angle
from controllers.epuck.dubins import shortest_path
from controllers.epuck.navigation import (
    DubinsFollower,
    min_travel_time,
    path_speed,
)
from controllers.epuck.wheels import DiffDriveGeometry, turning_radius
from rcsim.devices.stepper import StepperWheels
from rcsim.world import EpuckWorld, epuck_geometry


def geometry() -> DiffDriveGeometry:
    g = epuck_geometry()
    return DiffDriveGeometry(g.wheel_radius, g.axle_length)


def test_turning_radius_keeps_the_outer_wheel_within_its_limit():
    g = geometry()
    r = turning_radius(g, 1.7)
    u1 = 1.7 * r
    assert u1 + 1.7 * g.axle_length / 2 == pytest.approx(g.max_wheel_speed)
    left, right = g.to_steps(u1, 1.7)
    assert max(abs(left), abs(right)) <= 1000
    with pytest.raises(ValueError, match="saturates the wheels"):
        turning_radius(g, 10.0)


def test_to_steps_inverts_4_44_and_keeps_curvature_when_saturated():
    g = geometry()
    left, right = g.to_steps(0.05, 0.5)
    u1, u2 = g.to_unicycle(left, right)
    assert u1 == pytest.approx(0.05, abs=g.metres_per_step) and u2 == pytest.approx(0.5, abs=0.01)
    left, right = g.to_steps(0.5, 2.0)  # far too fast: scaled down to the limit
    assert max(abs(left), abs(right)) == 1000
    u1, u2 = g.to_unicycle(left, right)
    assert u2 / u1 == pytest.approx(2.0 / 0.5, rel=0.01)


def test_path_speed_finishes_the_path_in_the_time_left():
    path = shortest_path(np.zeros(3), np.array([0.15, 0.1, 1.5]), 0.05)
    v_s, v_a = 0.129, 0.085
    for time_left in (3.0, 4.0, 8.0):
        u = path_speed(path, 0.0, time_left, v_s, v_a, 0.0)
        total = sum(
            seg / min(u, v_a if c != "S" else v_s)
            for c, seg in zip(path.word, path.segments, strict=True)
        )
        assert total == pytest.approx(time_left)
    assert path_speed(path, 0.0, 0.5, v_s, v_a, 0.0) in (v_s, v_a)  # infeasible: full speed
    assert min_travel_time(path, v_s, v_a) < 3.0


@pytest.mark.parametrize(
    ("heading", "step"), [(0.3, 0.2), (1.2, 0.2), (-0.6, 0.2), (1.9, 0.2), (2.5, 0.0)]
)  # the last turns on the spot
def test_follower_drives_the_robot_to_its_reference_within_t_nav(heading, step):
    g = geometry()
    follower = DubinsFollower(g, configs()["navigation"])
    start = np.array([0.0, 0.0, 0.3])
    ref = np.array([step * np.cos(heading), step * np.sin(heading), heading])
    path = follower.set_reference(start, ref, 3.125)
    assert min_travel_time(path, follower.v_straight, follower.v_arc) < 3.125
    world = EpuckWorld([start])
    wheels = StepperWheels(1, configs()["stepper"])
    dt = 0.02
    n = round(dt / world.model.opt.timestep)
    for _ in range(round(3.125 / dt)):
        wheels.command([follower.step(tuple(wheels.executed[0].tolist()), dt)])
        world.set_wheel_speeds(wheels.update(dt))
        world.step(n)
    end = world.poses()[0]
    assert np.hypot(*(end[:2] - ref[:2])) < 0.01
    assert abs(wrap_angle(end[2] - ref[2])) < np.deg2rad(4.0)
    assert np.hypot(*(np.array(follower.odometry[:2]) - end[:2])) < 0.01  # odometry agrees
