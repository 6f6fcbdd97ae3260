"""AuRoPaS' rigs under `lab` (issue 34, part 3): each imperfection alone moves what its
physics says, on the real rig model; the thesis' set-point feed of the tracking check."""

import math

import mujoco
import numpy as np
import pytest

from controllers.ptz.coverage import Grid
from rcsim.beds import build_bed
from rcsim.beds.auropas.rig_errors import Backlash, looked_up
from rcsim.config import load_scenario


def bed_with(over: dict, scenario: str = "ptz_track_straight", **top):
    return build_bed(load_scenario(scenario, {"perception": False, **top, **over}))


def true_hit(bed, rig) -> np.ndarray:
    """Where the true image centre meets the ground, from MuJoCo's camera."""
    d = bed.world.data
    pos, view = d.cam_xpos[rig.cam_id], -d.cam_xmat[rig.cam_id].reshape(3, 3)[:, 2]
    return pos[:2] - pos[2] / view[2] * view[:2]


def aim_at(bed, rig, point) -> np.ndarray:
    """Put the rig's joints where its calibrated model centres `point`; the hit then."""
    z = rig.cam.pan_tilt_for(np.asarray(point))
    bed.world.data.qpos[rig.joint] = z
    mujoco.mj_forward(bed.world.model, bed.world.data)
    return true_hit(bed, rig)


def test_the_lab_profile_loads_on_auropas_and_fills_the_rigs_errors():
    """`realism: lab` on AuRoPaS stacks the robot bed's profile (evaders, PC) and the
    rigs' own; before, it was refused for a random-walk section it does not run."""
    s = load_scenario("ptz_patrol_rlp", {"realism": "lab"})
    assert s.rig_errors.lookup and s.rig_errors.backlash_deg == (0.1, 0.1)
    assert s.encoder.latency_jitter == pytest.approx(0.0045) and s.ptz_image.noise_dn == 0.8
    assert s.compute.model == "lab" and s.camera.width == 640  # robot_lab beneath
    ideal = load_scenario("ptz_patrol_rlp")
    assert not ideal.rig_errors.lookup and ideal.encoder.drop_probability == 0.0


@pytest.mark.parametrize("refine", [1.0, 4.0])
def test_the_look_up_gives_a_cell_centre_within_half_a_cell(refine):
    grid = Grid((-0.5, 0.4), (0.5, 1.0), (60, 45))
    table = looked_up(lambda p: (float(p[0]), float(p[1])), grid, refine)
    rng = np.random.default_rng(0)
    step = np.array(grid.step) / refine
    for z in rng.uniform((-0.5, 0.4), (0.5, 1.0), (200, 2)):
        q = np.array(table(z))
        cell = (q - np.array(grid.lo)) / step - 0.5
        assert np.allclose(cell, np.round(cell), atol=1e-9)  # a centre
        assert np.all(np.abs(q - z) <= step / 2 + 1e-12)


def test_a_heading_error_moves_the_view_by_range_times_angle_and_not_the_encoders():
    """Pan zero's heading off by δ turns the true view about the true base: the image
    centre lands r δ from where the calibration puts it (r the horizontal range)."""
    bed = bed_with({"rig_errors": {"yaw_std_deg": 0.5}}, seed=3)
    rig = bed.rigs[1]
    delta = math.radians(rig.truth.spec.yaw_deg - rig.spec.yaw_deg)
    assert abs(math.degrees(delta)) > 0.05
    for point in [(0.0, 0.0), (-0.5, 0.4), (0.6, -0.3)]:
        hit = aim_at(bed, rig, point)
        r = np.hypot(*(np.array(point) - rig.spec.base))
        assert np.hypot(*(hit - point)) == pytest.approx(r * abs(delta), rel=0.08)
        assert np.allclose(rig.read(bed.world.data), rig.cam.pan_tilt_for(np.array(point)),
                           atol=math.radians(0.006))  # fmt: skip


def test_a_tilt_zero_error_moves_the_view_along_its_range():
    """The tilt encoder reading δ too much: the true view looks δ higher than the PC
    thinks; the centre lands farther by about δ (r² + H²) / H along the view."""
    bed = bed_with({"rig_errors": {"tilt_zero_std_deg": 0.3}}, seed=5)
    rig = bed.rigs[1]
    delta = rig.truth.tilt_zero
    assert abs(math.degrees(delta)) > 0.05
    point = np.array([0.0, 0.0])
    z = np.array(rig.cam.pan_tilt_for(point))
    bed.world.data.qpos[rig.joint] = z - [0.0, delta]  # the PC reads z
    mujoco.mj_forward(bed.world.model, bed.world.data)
    assert rig.read(bed.world.data)[1] == pytest.approx(z[1], abs=math.radians(0.006))
    hit = true_hit(bed, rig)
    r, h = np.hypot(*(point - rig.spec.base)), rig.spec.height
    assert np.hypot(*(hit - point)) == pytest.approx(abs(delta) * (r * r + h * h) / h, rel=0.1)


