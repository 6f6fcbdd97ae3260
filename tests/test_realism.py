"""The robot bed's imperfections (camera, wheels, links) and its `realism` profiles: each
switched on alone changes what it should; `ideal` is the render and the model unchanged."""

import math

import numpy as np
import pytest

from rcsim.beds import build_bed
from rcsim.config import ScenarioError, parse_scenario
from rcsim.config.base import merged, read_yaml
from rcsim.devices.imaging import Sensor, SensorConfig


def scenario(over: dict | None = None, realism: str = "ideal", **top):
    _, data = read_yaml("epuck_random_walk")
    return parse_scenario(merged(dict(data, realism=realism, **top), over or {}))


def still(over: dict, starts) -> object:
    """A bed whose robots stand at `starts` (x, y, θ), for looking at detections."""
    s = scenario(merged(over, {"robots": {"count": len(starts), "start": starts}}))
    return build_bed(s)


def detection_errors(bed, frames: int = 1) -> np.ndarray:
    """(n,) position error (m) of each robot's detection, mean over `frames` renders."""
    truth = bed.world.poses()
    err = np.zeros(bed.n)
    for _ in range(frames):
        image = bed.sensor.frame([bed.camera.capture(bed.world.data)])
        det = bed.detector.detect(image)
        z = np.array([(d.x, d.y) for d in det])
        assert len(z) == bed.n
        err += np.min(np.hypot(*(z[None, :, :] - truth[:, None, :2]).transpose(2, 0, 1)), axis=1)
    return err / frames


def test_the_ideal_sensor_hands_the_render_over_untouched():
    render = np.random.default_rng(0).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    out = Sensor(SensorConfig(), 64, 48, 43.3, np.random.default_rng(1)).frame([render])
    assert out is render


def test_lab_is_a_profile_beneath_the_scenarios_own_values():
    lab = scenario(realism="lab")
    assert (lab.camera.width, lab.camera.height, lab.camera.stream) == (640, 480, "yuyv")
    assert lab.wheels.radius_std > 0 and lab.bluetooth.latency_s > 0
    mine = scenario({"camera": {"noise_dn": 0.0}, "wheels": {"slip_std": 0.0}}, realism="lab")
    assert mine.camera.noise_dn == 0.0 and mine.wheels.slip_std == 0.0
    assert mine.camera.width == 640  # the rest of the profile stays
    ideal = scenario()
    assert ideal.camera.width == 960 and ideal.wheels.radius_std == 0.0
    with pytest.raises(ScenarioError, match="realism: no profile 'floor'"):
        scenario(realism="floor")


def test_sensor_noise_raises_the_detection_error():
    starts = [[x, y, th] for x, y, th in [(0.0, 0.0, 0.3), (0.5, 0.3, 2.0), (-0.6, -0.4, -1.0)]]
    base = {"camera": {"width": 640, "height": 480, "blur_px": 0.7}}  # soft edges, as optics
    spread, worst = {}, {}
    for noise in (0.0, 12.0):
        bed = still(merged(base, {"camera": {"noise_dn": noise}}), starts)
        truth, errs = bed.world.poses(), np.zeros((30, 3))
        for k in range(30):
            image = bed.sensor.frame([bed.camera.capture(bed.world.data)])
            for d in bed.detector.detect(image):
                i = int(np.argmin(np.hypot(truth[:, 0] - d.x, truth[:, 1] - d.y)))
                errs[k, i] = math.remainder(d.theta - truth[i, 2], math.tau)
        spread[noise] = np.degrees(errs.std(axis=0)).mean()
        worst[noise] = np.degrees(np.abs(errs)).max()
        bed.close()
    # The same frame every time without noise; with it the soft edges wander. (With hard
    # edges the thresholds would not see it: the blue and the dot lie far from them.) The
    # mean error need not grow: noise dithers the ~4-px dot's quantisation bias away.
    assert spread[0.0] < 1e-9 and spread[12.0] > 0.5
    assert worst[12.0] > worst[0.0] + 1.0


def test_distortion_without_undistortion_biases_the_corners():
    starts = [[0.0, 0.0, 0.0], [1.1, 0.8, 0.0], [-1.1, -0.8, 0.0]]
    lens = {"camera": {"width": 640, "height": 480, "distortion": [0.10, -0.25]}}
    raw = still(merged(lens, {"camera": {"calibration": {"distortion": [0.0, 0.0]}}}), starts)
    fixed = still(merged(lens, {"camera": {"calibration": {"distortion": [0.10, -0.25]}}}),
                  starts)  # fmt: skip
    e_raw, e_fixed = detection_errors(raw), detection_errors(fixed)
    # The lens puts the corners 0.75 % (r² ≈ 0.3: k1 r² + k2 r⁴) farther out: ~1 cm at 1.4 m.
    assert e_raw[0] < 0.003 and min(e_raw[1:]) > 0.008
    assert max(e_fixed) < 0.006  # undistorted with the true lens: back to the pixel grid's
    for bed in (raw, fixed):
        bed.close()


