"""Blob detection on real renders of the global eye, and the camera model behind it."""

import numpy as np
import pytest

from conftest import configs
from controllers.common.angles import wrap_angle
from controllers.perception.blobs import BlobDetector
from controllers.perception.pinhole import PinholeCamera
from rcsim.beds.robot.bed import random_starts
from rcsim.config import load_scenario
from rcsim.devices.camera import RenderedCamera
from rcsim.world import GLOBAL_EYE, EpuckWorld, epuck_geometry, platform_geometry


def detector_for(width: int, height: int) -> BlobDetector:
    cal = load_scenario("epuck_random_walk", {"realism": "ideal"}).camera.calibration
    cam = PinholeCamera.from_fov(width, height, cal.fovy_deg, cal.position, cal.rpy_deg)
    return BlobDetector(cam, epuck_geometry().marker_height, configs()["detector"])


def test_default_calibration_matches_the_model():
    """The scenario's calibration is the lab's knowledge of the camera: keep it in step,
    exactly on the ideal bed, within a calibration's error with the lab's imperfections."""
    plat = platform_geometry()
    ideal = load_scenario("epuck_random_walk", {"realism": "ideal"}).camera.calibration
    assert ideal.position == pytest.approx(plat.camera_position)
    assert ideal.fovy_deg == pytest.approx(plat.camera_fovy_deg)
    lab = load_scenario("epuck_random_walk", {"realism": "lab"}).camera
    assert lab.calibration.fovy_deg == pytest.approx(plat.camera_fovy_deg, rel=0.01)
    assert max(abs(v) for v in lab.mount.offset_m) < 0.02  # the true mount, near nominal
    assert lab.calibration.distortion != lab.distortion  # an estimate, not the truth


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_detector_finds_every_robot_within_1cm_and_5deg(seed):
    rng = np.random.default_rng(seed)
    r = epuck_geometry().body_radius
    xmin, xmax, ymin, ymax = platform_geometry().search_bounds
    starts = random_starts(rng, 7, (xmin + r, xmax - r, ymin + r, ymax - r), 0.1)
    world = EpuckWorld(starts, (960, 540))
    world.step(25)  # settle on the wheels
    camera = RenderedCamera(world.model, GLOBAL_EYE, 960, 540)
    detections = detector_for(960, 540).detect(camera.capture(world.data))
    camera.close()
    truth = world.poses()
    assert len(detections) == len(truth)
    z = np.array([[d.x, d.y, d.theta] for d in detections])
    for pose in truth:
        j = np.argmin(np.hypot(*(z[:, :2] - pose[:2]).T))
        assert np.hypot(*(z[j, :2] - pose[:2])) < 0.01
        assert abs(wrap_angle(z[j, 2] - pose[2])) < np.deg2rad(5.0)


def test_detector_ignores_an_empty_platform_and_rejects_bad_images():
    world = EpuckWorld([[1.45, 1.2, 0.0]], (320, 180))  # a robot out of the camera's view
    camera = RenderedCamera(world.model, GLOBAL_EYE, 320, 180)
    image = camera.capture(world.data)
    camera.close()
    det = detector_for(320, 180)
    assert det.detect(image) == []
    with pytest.raises(ValueError, match="RGB"):
        det.detect(image[:, :, 0])


def test_pinhole_projection_round_trip():
    cam = PinholeCamera.from_fov(960, 540, 43.3, (0.1, -0.2, 2.5), (2.0, -1.0, 30.0))
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-0.8, 0.8, (50, 2)), np.full(50, 0.05)]
    uv = cam.project(pts)
    assert np.allclose(cam.pixel_to_plane(uv, 0.05), pts[:, :2], atol=1e-12)
    # The optical axis meets the ground under the camera for a camera looking straight down.
    down = PinholeCamera.from_fov(960, 540, 43.3, (0.0, 0.0, 2.5))
    assert np.allclose(down.project(np.array([[0.0, 0.0, 0.0]])), [[479.5, 269.5]])
    # fovy: the top image edge is tan(fovy/2) * depth away from the axis.
    top = down.pixel_to_plane(np.array([[479.5, -0.5]]), 0.0)
    assert top[0, 1] == pytest.approx(2.5 * np.tan(np.deg2rad(43.3 / 2)))
