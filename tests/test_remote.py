"""A controller in its own process over Zenoh (rcsim/remote.py): lockstep runs equal the
in-process ones in every role, the real-time clock paces the run, and a process that
dies, or serves another role, fails the run by name."""

import re
import signal
import subprocess
import sys
import time

import pytest

from rcsim.beds import build_bed
from rcsim.config import ScenarioError, load_scenario
from rcsim.remote import LinkError
from rcsim.user_code import UserCodeError

MCMC = "controllers.epuck.mcmc_planner:MCMCPlanner"


def _serve(spec: str, role: str, port: int) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "rcsim.cli", "controller", "serve", spec, "--role", role,
         "--listen", f"tcp/127.0.0.1:{port}"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _remote(port: int, timeout: float = 30.0) -> dict:
    return {"connect": f"tcp/127.0.0.1:{port}", "timeout_s": timeout}


def test_a_planner_in_its_own_process_flies_the_in_process_run_in_lockstep():
    base = {"duration": 20.0, "perception": False, "compute": {"model": "lab"}}
    here = build_bed(load_scenario("epuck_mcmc", base)).run(progress=False)
    server = _serve(MCMC, "planner", 7471)
    try:
        over = {**base, "remote": {"planner": _remote(7471)}}
        there = build_bed(load_scenario("epuck_mcmc", over)).run(progress=False)
        assert server.wait(timeout=20) == 0  # the run's bye ends it
    finally:
        server.kill()
    here.pop("timing")
    t_there = there.pop("timing")
    assert there == here and there["status"] == "completed"
    assert [c["class"] for c in t_there["controllers"]][-1] == "remote MCMCPlanner"
    assert there["mcmc"]["robot_steps"] > 0  # the planner's own figures, over the link too


def test_a_flight_controller_in_its_own_process_flies_the_in_process_run_in_lockstep():
    base = {"duration": 8.0, "compute": {"model": "lab"}}
    here = build_bed(load_scenario("heli_hover_lti", base)).run(progress=False)
    server = _serve("controllers.heli.flight:MPCFlight", "flight_controller", 7476)
    try:
        over = {**base, "remote": {"flight_controller": _remote(7476)}}
        there = build_bed(load_scenario("heli_hover_lti", over)).run(progress=False)
        assert server.wait(timeout=20) == 0
    finally:
        server.kill()
    here.pop("timing")
    there.pop("timing")
    assert there == here and there["status"] == "completed" and there["rms_cm"]["z"] > 0


def _serve_keyed(spec: str, role: str, port: int, key: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "rcsim.cli", "controller", "serve", spec, "--role", role,
         "--listen", f"tcp/127.0.0.1:{port}", "--key", key],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def test_an_estimator_and_two_patrols_in_their_own_processes_run_as_in_process():
    base = {"duration": 6.0, "compute": {"model": "lab"}}
    here = build_bed(load_scenario("ptz_patrol_rlp", base)).run(progress=False)
    servers = [
        _serve_keyed("controllers.epuck.association:EKFTracker", "estimator", 7478, "t/est"),
        _serve_keyed("controllers.ptz.patrol:RLPPatrol", "patrol", 7479, "t/cam1"),
        _serve_keyed("controllers.ptz.patrol:RLPPatrol", "patrol", 7480, "t/cam2"),
    ]
    try:
        link = {port: {**_remote(port), "key": key}
                for port, key in ((7478, "t/est"), (7479, "t/cam1"), (7480, "t/cam2"))}  # fmt: skip
        remote = {"estimator": link[7478], "patrol": {"cam1": link[7479], "cam2": link[7480]}}
        there = build_bed(load_scenario("ptz_patrol_rlp", {**base, "remote": remote})).run(
            progress=False
        )
        assert [s.wait(timeout=20) for s in servers] == [0, 0, 0]
    finally:
        for s in servers:
            s.kill()
    here.pop("timing")
    there.pop("timing")
    assert there == here and there["status"] == "completed"


