"""The MPC flying the MuJoCo helicopter through the lab's links (issue 3)."""

import numpy as np

from rcsim.beds.heli.bed import HeliBed
from rcsim.config import load_scenario


def test_lti_mpc_hovers_the_mujoco_helicopter_within_2_cm_rms():
    """From 5 cm off in x and y and 10 cm low: the approach, then 10 s of hover."""
    scenario = load_scenario("heli_hover_lti").model_copy(
        update={"start": (0.05, -0.05, 0.9, 0.0), "settle": 10.0}
    )
    bed = HeliBed(scenario)
    summary = bed.run(20.0, progress=False)
    assert bed.craft[0].controller.mpc.failures == 0 and summary["status"] == "completed"
    rms = np.array([summary["rms_cm"][a] for a in "xyz"])
    assert np.all(rms < 2.0), rms
    # It did move: the estimate converged from the start to the set point.
    assert np.allclose(bed.craft[0].pose()[:3], [0.0, 0.0, 1.0], atol=0.01)
