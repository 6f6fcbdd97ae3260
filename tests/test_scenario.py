"""Scenario files: the shipped ones load; bad ones are refused naming the field."""

import pytest
import yaml

from rcsim.config import (
    ScenarioError,
    load_scenario,
    parse_scenario,
    read_yaml,
    registry,
    resolve,
)


def base() -> dict:
    return yaml.safe_load(resolve("epuck_random_walk").read_text())


def test_every_shipped_scenario_and_study_loads():
    from rcsim.study import load_study

    assert "epuck_random_walk" in registry() and "auv_basic" in registry()
    for name in registry():
        testbed = read_yaml(name)[1]["testbed"]  # extends resolved
        if testbed == "robot_mcmc":
            from rcsim.robot_mcmc_study import load_comparison

            loaded = load_comparison(name)
        else:
            loaded = load_study(name) if testbed == "mcmc" else load_scenario(name)
        assert loaded.name == name


def test_default_scenario_holds_the_thesis_values():
    s = load_scenario("epuck_random_walk")
    assert s.robots.count == 6
    assert s.navigation.T_nav == 3.125
    assert s.duration == 80 * 60
    assert (s.navigation.u1_min, s.navigation.u2_max, s.random_walk.step) == (0.026, 1.7, 0.2)


def with_change(path: str, value) -> dict:
    data = base()
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return data


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("camera.fsp", 10, r"camera\.fsp: Extra inputs"),  # unknown key (a typo)
        ("robots.count", "six", r"robots\.count: Input should be a valid integer"),
        ("robots.count", 0, r"robots\.count: Input should be greater than or equal to 1"),
        ("robots.count", 400, r"robots\.count: 400 robots .* do not fit"),
        ("robots.count", 200, r"robots\.count: 200 robots .* do not fit"),  # placed at random
        ("robots.start", [[0, 0, 0]], r"robots\.start lists 1 poses for robots\.count = 6"),
        ("camera.fps", 1000.0, r"camera\.fps: period 0\.001 s is shorter than the physics step"),
        ("physics.timestep", 0.5, r"camera\.fps: .* physics step \(physics\.timestep = 0\.5 s\)"),
        ("navigation.T_nav", -1.0, r"navigation\.T_nav: Input should be greater than 0"),
        ("duration", 1.0, r"duration: 1\.0 s is shorter than one T_nav"),
        (
            "camera.calibration.fovy_deg",
            200,
            r"camera\.calibration\.fovy_deg: Input should be less",
        ),
        (
            "detector.blue_upper",
            [0, 0, 300],
            r"detector\.blue_upper\[2\]: Input should be less than or equal to 255",
        ),
    ],
)
def test_bad_values_are_refused_naming_the_field(path, value, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(with_change(path, value))


def test_a_start_off_the_platform_is_refused():
    data = base()
    data["robots"] = {"count": 2, "start": [[0.0, 0.0, 0.0], [1.49, 0.0, 0.0]]}
    with pytest.raises(
        ScenarioError, match=r"robots\.start\[1\]: \(1\.49, 0\.0\) puts the robot off"
    ):
        parse_scenario(data)
    data["robots"] = {"count": 2, "start": [[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]]}
    with pytest.raises(ScenarioError, match=r"robots\.start\[1\]: overlaps robots\.start\[0\]"):
        parse_scenario(data)


def test_unknown_testbed_unknown_name_and_bad_yaml(tmp_path):
    with pytest.raises(ScenarioError, match="testbed: unknown test bed 'boat'"):
        parse_scenario({**base(), "testbed": "boat"})
    with pytest.raises(ScenarioError, match="no scenario 'nope'"):
        load_scenario("nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("testbed: robot\nname: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(bad)


def test_overrides_are_validated_too():
    assert load_scenario("epuck_random_walk", {"seed": 7, "duration": None}).seed == 7
    with pytest.raises(ScenarioError, match="duration: Input should be greater than 0"):
        load_scenario("epuck_random_walk", {"duration": -5})
