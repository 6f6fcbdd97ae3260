"""The test beds, and the registry from a scenario's `testbed:` to its schema and bed.

`rcsim run/list/show`, the sweeps and the tests reach every bed through `BEDS`; a new
bed adds its schema (rcsim/config/) and one entry here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from rcsim.config import SCHEMAS


@dataclass(frozen=True)
class BedEntry:
    """A test bed: its scenario schema, and where its bed class lives (imported when a
    scenario of it runs, so listing scenarios needs no MuJoCo)."""

    testbed: str
    schema: type
    bed: str  # "module:Class"

    def build(self, scenario, recorder=None):
        module, cls = self.bed.split(":")
        return getattr(importlib.import_module(module), cls)(scenario, recorder)


BEDS = {
    "robot": BedEntry("robot", SCHEMAS["robot"], "rcsim.beds:build_robot"),  # §4.5
    "heli": BedEntry("heli", SCHEMAS["heli"], "rcsim.beds:build_heli"),  # RCopterX, Ch. 6
    "auropas": BedEntry(
        "auropas", SCHEMAS["auropas"], "rcsim.beds.auropas.bed:AuropasBed"
    ),  # Ch. 5
}


def build_robot(scenario, recorder=None):
    """The random walk of Fig. 4.12, or a search of a field: Algorithm 3.1 on the robots
    (§4.5.3), a user's planner, or the walk with a field to measure."""
    if scenario.planner != "random_walk" or scenario.field is not None:
        from rcsim.beds.robot.field import FieldBed

        return FieldBed(scenario, recorder)
    from rcsim.beds.robot.bed import RobotBed

    return RobotBed(scenario, recorder)


def build_heli(scenario, recorder=None):
    """One flight, or the horizon study when the scenario has a `sweep` section."""
    from rcsim.beds.heli.bed import HeliBed
    from rcsim.beds.heli.horizon import HeliHorizonSweep

    return (HeliHorizonSweep if scenario.sweep else HeliBed)(scenario, recorder)


def build_bed(scenario, recorder=None):
    """The bed a scenario names, built (scene compiled, controllers made)."""
    return BEDS[scenario.testbed].build(scenario, recorder)
