"""The mCX2 model alone: a rigid body that falls at g and hovers on its weight in thrust."""

import mujoco
import numpy as np
import pytest

from rcsim.paths import model_file


def load():
    model = mujoco.MjModel.from_xml_path(str(model_file("mcx2/scene.xml")))
    data = mujoco.MjData(model)
    return model, data


def start_in_the_air(model, data, z=1.5):
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.qpos[2] = z
    mujoco.mj_forward(model, data)


def test_mass_is_the_thesis_28_g():
    model, _ = load()
    assert model.body_subtreemass[model.body("mcx2").id] == pytest.approx(0.028)


def test_with_zero_thrust_it_falls_at_g():
    model, data = load()
    start_in_the_air(model, data)
    data.ctrl[:] = 0.0
    t = 0.4
    mujoco.mj_step(model, data, nstep=round(t / model.opt.timestep))
    g = -model.opt.gravity[2]
    assert data.qacc[2] == pytest.approx(-g, rel=1e-6)
    assert data.qvel[2] == pytest.approx(-g * t, rel=1e-6)
    # Semi-implicit Euler lags the analytic ½gt² by g·dt·t/2 (4 mm here).
    lag = 0.5 * g * model.opt.timestep * t
    assert data.qpos[2] == pytest.approx(1.5 - 0.5 * g * t**2 - lag, abs=1e-6)


def test_thrust_equal_to_its_weight_holds_altitude_for_5_s():
    model, data = load()
    start_in_the_air(model, data)
    mass = model.body_subtreemass[model.body("mcx2").id]
    data.ctrl[model.actuator("thrust").id] = mass * -model.opt.gravity[2]
    z = []
    for _ in range(round(5.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        z.append(data.qpos[2])
    assert np.max(np.abs(np.array(z) - 1.5)) < 0.01