def test_frame_latency_lags_the_estimate_and_is_reported():
    a = build_bed(scenario()).run(20.0, progress=False)
    late = build_bed(scenario({"camera": {"latency_s": 0.25}})).run(20.0, progress=False)
    frames = late["realism"]["camera_frames"]
    assert frames["latency_ms"]["mean"] == pytest.approx(250.0, abs=5.0)
    est = lambda s: s["perception"]["estimate_position_error_cm"]["mean"]  # noqa: E731
    # The robots move ~6 cm/s: a quarter-second-old fix pulls the estimate back ~1 cm.
    assert est(late) > est(a) + 0.3


def test_unequal_wheels_curve_a_straight_run_as_the_kinematics_say():
    """One robot commanded straight at 500 steps/s a wheel for 4 s with its right wheel 3 %
    larger turns left at ω = (v_R − v_L) / d."""
    s = scenario({"robots": {"count": 1, "start": [[-0.5, 0.0, 0.0]]}}, perception=False)
    bed = build_bed(s)
    r, half = bed.robot.wheel_radius, bed.robot.axle_length / 2
    from rcsim.world import EpuckWorld

    bed.world = EpuckWorld(np.array([[-0.5, 0.0, 0.0]]), timestep=s.physics.timestep,
                           wheels=np.array([[r, 1.03 * r, half]]))  # fmt: skip
    w = 500 * 2 * math.pi / 1000  # rad/s
    for _ in range(int(4.0 / bed.dt)):
        bed.world.set_wheel_speeds(np.array([[w, w]]))
        bed.world.step()
    theta = bed.world.poses()[0, 2]
    expected = (0.03 * r * w) / (2 * half) * 4.0  # rad
    assert theta == pytest.approx(expected, rel=0.1) and expected > 0.05


def test_the_wheels_drawn_are_the_seeds_and_reported():
    over = {"wheels": {"radius_std": 0.01, "axle_std": 0.015}}
    a, b = build_bed(scenario(over)), build_bed(scenario(over))
    c = build_bed(scenario(over, seed=1))
    assert np.array_equal(a.true_wheels, b.true_wheels)
    assert not np.allclose(a.true_wheels, c.true_wheels)
    m = a.world.model
    left = m.geom("epuck0/left_wheel").size[0]
    assert left == pytest.approx(a.true_wheels[0, 0]) and left != pytest.approx(0.0205, abs=1e-7)
    out = a.realism_results()
    assert out["wheels_mm"]["epuck0"]["left_radius"] == pytest.approx(1e3 * left, abs=1e-3)


def test_bluetooth_latency_and_drops_are_counted():
    s = build_bed(scenario({"bluetooth": {"latency_s": 0.1, "drop_probability": 0.2}}))
    out = s.run(40.0, progress=False)
    bt = out["realism"]["bluetooth"]
    assert bt["sent"] == 6 * 13 and 4 <= bt["dropped"] <= 30
    assert out["status"] == "completed"


def test_the_ceiling_panels_light_the_table_unevenly_and_the_markers_stay_found():
    starts = [[x, y, 0.5] for x, y in [(0.0, 0.0), (1.0, 0.7), (-1.0, -0.7), (1.0, -0.7)]]
    table = {"robots": {"count": 4, "start": starts}, "camera": {"width": 640, "height": 480}}
    uniform, ceiling = (still(merged(table, {"scene": {"lighting": lit}}), starts)
                        for lit in ("uniform", "ceiling"))  # fmt: skip
    images = [b.camera.capture(b.world.data).mean(axis=2) for b in (uniform, ceiling)]
    centre, corner = (slice(230, 250), slice(370, 390)), (slice(40, 60), slice(40, 60))
    assert images[0][centre].mean() == images[0][corner].mean() == 255.0  # saturated, flat
    assert images[1][centre].mean() > 1.2 * images[1][corner].mean()  # under the panels
    assert images[1][centre].mean() < 250.0  # not saturated: texture and noise survive
    assert detection_errors(ceiling).max() < 0.01


