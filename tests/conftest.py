import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco


import pytest

from rcsim.config import as_config, load_scenario


@pytest.fixture(scope="session")
def bed_scenario():
    """The default robot-bed scenario: the one source of the pipeline's values."""
    return load_scenario("epuck_random_walk")


def configs(scenario=None):
    """Controller and device configs of the default scenario, by name."""
    from controllers.epuck.association import TrackerConfig
    from controllers.epuck.ekf import EKFConfig
    from controllers.epuck.navigation import NavigationConfig
    from controllers.perception.blobs import BlobDetectorConfig
    from rcsim.devices.stepper import StepperConfig

    s = scenario or load_scenario("epuck_random_walk")
    return {
        "detector": as_config(s.detector, BlobDetectorConfig),
        "ekf": as_config(s.ekf, EKFConfig),
        "tracker": as_config(s.tracker, TrackerConfig),
        "navigation": as_config(s.navigation, NavigationConfig, exclude=("T_nav",)),
        "stepper": as_config(s.stepper, StepperConfig, exclude=("control_rate",)),
    }
