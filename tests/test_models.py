"""Every model scene compiles, and steps a while under random controls without warnings."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from rcsim.paths import models_dir

SCENES = sorted(models_dir().glob("*/scene.xml"))


def test_every_model_folder_has_a_scene_and_a_readme():
    folders = [p for p in models_dir().iterdir() if p.is_dir()]
    assert folders, "no models found"
    for folder in folders:
        assert (folder / "scene.xml").is_file(), folder
        assert (folder / "README.md").is_file(), folder


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: Path(p).parent.name)
def test_scene_steps_under_random_controls(scene):
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T if model.nu else (np.zeros(0), np.zeros(0))
    for _ in range(int(2.0 / model.opt.timestep)):
        if model.nu:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    for w in range(mujoco.mjtWarning.mjNWARNING.value):
        name = mujoco.mjtWarning(w).name
        assert data.warning[w].number == 0, f"{scene}: MuJoCo warning {name}"


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: Path(p).parent.name)
def test_every_element_is_named(scene):
    """Code finds elements by name (STYLE.md §2): bodies, joints, actuators, cameras, sites."""
    model = mujoco.MjModel.from_xml_path(str(scene))
    for kind, count in (
        ("body", model.nbody),
        ("joint", model.njnt),
        ("actuator", model.nu),
        ("camera", model.ncam),
        ("site", model.nsite),
    ):
        for i in range(1 if kind == "body" else 0, count):  # body 0 is the world
            assert getattr(model, kind)(i).name, f"{scene}: unnamed {kind} {i}"
