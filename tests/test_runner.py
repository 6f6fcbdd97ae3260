"""The multi-rate loop keeps every task on its own rate, on the physics grid, in order."""

import pytest

from rcsim.runner import MultiRateLoop, Task


def test_tasks_fire_at_their_own_rates_on_the_step_grid():
    calls: list[tuple[str, float]] = []
    stepped = []
    tasks = [
        Task("fast", 0.02, lambda t: calls.append(("fast", t))),
        Task("odd", 1 / 30, lambda t: calls.append(("odd", t))),  # not a multiple of dt
        Task("slow", 1.0, lambda t: calls.append(("slow", t))),
    ]
    loop = MultiRateLoop(stepped.append, 0.004, tasks)
    loop.run(3.0, progress=False)
    assert sum(stepped) == 750 and loop.time == pytest.approx(3.0)
    times = {name: [t for n, t in calls if n == name] for name in ("fast", "odd", "slow")}
    assert len(times["fast"]) == 151 and len(times["slow"]) == 4 and len(times["odd"]) == 91
    # 30 Hz on a 4 ms grid: each firing is within half a step of k/30, so the mean rate is exact.
    for k, t in enumerate(times["odd"]):
        assert abs(t - k / 30) <= 0.002 + 1e-12
    # Tasks due at the same step run in the order given.
    assert calls[:3] == [("fast", 0.0), ("odd", 0.0), ("slow", 0.0)]


def test_a_period_shorter_than_the_step_is_refused():
    with pytest.raises(ValueError, match=r"task 'x': period 0\.001 s < physics step 0\.004 s"):
        MultiRateLoop(lambda n: None, 0.004, [Task("x", 0.001, lambda t: None)])


def test_runs_continue_where_they_stopped():
    calls = []
    loop = MultiRateLoop(lambda n: None, 0.01, [Task("a", 0.5, calls.append)])
    loop.run(1.0, progress=False)
    loop.run(1.0, progress=False)
    assert calls == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