def test_a_stepper_asked_beyond_its_pull_out_torque_loses_whole_cycles():
    """A firmware that jumps a wheel from 0 to 1000 steps/s in one control period asks
    the rotor more torque than it has: it slips 4 steps at a time and the robot falls
    short of its odometry; within its torque it loses none."""

    def drive(pullout: float, accel: float) -> tuple[object, float]:
        over = {"robots": {"count": 1, "start": [[-0.8, 0.0, 0.0]]},
                "stepper": {"pullout_torque": pullout, "max_accel": accel}}  # fmt: skip
        bed = build_bed(scenario(over, perception=False))
        for f in bed.followers:  # a straight run at full speed, no reference
            f.step = lambda executed, dt: (1000, 1000)
        bed.loop.run(2.0)
        return bed, bed.world.poses()[0, 0] + 0.8

    _, travelled = drive(0.0, 1e6)
    assert travelled == pytest.approx(2.0 * 0.1288, rel=0.02)  # 1000 steps/s, 41-mm wheels
    bed, short = drive(0.014, 1e6)
    lost = bed.missed_steps[0]
    assert lost.sum() > 0 and np.all(lost % 4 == 0)
    step = 2 * math.pi * bed.robot.wheel_radius / 1000  # m a step
    assert travelled - short == pytest.approx(lost.mean() * step, rel=0.2, abs=2 * step)
    assert bed.realism_results()["missed_steps"]["epuck0"] == lost.tolist()
    gentle, _ = drive(0.014, 5000.0)  # a ramp the rotor can follow
    assert gentle.missed_steps.sum() == 0


def test_the_frame_workers_give_the_detections_and_image_of_the_main_process():
    """Frames processed in the worker processes (the lab's frame latency): the same image
    and detections as rendered, sensed and detected in the main process with the same
    draws — whichever worker takes a frame, an exposure of two renders too."""
    import copy

    import mujoco

    from rcsim.devices.frame_process import FramePipeline, FrameSetup, poses_of
    from rcsim.world import GLOBAL_EYE

    bed = build_bed(scenario(realism="lab"))
    assert not bed.frames_link.ideal and len(bed.camera.hidden) == 1  # the floor: unseen
    assert len(build_bed(scenario()).camera.hidden) == 0  # 16:9: seen past the table's ends
    m, d = bed.world.model, bed.world.data
    sensor = copy.deepcopy(bed.sensor)
    back = []
    pipeline = FramePipeline(
        FrameSetup(m, GLOBAL_EYE, bed.camera.width, bed.camera.height,
                   tuple(bed.camera.hidden), bed.sensor, bed.detector),
        lambda i, det, img: back.append((i, img)),
    )  # fmt: skip
    try:
        expected, jobs = [], []
        for k in range(4):
            renders = [poses_of(d)]
            scenes = [bed.camera.snapshot(d)]
            if k == 3:  # an exposure: two renders averaged
                mujoco.mj_step(m, d, 5)
                renders.append(poses_of(d))
                scenes.append(bed.camera.snapshot(d))
            draws = sensor.draw()
            image = sensor.frame([bed.camera.render(s) for s in scenes], draws)
            expected.append((image, bed.detector.detect(image)))
            jobs.append(pipeline.submit(k, renders, draws, keep_image=True))
            mujoco.mj_step(m, d, 25)
        for (_, detections), job in zip(expected, jobs, strict=True):
            assert job.result() == detections and len(detections) == bed.n
        assert [i for i, _ in back] == [0, 1, 2, 3]  # in frame order
        for (image, _), (_, got) in zip(expected, back, strict=True):
            assert np.array_equal(got, image)
    finally:
        pipeline.close()
        bed.close()


def test_frames_queued_faster_than_the_workers_take_them_do_not_hang_the_run():
    """A starved worker (a loaded host) blocked sending a recorded image once filled its
    socket with queued frames: main and worker waited for each other. Every frame of a
    burst comes back, in order, with its image."""
    import threading

    from rcsim.devices.frame_process import FramePipeline, FrameSetup, poses_of
    from rcsim.world import GLOBAL_EYE

    bed = build_bed(scenario(realism="lab"))
    back = []
    pipeline = FramePipeline(
        FrameSetup(bed.world.model, GLOBAL_EYE, bed.camera.width, bed.camera.height,
                   tuple(bed.camera.hidden), bed.sensor, bed.detector),
        lambda i, det, img: back.append((i, img.shape)),
    )  # fmt: skip
    done = []

    def burst():
        jobs = [pipeline.submit(k, [poses_of(bed.world.data)], bed.sensor.draw(), True)
                for k in range(60)]  # fmt: skip
        done.append([len(j.result()) for j in jobs])

    try:
        worker = threading.Thread(target=burst, daemon=True)
        worker.start()
        worker.join(120.0)
        assert done, "the frame pipeline hung"
        assert done[0] == [bed.n] * 60
        assert [i for i, _ in back] == list(range(60))
        assert all(shape == (bed.camera.height, bed.camera.width, 3) for _, shape in back)
    finally:
        if done:
            pipeline.close()
        bed.close()
