"""Association and EKF: identities survive close passes and missed frames."""

import numpy as np
import pytest

from conftest import configs
from controllers.common.angles import wrap_angle
from controllers.epuck.association import MultiRobotTracker, associate
from controllers.epuck.ekf import EKFConfig, UnicycleEKF
from controllers.epuck.wheels import DiffDriveGeometry
from controllers.perception.blobs import BlobDetector
from controllers.perception.pinhole import PinholeCamera
from rcsim.devices.camera import RenderedCamera
from rcsim.devices.stepper import StepperWheels
from rcsim.world import GLOBAL_EYE, EpuckWorld, epuck_geometry, platform_geometry


def test_gnn_takes_the_best_joint_assignment_not_the_greedy_one():
    tracks = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    S = np.repeat(np.eye(3)[None], 2, axis=0)
    meas = np.array([[1.5, 0.0, 0.0], [0.6, 0.0, 0.0]])
    # Greedy nearest neighbour would give track 1 the 0.6 measurement (d = 0.4).
    assert sorted(associate(tracks, S, meas, gate=9.0)) == [(0, 1), (1, 0)]
    # Outside the gate nothing is assigned.
    assert associate(tracks, S, meas + [10.0, 0.0, 0.0], gate=9.0) == []


def test_ekf_prediction_is_the_linearised_covariance_propagation():
    rng = np.random.default_rng(3)
    cfg = configs()["ekf"]
    ekf = UnicycleEKF(rng.normal(size=(4, 3)), cfg)
    A = rng.normal(size=(4, 3, 3))
    ekf.P = A @ A.transpose(0, 2, 1) + np.eye(3)
    x0, P0 = ekf.x.copy(), ekf.P.copy()
    u1, u2, dt = rng.uniform(0, 0.1, 4), rng.uniform(-1, 1, 4), 0.02
    ekf.predict(u1, u2, dt)
    for i in range(4):
        th = x0[i, 2]
        F = np.array([[1, 0, -u1[i] * np.sin(th) * dt], [0, 1, u1[i] * np.cos(th) * dt], [0, 0, 1]])
        Q = np.diag([cfg.process_pos**2, cfg.process_pos**2, cfg.process_heading**2]) * dt
        assert np.allclose(ekf.P[i], F @ P0[i] @ F.T + Q)
        assert ekf.x[i, 0] == pytest.approx(x0[i, 0] + u1[i] * np.cos(th) * dt)
        assert ekf.x[i, 2] == pytest.approx(wrap_angle(th + u2[i] * dt))


def test_ekf_filters_measurement_noise_of_a_driven_unicycle():
    rng = np.random.default_rng(0)
    cfg = EKFConfig(
        0.004, 0.03, meas_pos=0.01, meas_heading=0.1, initial_pos=0.01, initial_heading=0.1
    )
    true = np.array([0.0, 0.0, 0.3])
    ekf = UnicycleEKF(true[None], cfg)
    raw, filtered = [], []
    for k in range(500):
        u1, u2 = 0.06, 0.4 * np.sin(0.01 * k)
        true = true + [u1 * np.cos(true[2]) * 0.1, u1 * np.sin(true[2]) * 0.1, u2 * 0.1]
        ekf.predict(np.array([u1]), np.array([u2]), 0.1)
        z = true + rng.normal(0, [0.01, 0.01, 0.1])
        ekf.update(0, z)
        if k > 50:
            raw.append(np.hypot(*(z[:2] - true[:2])))
            filtered.append(np.hypot(*(ekf.x[0, :2] - true[:2])))
    assert np.mean(filtered) < 0.6 * np.mean(raw)


def test_two_robots_passing_close_keep_their_identities_through_missed_frames():
    """Opposite headings on lines 8 cm apart (1 cm between bodies), frames dropped at the pass."""
    starts = np.array([[-0.25, 0.04, 0.0], [0.25, -0.04, np.pi]])
    world = EpuckWorld(starts, (960, 540))
    g = epuck_geometry()
    geom = DiffDriveGeometry(g.wheel_radius, g.axle_length)
    wheels = StepperWheels(2, configs()["stepper"])
    plat = platform_geometry()
    cam = PinholeCamera.from_fov(960, 540, plat.camera_fovy_deg, plat.camera_position)
    detector = BlobDetector(cam, g.marker_height, configs()["detector"])
    camera = RenderedCamera(world.model, GLOBAL_EYE, 960, 540)
    tracker = MultiRobotTracker(starts, configs()["tracker"], configs()["ekf"])
    wheels.command([[500, 500], [500, 500]])
    dt, frame_every = 0.02, 5  # control at 50 Hz, camera at 10 Hz
    n = round(dt / world.model.opt.timestep)
    closest, swapped_frames, dropped = np.inf, 0, 0
    for k in range(int(8.0 / dt)):
        u1, u2 = geom.to_unicycle(wheels.commanded[:, 0], wheels.commanded[:, 1])
        world.set_wheel_speeds(wheels.update(dt))
        world.step(n)
        tracker.predict(u1, u2, dt)
        truth = world.poses()
        gap = np.hypot(*(truth[0, :2] - truth[1, :2]))
        closest = min(closest, gap)
        if k % frame_every:
            continue
        if gap < 0.12:  # the camera misses every frame while the robots are side by side
            tracker.update([])
            dropped += 1
            continue
        detections = detector.detect(camera.capture(world.data))
        assert len(detections) == 2
        tracker.update(detections[::-1] if k % 2 else detections)  # order carries no identity
        est = tracker.poses
        own = np.hypot(*(est[:, :2] - truth[:, :2]).T)
        other = np.hypot(*(est[:, :2] - truth[::-1, :2]).T)
        swapped_frames += int(np.any(other < own))
    camera.close()
    assert closest < 0.085 and dropped >= 3  # they did pass close, unseen
    assert truth[0, 0] > 0.2 and truth[1, 0] < -0.2  # and went past each other
    assert swapped_frames == 0
    assert np.all(np.hypot(*(tracker.poses[:, :2] - truth[:, :2]).T) < 0.01)
