"""The MPC flying the MuJoCo helicopter through the lab's links (issue 3)."""

import json

import mujoco
import numpy as np

from controllers.heli.estimator import EstimatorConfig, HoverController
from controllers.heli.model import HeliParams
from controllers.heli.mpc import LTIMPC, MPCConfig
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.devices.links import Dsm2Config, Dsm2Link, Vicon, ViconConfig
from rcsim.paths import model_file, scenarios_dir


def test_lti_mpc_hovers_the_mujoco_helicopter_within_2_cm_rms():
    model = mujoco.MjModel.from_xml_path(str(model_file("mcx2/scene.xml")))
    data = mujoco.MjData(model)
    plant = HelicopterPlant(model)
    data.qpos[:7] = (0.05, -0.05, 0.9, 1, 0, 0, 0)  # start off the set point
    plant.reset(plant.mass * plant.gravity)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(0)
    link, vicon = Dsm2Link(Dsm2Config(), rng), Vicon(ViconConfig(), rng)
    params = HeliParams.from_mapping(
        json.loads((scenarios_dir() / "mcx2_identified.json").read_text())
    )
    ref = np.array([0.0, 0.0, 1.0, 0.0])
    ctrl = HoverController(
        LTIMPC(params, MPCConfig()), EstimatorConfig(), np.array([0.05, -0.05, 0.9, 0.0])
    )
    dt, per = model.opt.timestep, round(0.02 / model.opt.timestep)
    u = np.array([0.0, 0.0, params.hover_uz, 0.0])
    err = []
    for k in range(int(20.0 / 0.02)):
        t = k * 0.02
        w, x, y, z = data.qpos[3:7]
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        vicon.capture(t, np.array([*data.qpos[:3], yaw]))
        pose = vicon.receive(t)
        if pose is not None:
            u = link.send(ctrl.step(pose, ref))
        for _ in range(per):
            plant.apply(data, u, dt)
            mujoco.mj_step(model, data)
        if t >= 10.0:  # after the approach
            err.append(data.qpos[:3] - ref[:3])
    err = np.array(err)
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert ctrl.mpc.failures == 0
    assert rms[0] < 0.02 and rms[1] < 0.02 and rms[2] < 0.02, rms