def test_the_real_time_clock_paces_the_run_and_takes_the_round_trip_as_compute_time():
    server = _serve("controllers.heli.flight:MPCFlight", "flight_controller", 7477)
    try:
        link = {**_remote(7477), "clock": "realtime"}
        over = {"duration": 3.0, "remote": {"flight_controller": link}}
        bed = build_bed(load_scenario("heli_hover_lti", over))
        s = bed.run(progress=False)
        assert server.wait(timeout=20) == 0
    finally:
        server.kill()
    pace = s["timing"]["pace"]
    # never ahead of the wall clock (pacing sleeps; a slow host only lags behind it)
    assert s["status"] == "completed" and s["timing"]["wall_time_s"] >= 0.99 * 3.0
    assert pace["firings"] > 0 and pace["slept_s"] > 0 and "paced, lag p99" in bed.headline()
    (role,) = s["compute"]["roles"]
    # a round trip longer than the period (a loaded host) makes the next request wait
    assert role["compute"] == "measured" and role["calls"] + role["skipped_requests"] == 150
    assert role["compute_ms"]["mean"] > 0.05  # a round trip, not zero: it is felt


HANGS = """
import time

from controllers.heli.flight import MPCFlight


class Hangs(MPCFlight):
    calls = 0

    def step(self, pose, t):
        self.calls += 1
        if self.calls == 25:
            time.sleep(0.045)  # late: past its 20-ms period, within the 60-ms wait
        if self.calls == 50:
            time.sleep(60.0)  # never answers
        return super().step(pose, t)
"""


@pytest.mark.parametrize(
    "timeout, ends",
    [
        # the link's timeout first: the run fails naming the role and the call
        (0.5, r"LinkError.*flight_controller.*not answered call 50 within timeout_s = 0.5 s"),
        # the receiver's own failsafe first (1 s without frames): the throttle cut, it falls
        (10.0, r"HelicopterCrashed.*touched floor .* after its controller's commands stopped "
               r"\(the lab PC's watchdog at t = 1.[01]\d s\) and the DSM2 receiver's failsafe"),
    ],
)  # fmt: skip
def test_on_the_real_time_clock_a_controller_that_never_answers_is_late_then_failsafe_then_failed(
    tmp_path, timeout, ends
):
    (tmp_path / "hangs.py").write_text(HANGS)
    server = _serve(f"{tmp_path / 'hangs.py'}:Hangs", "flight_controller", 7481)
    try:
        assert "rcsim controller:" in server.stderr.readline()  # it listens
        link = {**_remote(7481, timeout), "clock": "realtime"}
        over = {"duration": 20.0, "remote": {"flight_controller": link}}
        bed = build_bed(load_scenario("heli_hover_lti", over))
        with pytest.raises(Exception):  # noqa: B017 (which one: the error below)
            bed.run(progress=False)
        s = bed.summary()  # as `rcsim run` ends a failed run: its summary, then the links
        bed.close_links()
        # the hung process ends itself once the simulator has gone (no orphan)
        assert server.wait(timeout=15) == 1
    finally:
        server.kill()
    (role,) = s["compute"]["roles"]
    period = 0.02
    assert s["status"] == "failed" and re.search(ends, s["error"]), s["error"]
    assert role["late_results"] >= 1 and role["unanswered_calls"] == 1
    # the 50th request unanswered: the failsafe fired 3 periods after it, on the
    # simulated clock, and the loop went on meanwhile (later requests skipped). On a slow
    # host a call may run past the 60-ms wait before (a failsafe that clears when its
    # reply comes), and each late call skips requests, so the 50th comes a few periods on.
    (fired, cleared) = role["failsafe"][-1]
    assert cleared is None and all(c is not None for _, c in role["failsafe"][:-1])
    assert 49 * period < fired - 3 * period < 60 * period + 0.01
    assert role["skipped_requests"] > 20
    if timeout < 1:  # failed a timeout after the request, the pacing's lag within 0.3 s
        asked = fired - 3 * period
        assert asked + timeout - 0.03 < bed.sim_time < asked + timeout + 0.3, bed.sim_time


def test_the_reference_fences_clips_come_back_from_the_controllers_side():
    import numpy as np

    from controllers.common.roles import HeliContext
    from controllers.heli.geofence import FencedReference, Geofence
    from controllers.heli.model import U_HIGH, U_LOW, HeliParams
    from controllers.heli.trajectory import held_setpoints
    from rcsim.remote import build_context, context_message, mirror, mirrored

    w = held_setpoints([(0.0, 0.0, 0.0, 2.4, 0.0)], 1.0, 0.02)  # above the fence's top
    fenced = FencedReference(w, Geofence((-1.0, -1.0, 0.2), (1.0, 1.0, 2.0)))
    p = HeliParams(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)
    sim = HeliContext(0.02, np.zeros(4), p, fenced, U_LOW, U_HIGH)
    # the trajectory travels as data: the controller's side gets its own copy
    there = build_context(context_message(sim), None, "k", 1.0)
    assert isinstance(there.trajectory, FencedReference) and there.trajectory is not fenced
    assert there.trajectory.setpoint(0.5)[2] == 2.0 and fenced.clips == 0
    mirror(sim, "flight_controller", mirrored(there, "flight_controller"), "reply")
    assert fenced.clips == 1 and fenced.spells[0].most == pytest.approx(0.4)
    with pytest.raises(LinkError, match=r"reply.ctx.trajectory.reference: not an attribute"):
        mirror(sim, "flight_controller", {"trajectory": {"reference": 1}}, "reply")


