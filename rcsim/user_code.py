"""Controllers from outside the project: a scenario's role names a class, checked at load,
timed at run time (issue "bring your own controller").

In a scenario, a role a bed calls (the robot bed's `planner` and `estimator`, the
helicopter's `controller.python`, AuRoPaS' `strategy`) may name a class by import path
or by file, with its parameters:

    planner: {python: "my_pkg.planners:Greedy", params: {gain: 2.0}}
    planner: {python: "./my_planner.py:Greedy"}

A module path is imported from the working directory and the import path; a file path
resolves against the working directory. Nothing is copied into the project. At load time
the class is imported and checked against the role's protocol (controllers/common/
roles.py: its methods and their parameters); its `Config` (a dataclass, if it has one)
takes `params`, type-checked. The class is built as `Class(config, context)`, the
context holding what the role may know of the bed (controllers/common/roles.py).

At run time every call is timed against the role's period; a call that takes longer is a
deadline miss, counted in the summary and logged in the recording. An exception in the
user's code ends the run as failed with the user's traceback in `error`.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import json
import os
import sys
import time
import traceback
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, TypeAdapter, ValidationError

from controllers.common import roles
from rcsim.config.base import ScenarioError, UserClass, field_path


@dataclass(frozen=True)
class Role:
    """A role a bed calls: its protocol, the methods timed, what its period is called."""

    name: str
    protocol: type
    methods: tuple[str, ...]  # timed against the period
    period_of: str  # what sets the period, for the report


ROLES = {
    "planner": Role("planner", roles.GroupPlanner, ("plan",), "navigation.T_nav"),
    "estimator": Role("estimator", roles.PoseEstimator, ("predict", "update"), "camera.fps"),
    "flight_controller": Role("flight_controller", roles.FlightControl, ("step",), "vicon.rate"),
    "patrol": Role("patrol", roles.PatrolStrategy, ("references",), "encoder.period"),
}


class UserCodeError(RuntimeError):
    """An exception raised inside a user's controller: its traceback is the message."""


def _import(spec: str, where: str):
    """The class `spec` (`module:Class` or `path.py:Class`) names."""
    if spec.count(":") != 1:
        raise ScenarioError(f"{where}: {spec!r} must be 'module:Class' or 'file.py:Class'")
    target, name = spec.split(":")
    if is_file_spec(target):
        path = Path(target).expanduser().resolve()
        if not path.is_file():
            raise ScenarioError(f"{where}: no file {target!r} (from {os.getcwd()})")
        mod_name = f"rcsim_user_{path.stem}_{abs(hash(str(path))) % 10**8}"
        module = sys.modules.get(mod_name)
        if module is None:
            loader_spec = importlib.util.spec_from_file_location(mod_name, path)
            module = importlib.util.module_from_spec(loader_spec)
            sys.modules[mod_name] = module
            try:
                loader_spec.loader.exec_module(module)
            except Exception as e:
                del sys.modules[mod_name]
                raise ScenarioError(
                    f"{where}: importing {target} failed: {type(e).__name__}: {e}"
                ) from None
    else:
        if os.getcwd() not in sys.path:
            sys.path.insert(0, os.getcwd())
        try:
            module = importlib.import_module(target)
        except ModuleNotFoundError as e:
            raise ScenarioError(f"{where}: no module {e.name!r} (importing {target!r})") from None
        except Exception as e:
            raise ScenarioError(
                f"{where}: importing {target} failed: {type(e).__name__}: {e}"
            ) from None
    cls = getattr(module, name, None)
    if cls is None or not inspect.isclass(cls):
        raise ScenarioError(f"{where}: {target} has no class {name!r}")
    return cls


def is_file_spec(target: str) -> bool:
    return target.endswith(".py") or os.sep in target or "/" in target


def absolute_user_paths(data):
    """`data` with every `python: ./file.py:Class` made absolute against the working
    directory, so a sweep's workers (other processes, Ray) find the same file."""
    if isinstance(data, dict):
        out = {k: absolute_user_paths(v) for k, v in data.items()}
        spec = out.get("python")
        if isinstance(spec, str) and spec.count(":") == 1 and is_file_spec(spec.split(":")[0]):
            target, name = spec.split(":")
            out["python"] = f"{Path(target).expanduser().resolve()}:{name}"
        return out
    if isinstance(data, list):
        return [absolute_user_paths(v) for v in data]
    return data


def _positional(fn) -> list[str]:
    return [
        p.name
        for p in inspect.signature(fn).parameters.values()
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "self"
    ]


