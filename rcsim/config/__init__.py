"""Scenario files (YAML) parsed into typed, validated configuration.

Every field has the thesis' value as its default; a file overrides what it names. One
strict base (`base.py`); each test bed's schema and its physical checks in its own module;
a scenario is the union of the beds' schemas, told apart by `testbed:`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import yaml
from pydantic import Field, TypeAdapter

from rcsim.config.auropas import AuropasScenario, with_layout
from rcsim.config.base import (
    ScenarioError,
    as_config,
    merged,
    read_yaml,
    registry,
    resolve,
    validate,
)
from rcsim.config.heli import HeliScenario
from rcsim.config.robot import RobotScenario
from rcsim.paths import scenarios_dir

# The test beds' schemas by their `testbed:` tag (the MCMC studies, `testbed: mcmc`, are
# run by `rcsim sweep`: rcsim/study.py).
SCHEMAS = {"robot": RobotScenario, "heli": HeliScenario, "auropas": AuropasScenario}
Scenario = Annotated[RobotScenario | HeliScenario | AuropasScenario, Field(discriminator="testbed")]
_UNION = TypeAdapter(Scenario)

__all__ = [
    "SCHEMAS",
    "Scenario",
    "ScenarioError",
    "as_config",
    "load_scenario",
    "parse_scenario",
    "read_yaml",
    "registry",
    "resolve",
]


class _Union:
    """The union as `validate` takes a schema."""

    @staticmethod
    def model_validate_json(text: str):
        return _UNION.validate_json(text)


def parse_scenario(data: dict, source: str = "<scenario>") -> Scenario:
    """Validate a scenario mapping, then its physical checks."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario is a mapping, got {type(data).__name__}")
    testbed = data.get("testbed")
    if testbed in ("mcmc", "robot_mcmc"):
        raise ScenarioError(f"{source}: testbed: {testbed!r} is a study: run it with `rcsim sweep`")
    if testbed not in SCHEMAS:
        raise ScenarioError(
            f"{source}: testbed: unknown test bed {testbed!r} (known: {', '.join(SCHEMAS)}, mcmc)"
        )
    data = with_profile(data, source)
    if testbed == "auropas":
        data = with_layout(data, source)
    scenario = validate(_Union, data, source, skip=tuple(SCHEMAS))  # type: ignore[arg-type]
    scenario.check(source)
    return scenario


# Which profiles of scenarios/profiles/ a test bed reads, the later over the earlier
# (AuRoPaS runs the robot bed, and adds its rigs' own).
PROFILE_OF = {"robot": ("robot",), "auropas": ("robot", "auropas"), "heli": ("heli",)}
# The robot bed's planner sections: a profile's fills one only where its planner runs.
PLANNER_SECTIONS = ("random_walk", "mcmc")


def known_profiles() -> list[str]:
    return sorted(p.stem for p in (scenarios_dir() / "profiles").glob("*.yaml"))


def with_profile(data: dict, source: str) -> dict:
    """`realism: NAME` puts scenarios/profiles/<bed>_<NAME>.yaml beneath the scenario's own
    values (`ideal`: none, every imperfection at its ideal default)."""
    name = data.get("realism", "ideal")
    if name == "ideal" or not isinstance(name, str):
        return data  # a wrong type is the schema's to refuse
    beds = PROFILE_OF.get(data.get("testbed"), ())
    paths = [scenarios_dir() / "profiles" / f"{bed}_{name}.yaml" for bed in beds]
    if not beds or not all(p.is_file() for p in paths):
        raise ScenarioError(
            f"{source}: realism: no profile {name!r} for testbed {data.get('testbed')!r} "
            f"(known: ideal, {', '.join(known_profiles())})"
        )
    profile: dict = {}
    for path in paths:
        profile = merged(profile, yaml.safe_load(path.read_text()) or {})
    if "robot" in beds:  # a planner's section only where the scenario runs that planner
        planner = data.get("planner", SCHEMAS[data["testbed"]].model_fields["planner"].default)
        for section in PLANNER_SECTIONS:
            if section != planner and section not in data:
                profile.pop(section, None)
    return merged(profile, data)


def load_scenario(name_or_path: str | Path, overrides: dict | None = None) -> Scenario:
    """Load a scenario by registry name (`rcsim list`) or by path, with top-level overrides."""
    path, data = read_yaml(name_or_path, overrides)
    return parse_scenario(data, str(path))
