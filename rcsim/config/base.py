"""What every scenario and study file shares: the strict base, the loader, `extends:`.

Values are validated strictly, as JSON: an integer field refuses `true`, `"18"` and
`18.0`; a float refuses `inf` and `nan`; unknown keys are refused. Every message names
the field it is about.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from rcsim.paths import scenarios_dir

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
Seed = Annotated[int, Field(ge=0, lt=2**63)]  # numpy's generators take non-negative seeds


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the offending field."""


class Strict(BaseModel):
    """A section of a scenario or study: unknown keys, loose types, inf and nan refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class PhysicsConfig(Strict):
    timestep: PositiveFloat | None = None  # s; None keeps the model file's


class RecordingSection(Strict):
    # s between camera images logged to Rerun, "every" frame, or "off". 10 s keeps the
    # 80-min robot bed's recording near 80 MB; every frame of it at 10 Hz would be ~2 GB.
    image_period: PositiveFloat | Literal["every", "off"] = 10.0
    pose_period: PositiveFloat = 0.1  # s between pose and metric logs

    def image_every(self, fps: float) -> float | None:
        """The period (s) between logged images of a camera at `fps`; None: none logged."""
        if self.image_period == "off":
            return None
        return 1.0 / fps if self.image_period == "every" else self.image_period


class ScenarioBase(Strict):
    """The header every scenario has."""

    testbed: str
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")]
    description: str = ""
    seed: Seed = 0
    duration: PositiveFloat  # s

    def check(self, source: str) -> None:
        """Physical checks beyond types (rates, fits, poses); raise ScenarioError."""


def field_path(loc: tuple) -> str:
    """A pydantic error location as a reader writes it: `robots.start[2]`."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<root>"


def validate(schema: type[BaseModel], data: dict, source: str, skip: tuple[str, ...] = ()):
    """`data` as `schema`, strictly (JSON semantics), or a ScenarioError naming each field.

    `skip` drops location parts that add nothing for a reader (a union's tag).
    """
    try:
        text = json.dumps(data, allow_nan=True)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{source}: a value is not plain data ({e})") from None
    try:
        return schema.model_validate_json(text)
    except ValidationError as e:
        lines = [
            f"{field_path(tuple(p for p in err['loc'] if p not in skip))}: {err['msg']}"
            for err in e.errors()
        ]
        raise ScenarioError(f"{source}: " + "; ".join(lines)) from None