def test_a_controller_process_that_dies_fails_the_run_naming_the_role():
    server = _serve(MCMC, "planner", 7472)
    over = {"duration": 900.0, "perception": False, "remote": {"planner": _remote(7472)}}
    bed = build_bed(load_scenario("epuck_mcmc", over))
    kill = f"import os, time; time.sleep(4); os.kill({server.pid}, 9)"
    killer = subprocess.Popen([sys.executable, "-c", kill])
    try:
        with pytest.raises(UserCodeError, match="planner controller's process ended"):
            bed.run(progress=False)
    finally:
        killer.wait()
        server.kill()
    assert bed.status == "failed" and bed.sim_time < 900.0


def test_a_process_serving_another_role_is_refused_naming_both():
    server = _serve(MCMC, "planner", 7473)
    try:
        over = {"duration": 5.0, "remote": {"flight_controller": _remote(7473)}}
        with pytest.raises(UserCodeError, match=r"serves the role 'planner'.*'flight_controller'"):
            build_bed(load_scenario("heli_hover_lti", over))
    finally:
        server.send_signal(signal.SIGTERM)
        assert server.wait(timeout=20) in (0, 143)


def test_no_process_at_the_link_is_a_clear_error_after_its_timeout():
    over = {"duration": 5.0, "perception": False, "remote": {"planner": _remote(7479, 0.5)}}
    start = time.monotonic()
    with pytest.raises(UserCodeError, match="no controller process for the role 'planner'"):
        build_bed(load_scenario("epuck_mcmc", over))
    assert time.monotonic() - start < 10.0


@pytest.mark.parametrize(
    "link, field",
    [
        ({"connect": "127.0.0.1:7447"}, "remote.planner.connect"),
        ({"connect": "tcp/localhost:99999"}, "remote.planner.connect"),
        ({"connect": "tcp/127.0.0.1:7447", "clock": "fast"}, "remote.planner.clock"),
        ({"connect": "tcp/127.0.0.1:7447", "timeout_s": 0.0}, "remote.planner.timeout_s"),
        ({"connect": "tcp/127.0.0.1:7447", "key": "a b"}, "remote.planner.key"),
    ],
)
def test_a_link_that_does_not_parse_is_refused_at_load_naming_the_field(link, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario("epuck_mcmc", {"remote": {"planner": link}})


def test_messages_round_trip_arrays_and_records_and_refuse_garbage():
    import numpy as np

    from controllers.heli.model import HeliParams
    from rcsim.remote import LinkError, decode, dumps, encode, loads

    p = HeliParams(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)
    value = {"a": np.arange(6.0).reshape(2, 3), "p": p, "t": (1, 2.5)}
    back = decode(loads(dumps({"v": 1, "x": encode(value)}), "m")["x"])
    assert np.array_equal(back["a"], value["a"]) and back["p"] == p and back["t"] == [1, 2.5]
    # another language's program may send the array as a nested list, or as base64 bytes
    nested = {"$nd": [[1, 2], [3, 4]], "dtype": "<i8", "shape": [2, 2]}
    assert decode(nested).tolist() == [[1, 2], [3, 4]]
    big_endian = {"$nd": "P/AAAAAAAAA=", "dtype": ">f8", "shape": [1]}
    assert decode(big_endian).tolist() == [1.0]
    used = {0: 2, 3: 1}  # an estimator's {robot: detection}: int keys survive
    assert decode(loads(dumps({"v": 1, "x": encode(used)}), "m")["x"]) == used
    with pytest.raises(LinkError, match=r"x: not an array"):
        decode({"$nd": "P/AAAAAAAA", "dtype": "<f8", "shape": [1]}, "x")  # 7 bytes
    with pytest.raises(LinkError, match="not a JSON message"):
        loads(b"{nope", "m")
    with pytest.raises(LinkError, match="message version 7, this side speaks version 1"):
        loads(b'{"v": 7}', "m")
    with pytest.raises(LinkError, match="'os' is not a record"):
        decode({"$dc": "os", "f": {}})
