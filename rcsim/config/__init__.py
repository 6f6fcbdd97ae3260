"""Scenario files (YAML) parsed into typed, validated configuration.

Every field has the thesis' value as its default; a file overrides what it names. One
strict base (`base.py`); each test bed's schema and its physical checks in its own module;
a scenario is the union of the beds' schemas, told apart by `testbed:`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import Field, TypeAdapter

from rcsim.config.auropas import AuropasScenario
from rcsim.config.base import (
    ScenarioError,
    as_config,
    read_yaml,
    registry,
    resolve,
    validate,
)
from rcsim.config.heli import HeliScenario
from rcsim.config.robot import RobotScenario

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
    scenario = validate(_Union, data, source, skip=tuple(SCHEMAS))  # type: ignore[arg-type]
    scenario.check(source)
    return scenario


def load_scenario(name_or_path: str | Path, overrides: dict | None = None) -> Scenario:
    """Load a scenario by registry name (`rcsim list`) or by path, with top-level overrides."""
    path, data = read_yaml(name_or_path, overrides)
    return parse_scenario(data, str(path))