def merged(base: dict, over: dict) -> dict:
    """`over` on top of `base`, mappings merged key by key (lists and values replaced)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def read_yaml(
    name_or_path: str | Path, overrides: dict | None = None, _seen: tuple = ()
) -> tuple[Path, dict]:
    """A scenario or study file's mapping, with overrides (None values ignored; a mapping
    is merged into its section key by key).

    `extends: NAME` takes another scenario's mapping as the base, so a variant names only
    what it changes; its description is its own (empty unless it says one).
    """
    path = resolve(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: not valid YAML: {e}") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot be read: {e.strerror}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a mapping, got {type(data).__name__}")
    if "extends" in data:
        parent = data.pop("extends")
        if not isinstance(parent, str) or resolve(parent) in (*_seen, path):
            raise ScenarioError(f"{path}: extends: {parent!r} is not a scenario to extend")
        _, base = read_yaml(parent, None, (*_seen, path))
        base.pop("description", None)
        data = merged(base, data)
    if overrides:
        data = merged(data, {k: v for k, v in overrides.items() if v is not None})
    return path, data


def looks_like_path(name_or_path: str | Path) -> bool:
    """A path names a file (a separator or a YAML suffix); anything else is a name."""
    s = str(name_or_path)
    return os.sep in s or "/" in s or s.endswith((".yaml", ".yml"))


def resolve(name_or_path: str | Path) -> Path:
    """A path against the working directory (it must exist), or a shipped name."""
    if looks_like_path(name_or_path):
        p = Path(name_or_path).expanduser()
        if not p.is_file():
            raise ScenarioError(f"no scenario file {str(name_or_path)!r}")
        return p.resolve()
    candidate = scenarios_dir() / f"{name_or_path}.yaml"
    if candidate.is_file():
        return candidate
    raise ScenarioError(
        f"no scenario {str(name_or_path)!r}: not a file, and not one of {registry()}"
    )


def registry() -> list[str]:
    """Names of the shipped scenarios and studies."""
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def as_config(section: BaseModel, cls: type, exclude: tuple[str, ...] = ()):
    """A controller's or device's config dataclass filled by name from the scenario
    section of the same field names (the scenario is the one source of the values)."""
    return cls(**section.model_dump(exclude=set(exclude)))


class UserClass(Strict):
    """A role filled by a class of the user's (rcsim/user_code.py): `python:
    "module:Class"` or `"./file.py:Class"`, and the params its `Config` takes."""

    python: Annotated[str, Field(min_length=3)]
    params: dict = {}


class RemoteLink(Strict):
    """A role's controller in its own process (rcsim/remote.py): the Zenoh locator its
    `rcsim controller serve` listens on, its key, the clock, the wait for a reply."""

    connect: str  # tcp/<host>:<port>
    key: Annotated[str, Field(pattern=r"^[A-Za-z0-9_\-]+(/[A-Za-z0-9_\-]+)*$")] | None = None
    # lockstep: the simulated clock waits for every reply (deterministic with a modelled
    # compute time). realtime: the run is paced at 1x wall clock and a call's compute
    # time is its round trip as it came (the controller's own latency and jitter; not
    # reproducible run to run), the dress rehearsal of a hardware day
    clock: Literal["lockstep", "realtime"] = "lockstep"
    timeout_s: PositiveFloat = 10.0  # s of wall time for a reply; then the run fails

    @field_validator("connect")
    @classmethod
    def _locator(cls, v: str) -> str:
        from rcsim.remote import endpoint_ok

        if not endpoint_ok(v):
            raise ValueError(f"{v!r} is no Zenoh locator: write tcp/<host>:<port>")
        return v


class RoleTime(Strict):
    """A role's compute time a call on the lab's PC: a lognormal of this mean and standard
    deviation (ms); a zero mean is no time."""

    mean_ms: NonNegFloat
    std_ms: NonNegFloat = 0.0


class LabTimes(Strict):
    """The lab PCs' compute time per role (`compute: {model: lab}`), each from a stated
    source or a stated guess: docs/controllers.md, "A controller's time"."""

    # The robot bed's planner, in C++ on an i5-2400 (§4.5.1): one MCMC step a robot and
    # the clearance checks, no figure given: ~1 ms, a guess.
    planner: RoleTime = RoleTime(mean_ms=1.0, std_ms=0.5)
    # The robots' association and EKF, C++, a camera frame: well under a ms, a guess (the
    # blob detection's time is the camera's latency, camera.latency_s).
    estimator: RoleTime = RoleTime(mean_ms=0.5, std_ms=0.25)
    # AuRoPaS' strategy (an SLP step, an RLP target) on the i5-760 (§5.3.1): a guess.
    patrol: RoleTime = RoleTime(mean_ms=1.0, std_ms=0.5)
    # The pan-tilt MPC (5.5): "on average, 11 ms are required to solve" (§5.3.2); the
    # spread is a guess.
    ptz_mpc: RoleTime = RoleTime(mean_ms=11.0, std_ms=3.0)
    # The helicopter's LTI MPC at N = 18 on Coaga's i5-760: Fig. 6.7 shows a few ms there
    # (18 ms at N = 110, §6.5.4): 3 ± 1.5 ms, a guess between.
    flight_controller: RoleTime = RoleTime(mean_ms=3.0, std_ms=1.5)


class ComputeSection(Strict):
    """How long a controller's call takes in the simulated world (rcsim/devices/lab_pc.py):
    `ideal` no time (the clean bed), `lab` the lab PC's per-role times (`lab`, seeded),
    `measured` this machine's wall time of the call × `speed_ratio` (not reproducible run
    to run). A result takes effect at its consumer's first frame after request + compute
    time; `failsafe_periods` periods without a fresh one fire the bed's failsafe."""

    model: Literal["ideal", "lab", "measured"] = "ideal"
    # Lab-PC seconds per second of this machine's wall time: single-thread scores of an
    # i5-760 (2010) against a current server core are ~1 : 2–3; 2.5, a stated estimate.
    speed_ratio: PositiveFloat = 2.5
    failsafe_periods: Annotated[int, Field(ge=1, le=1000)] = 3
    lab: LabTimes = LabTimes()