def check_interface(cls, role: Role, where: str) -> None:
    """The class offers every method and attribute of the role's protocol, each method
    taking at least the protocol's parameters (more only with defaults)."""
    proto = role.protocol
    for name, member in vars(proto).items():
        if name.startswith("_") or (not callable(member) and not isinstance(member, property)):
            continue
        mine = getattr(cls, name, None)
        if mine is None:
            raise ScenarioError(
                f"{where}: {cls.__name__} has no method {name}() of the role "
                f"{role.name} ({proto.__name__}.{name}{inspect.signature(member)})"
            )
        if isinstance(member, property):
            continue
        want, have = _positional(member), _positional(mine)
        required = [
            p.name
            for p in inspect.signature(mine).parameters.values()
            if p.default is p.empty
            and p.name != "self"
            and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
        ]
        varargs = any(
            p.kind == p.VAR_POSITIONAL for p in inspect.signature(mine).parameters.values()
        )
        if (len(have) < len(want) and not varargs) or len(required) > len(want):
            raise ScenarioError(
                f"{where}: {cls.__name__}.{name}{inspect.signature(mine)} does not match the "
                f"role {role.name}: {proto.__name__}.{name}{inspect.signature(member)}"
            )


def check_attributes(obj, role: Role, where: str) -> None:
    """The built object has the role's attributes (`kind`, `poses`, …)."""
    for name in getattr(role.protocol, "__annotations__", {}):
        if not hasattr(obj, name):
            raise ScenarioError(
                f"{where}: {type(obj).__name__} has no attribute {name!r} of the role "
                f"{role.name} ({role.protocol.__name__})"
            )


def make_config(cls, params: dict, where: str):
    """The class' `Config` filled from `params`, type-checked; `params` as given without one."""
    config_cls = getattr(cls, "Config", None)
    if config_cls is None:
        if params:
            raise ScenarioError(
                f"{where}.params: {cls.__name__} takes no params (it has no Config), got "
                f"{sorted(params)}"
            )
        return None
    try:
        if dataclasses.is_dataclass(config_cls):
            unknown = set(params) - {f.name for f in dataclasses.fields(config_cls)}
            if unknown:
                raise ScenarioError(f"{where}.params.{sorted(unknown)[0]}: not a field of Config")
            hints = typing.get_type_hints(config_cls)
            values = {}
            for name, value in params.items():
                try:
                    # As JSON, strictly, like every scenario value: arrays make tuples,
                    # "18" or true is no number.
                    values[name] = TypeAdapter(hints[name]).validate_json(
                        json.dumps(value), strict=True
                    )
                except ValidationError as e:
                    err = e.errors()[0]
                    loc = field_path((name, *err["loc"]))
                    raise ScenarioError(f"{where}.params.{loc}: {err['msg']}") from None
            return config_cls(**values)
        if isinstance(config_cls, type) and issubclass(config_cls, BaseModel):
            return config_cls.model_validate(params, strict=True)
        return config_cls(**params)
    except ValidationError as e:
        err = e.errors()[0]
        raise ScenarioError(f"{where}.params.{field_path(err['loc'])}: {err['msg']}") from None
    except TypeError as e:
        raise ScenarioError(f"{where}.params: {e}") from None


def check_user_classes(source: str, roles: list[tuple[object, str, str]]) -> None:
    """Import and check every (value, role, field) whose value names a user's class, at
    load time: a missing module, class or method, or a refused param, is an error naming
    the field."""
    for value, role, where in roles:
        if isinstance(value, UserClass):
            load(value, role, f"{source}: {where}")


def load(spec: UserClass, role_name: str, where: str):
    """Import, check and configure a role's class: (class, config). Raises ScenarioError
    naming `where` for a missing module, class, method or a refused param."""
    role = ROLES[role_name]
    cls = _import(spec.python, f"{where}.python")
    check_interface(cls, role, f"{where}.python")
    return cls, make_config(cls, spec.params, where)


@dataclass
class CallTimes:
    """Compute time of a role's calls against its period (ms)."""

    role: str
    cls: str
    deadline_ms: float
    name: str | None = None  # which one, where a bed has several in the role
    calls: int = 0
    misses: int = 0
    times: list[float] = field(default_factory=list)  # ms of every call

    def report(self) -> dict:
        t = np.array(self.times) if self.times else np.zeros(1)
        return {
            "role": self.role,
            **({"name": self.name} if self.name else {}),
            "class": self.cls,
            "deadline_ms": round(self.deadline_ms, 3),
            "calls": self.calls,
            "deadline_misses": self.misses,
            "mean_ms": round(float(t.mean()), 4) if self.calls else None,
            "p99_ms": round(float(np.percentile(t, 99)), 4) if self.calls else None,
            "max_ms": round(float(t.max()), 4),
        }


# Compute times buffered per call and sent as a column: row by row, the shipped EKF's
# 60 calls a second would cost more to record than to run.
FLUSH_EVERY = 500


