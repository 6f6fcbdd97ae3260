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


class _Asked:
    """A trajectory that notes the times a controller reads it at."""

    def __init__(self, inner):
        self.inner, self.w, self.period, self.times = inner, inner.w, inner.period, []

    def setpoint(self, t):
        self.times.append(t)
        return self.inner.setpoint(t)

    def window(self, p, t, horizon):
        self.times.append(t)
        return self.inner.window(p, t, horizon)


def test_the_flight_controller_reads_its_reference_where_its_state_is():
    """The pose comes `latency` after its exposure and the command acts `delay` after it:
    with the prediction the reference is read at exposure + delay, without it at the
    exposure (the state's time either way)."""
    from controllers.common.roles import HeliContext
    from controllers.heli.flight import MPCFlight, MPCFlightConfig
    from controllers.heli.model import U_HIGH, U_LOW, HeliParams
    from controllers.heli.trajectory import periodic

    p = HeliParams(-0.5, -0.4, -5.0, 17.7, 20.9, 17.8, 111.0)
    circle = periodic("circle", (0, 0, 1), 0.5, 4.0, 1.0, 1.0, 0.02)
    for predict, lead in ((True, 0.052 - 0.03), (False, -0.03)):
        asked = _Asked(circle)
        context = HeliContext(0.02, np.array([0.5, 0.0, 1.0, 0.0]), p, asked, U_LOW, U_HIGH,
                              delay=0.052, latency=0.03)  # fmt: skip
        flight = MPCFlight(MPCFlightConfig(kind="ltv", predict_delay=predict), context)
        asked.times.clear()
        flight.step(np.array([0.5, 0.0, 1.0, 0.0]), 1.23)
        assert np.allclose(asked.times, 1.23 + lead), (predict, asked.times)


def test_delay_compensation_restores_the_nominal_tracking_under_a_known_delay():
    """The circle of Fig. 6.5 with the pose 50 ms late and the command 52 ms after the
    exposure (the shipped 10 / 12 ms, five times over): predicted over the commands in
    flight, the tracking stays within 1.6× the nominal; unpredicted, it swings (> 5×)."""

    def flown(latency, phase, predict):
        over = {"vicon": {"latency": latency}, "dsm2": {"phase": phase},
                "controller": {"predict_delay": predict}}  # fmt: skip
        summary = HeliBed(load_scenario("heli_circle_ltv", over)).run(14.0, progress=False)
        assert summary["status"] == "completed"
        return max(summary["rms_cm"]["x"], summary["rms_cm"]["y"])

    nominal = flown(0.01, 0.012, True)
    assert nominal < 0.6, nominal
    assert flown(0.05, 0.052, True) < 1.6 * nominal
    assert flown(0.05, 0.052, False) > 5.0 * nominal
