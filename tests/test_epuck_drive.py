"""The e-puck in MuJoCo drives and turns as its stepper commands say (4.44)."""

import numpy as np
import pytest

from conftest import configs
from controllers.epuck.wheels import DiffDriveGeometry
from rcsim.devices.stepper import StepperConfig, StepperWheels
from rcsim.world import EpuckWorld, epuck_geometry


def drive(left: int, right: int, seconds: float, start=(0.0, 0.0, 0.0)):
    world = EpuckWorld([start])
    wheels = StepperWheels(1, configs()["stepper"])
    wheels.command([[left, right]])
    dt = 0.02
    steps_done = np.zeros(2)
    yaw = [start[2]]
    n = round(dt / world.model.opt.timestep)
    for _ in range(round(seconds / dt)):
        world.set_wheel_speeds(wheels.update(dt))
        steps_done += wheels.executed[0] * dt
        world.step(n)
        yaw.append(world.poses()[0, 2])
    world.check_warnings()
    pose = world.poses()[0]
    pose[2] = np.unwrap(yaw)[-1]  # total angle turned, not wrapped
    return pose, steps_done


def geometry():
    g = epuck_geometry()
    return DiffDriveGeometry(g.wheel_radius, g.axle_length)


def test_500_steps_per_second_covers_the_expected_distance():
    pose, steps = drive(500, 500, 10.0)
    g = geometry()
    expected = steps.mean() * g.metres_per_step  # 500 steps/s ≈ 6.44 cm/s, ramp included
    assert expected == pytest.approx(10.0 * 500 * g.metres_per_step, rel=0.01)
    assert np.hypot(pose[0], pose[1]) == pytest.approx(expected, rel=0.01)
    assert abs(pose[1]) < 1e-3 and abs(pose[2]) < np.deg2rad(0.5)  # straight ahead


def test_turning_in_place_turns_the_expected_angle():
    pose, steps = drive(-300, 300, 4.0)
    g = geometry()
    expected = (steps[1] - steps[0]) * g.metres_per_step / g.axle_length  # (4.44)
    assert expected > 1.5 * np.pi  # well past a wrap of the heading
    assert pose[2] == pytest.approx(expected, rel=0.015)
    assert np.hypot(pose[0], pose[1]) < 2e-3  # on the spot


def test_stepper_quantises_clips_and_ramps():
    wheels = StepperWheels(2, StepperConfig(1000, max_steps_per_s=1000, max_accel=10000))
    wheels.command([[1500, -2000], [333, 0]])
    assert wheels.commanded.tolist() == [[1000, -1000], [333, 0]]
    wheels.update(0.02)  # at most 200 steps/s change in 20 ms
    assert wheels.executed.tolist() == [[200, -200], [200, 0]]
    for _ in range(10):
        rad = wheels.update(0.02)
    assert wheels.executed.tolist() == [[1000, -1000], [333, 0]]
    assert rad[0, 0] == pytest.approx(2 * np.pi)  # 1000 steps/s is one revolution a second