def test_backlash_lets_the_view_lag_half_the_play_and_stand_on_a_reversal():
    bed = bed_with({"rig_errors": {"backlash_deg": [0.4, 0.2]}})
    rig = bed.rigs[1]
    d, half = bed.world.data, np.radians([0.2, 0.1])

    def view_after(motor) -> np.ndarray:
        d.qpos[rig.joint] = motor
        rig.view.apply(rig.play(np.array(motor)), motor[1])
        mujoco.mj_forward(bed.world.model, d)
        return true_hit(bed, rig)

    z0 = np.array(rig.cam.pan_tilt_for(np.array([0.0, 0.0])))
    assert isinstance(rig.play, Backlash)
    for k in range(1, 11):  # pan and tilt both rising: the output trails by half the play
        view_after(z0 + k * np.radians(0.1))
    up = z0 + np.radians(1.0)
    lagged = view_after(up)
    assert np.hypot(*(lagged - rig.cam.centre_ground(*(up - half)))) < 1e-3
    back = up - 0.5 * 2 * half  # reversing by less than the play: the view stays
    assert np.hypot(*(view_after(back) - lagged)) < 1e-9
    beyond = up - 4 * half  # through the play: it follows, now leading by half of it
    assert np.hypot(*(view_after(beyond) - rig.cam.centre_ground(*(beyond + half)))) < 1e-3


def test_lost_read_outs_are_counted_at_their_rate_and_the_run_goes_on():
    bed = bed_with({"encoder": {"drop_probability": 0.2, "latency_jitter": 0.01}})
    s = bed.run(20.0, progress=False)
    reads = 20.0 / 0.25
    for cam in s["cameras"].values():
        lost = cam["encoder_readouts_lost"]
        assert abs(lost - 0.2 * reads) < 3 * math.sqrt(reads * 0.2 * 0.8)
    assert s["status"] == "completed"


def test_the_video_path_adds_its_noise_to_the_frame():
    """On a mid-grey frame (the platform's render itself is white, saturated), the frame
    grabber's frame differs from it by the noise's σ."""
    bed = bed_with({"ptz_image": {"noise_dn": 4.0}})
    grey = np.full((240, 320, 3), 128, dtype=np.uint8)
    frame = bed.rigs[0].video.frame([grey])
    assert (frame.astype(float) - grey).std() == pytest.approx(4.0, rel=0.05)
    bed.close()
    ideal = bed_with({})
    assert ideal.rigs[0].video is None  # ideal: the render as it is
    ideal.close()


def test_the_thesis_set_point_feed_trails_by_the_switching_box():
    """Fed as set points with Alg. 5.2's transition, the camera keeps about (b_φ, b_ψ)
    from its current set point (√(0.5² + 0.3²) = 0.58°: Table 5.2's pan-tilt column) while
    its image centre stays on the path."""
    bed = bed_with({"track": {"path": "straight", "feed": "setpoints"}})
    s = bed.run(40.0, progress=False)
    t = s["cameras"]["cam2"]["tracking"]
    assert t["feed"] == "setpoints" and t["pan_tilt_error_deg"]["n"] == 0
    assert 0.45 < t["reference_deg"]["mean"] < 0.75
    assert t["to_path_cm"]["max"] < 1.0
    feed = bed.rigs[1].strategy.feed
    assert feed.switches > 100  # the path's points, one after another


USER_TRACK = '''
from controllers.ptz.patrol import TrackPath, ground_path


class MyTrack:
    """A user's tracking check: references and now(), no path or done of its own."""

    def __init__(self, config, context):
        path = ground_path("straight", 0.03)
        self.feed = TrackPath(path, context.pan_tilt_for, context.period, context.horizon)

    def references(self, plan_z=None):
        return self.feed.references(plan_z)

    def now(self):
        return self.feed.now()
'''


def test_a_users_strategy_with_now_is_scored_as_the_docs_say(tmp_path):
    """docs/controllers.md: the bed scores Table 5.2's errors for a strategy with a
    `now()`; one without the shipped feed's `path` and `done` still is."""
    (tmp_path / "my_track.py").write_text(USER_TRACK)
    strategy = {"python": f"{tmp_path / 'my_track.py'}:MyTrack"}
    bed = bed_with({"strategy": strategy, "track": None}, scenario="ptz_patrol_rlp")
    s = bed.run(20.0, progress=False)
    bed.close()
    t = s["cameras"]["cam2"]["tracking"]
    assert s["status"] == "completed" and t["feed"] is None
    assert t["pan_tilt_error_deg"]["n"] > 40 and t["pan_tilt_error_deg"]["mean"] < 0.3
    assert t["to_path_deg"]["n"] == 0  # no shipped path to measure against