class Timed:
    """A role's object with its timed methods measured and its exceptions made readable:
    every other attribute passes through."""

    def __init__(self, obj: Any, role_name: str, period: float, name: str | None = None):
        role = ROLES[role_name]
        object.__setattr__(self, "_obj", obj)
        cls = getattr(obj, "served_class", None)  # a controller in its own process
        cls = f"remote {cls}" if cls else type(obj).__qualname__
        object.__setattr__(self, "times", CallTimes(role_name, cls, 1e3 * period, name))
        object.__setattr__(self, "_rec", None)
        object.__setattr__(self, "_pending", ([], []))  # sim times, ms not yet sent
        object.__setattr__(self, "last_s", 0.0)  # wall time of the last timed call, s
        for name in role.methods:
            object.__setattr__(self, name, self._wrap(getattr(obj, name), name))

    def record(self, recorder, clock) -> None:
        """Log every call's compute time, and each deadline miss, at the sim time `clock()`."""
        import rerun as rr

        object.__setattr__(self, "_rec", (recorder, clock))
        name = f"{self.times.cls} compute (ms)"  # the series named, with its unit
        recorder.log(f"{self.entity}/compute_ms", rr.SeriesLines(names=[name]), static=True)

    def _wrap(self, fn, name: str):
        times = self.times
        cls = type(self._obj).__qualname__

        def call(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                out = fn(*args, **kwargs)
            except Exception as e:
                tb = traceback.format_exception(type(e), e, e.__traceback__)
                raise UserCodeError(
                    f"{cls}.{name} raised {type(e).__name__}: {e}\n" + "".join(tb[1:])
                ) from None
            wall = time.perf_counter() - t0
            object.__setattr__(self, "last_s", wall)
            ms = 1e3 * wall
            times.calls += 1
            times.times.append(ms)
            if ms > times.deadline_ms:
                times.misses += 1
            if self._rec is not None:
                self._log(ms, name)
            return out

        return call

    def _log(self, ms: float, method: str) -> None:
        import rerun as rr

        rec, clock = self._rec
        times = self.times
        at, values = self._pending
        at.append(clock())
        values.append(ms)
        if len(at) >= FLUSH_EVERY:
            self.flush()
        if ms > times.deadline_ms:
            rec.set_time(at[-1] if at else clock())
            rec.log(
                f"{self.entity}/deadline",
                rr.TextLog(
                    f"{times.cls}.{method}: {ms:.1f} ms > {times.deadline_ms:.1f} ms "
                    f"(miss {times.misses})",
                    level="WARN",
                ),
            )

    @property
    def entity(self) -> str:
        t = self.times
        return f"controllers/{t.role}" + (f"/{t.name}" if t.name else "")

    def flush(self) -> None:
        """Send the buffered compute times as one column (the bed calls it at the end)."""
        import rerun as rr

        from rcsim.record import TIMELINE

        at, values = self._pending
        if self._rec is None or not at or self._rec[0]._closed:
            return
        self._rec[0].rec.send_columns(
            f"{self.entity}/compute_ms",
            indexes=[rr.TimeColumn(TIMELINE, duration=np.array(at))],
            columns=rr.Scalars.columns(scalars=np.array(values)),
        )
        at.clear()
        values.clear()

    def __getattr__(self, name: str):
        return getattr(self._obj, name)

    def __setattr__(self, name: str, value) -> None:
        setattr(self._obj, name, value)


def build(
    spec: UserClass,
    role_name: str,
    where: str,
    context,
    period: float,
    name: str | None = None,
    link=None,
) -> Timed:
    """The object for a role (shipped or the user's), built with its config and the role's
    context, timed; `name` tells apart several in one role (a formation's helicopters);
    `link` (a RemoteLink): the class runs in its own process (rcsim/remote_client.py),
    built there from the same params and context."""
    if link is not None:
        from rcsim.remote import LinkError
        from rcsim.remote_client import RemoteController

        try:
            obj = RemoteController(link, role_name, spec.params, context, f"remote.{role_name}")
        except LinkError as e:
            raise UserCodeError(str(e)) from None
        check_attributes(obj, ROLES[role_name], f"remote.{role_name}")
        return Timed(obj, role_name, period, name)
    cls, config = load(spec, role_name, where)
    try:
        obj = cls(config, context)
    except Exception as e:
        tb = traceback.format_exception(type(e), e, e.__traceback__)
        raise UserCodeError(
            f"{cls.__qualname__}(config, context) raised {type(e).__name__}: {e}\n"
            + "".join(tb[1:])
        ) from None
    check_attributes(obj, ROLES[role_name], f"{where}.python")
    return Timed(obj, role_name, period, name)
