"""The flight room as a safety envelope, every physics step (rcsim/beds/heli/bed.py): the
ceiling met when a climb gets there, a spell outside the fence counted once with its
depth, a helicopter out of the room a failed run."""

import mujoco
import numpy as np
import pytest

from rcsim.beds import build_bed
from rcsim.beds.heli.bed import HelicopterCrashed
from rcsim.config import load_scenario


class Hold:
    """A flight controller holding the hover sticks, whatever happens."""

    kind = "hold"

    def __init__(self, config, context):
        self.u = np.array([0.0, 0.0, context.params.hover_uz, 0.0])

    def step(self, pose, t):
        return self.u


def _bed(duration: float = 2.0):
    over = {"duration": duration, "disturbance": {"enabled": False},
            "controller": {"user": {"python": f"{__file__}:Hold"}}}  # fmt: skip
    return build_bed(load_scenario("heli_hover_lti", over))


def _place(bed, x, y, z, vz=0.0):
    a = bed.scene.qpos_adr[0]
    bed.data.qpos[a : a + 3] = (x, y, z)
    bed.data.qvel[bed.scene.qvel_adr[0] : bed.scene.qvel_adr[0] + 6] = 0.0
    bed.data.qvel[bed.scene.qvel_adr[0] + 2] = vz
    mujoco.mj_forward(bed.model, bed.data)


def _touching_height(bed) -> float:
    """The frame's height at which the airframe first touches the ceiling (bisection)."""
    lo, hi = 2.0, 2.5
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        _place(bed, 0.0, 0.0, mid)
        lo, hi = (lo, mid) if bed.data.ncon else (mid, hi)
    return hi


def test_a_climb_meets_the_ceiling_when_it_gets_there():
    bed = _bed()
    h = _touching_height(bed)
    _place(bed, 0.0, 0.0, h - 0.05, vz=1.0)  # 5 cm below, climbing at 1 m/s
    with pytest.raises(HelicopterCrashed, match="touched ceiling") as e:
        bed.run(progress=False)
    t = float(str(e.value).split("t = ")[1].split(" s")[0])
    # 50 ms at 1 m/s; hover thrust against gravity and the drag change it by < 1 mm
    assert t == pytest.approx(0.05, abs=0.004) and bed.status == "failed"


def test_a_spell_outside_the_fence_is_counted_once_with_its_depth():
    bed = _bed(3.0)
    _place(bed, 1.2, 0.0, 1.0)  # 0.2 m past the fence's +x face
    bed.advance(0.5, False)
    _place(bed, 0.0, 0.0, 1.0)  # back inside
    bed.advance(0.5, False)
    (spell,) = bed.craft_results()["fence_exits"]
    start, end, depth, at = spell
    assert start == pytest.approx(0.002) and end == pytest.approx(0.502, abs=0.003)
    assert depth == pytest.approx(0.2, abs=0.01) and at[0] > 1.19


def test_a_helicopter_out_of_the_room_fails_the_run():
    bed = _bed()
    _place(bed, 0.0, 0.0, 2.7)  # above the ceiling, touching nothing
    with pytest.raises(HelicopterCrashed, match=r"left the flight room at t = 0\.002 s"):
        bed.run(progress=False)
    assert bed.summary()["status"] == "failed"


def test_a_set_point_near_the_ceiling_is_refused_at_load_naming_it():
    # (the MPC's state box, 2.0 m, binds before the ceiling's 2.5 m less reach and margin)
    from rcsim.config import ScenarioError

    points = [[0.0, 0.0, 0.0, 1.0, 0.0], [4.0, 0.0, 0.0, 2.45, 0.0]]  # 5 cm under it
    over = {"reference": {"kind": "setpoints", "points": points}}
    with pytest.raises(ScenarioError, match=r"reference\.points\[1\]: \(0\.000, 0\.000, 2\.450\)"):
        load_scenario("heli_hover_lti", over)
