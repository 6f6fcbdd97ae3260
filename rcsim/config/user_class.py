"""A class of the user's in a role, at load time: the class a scenario's role names (the
robot bed's `planner` and `estimator`, the helicopter's `controller.user`, AuRoPaS'
`strategy`) imported and checked against the role's protocol, its `Config` made from the
params (rcsim/user_code.py builds and times it at run time).

    planner: {python: "my_pkg.planners:Greedy", params: {gain: 2.0}}
    planner: {python: "./my_planner.py:Greedy"}

A module path is imported from the working directory and the import path; a file path
resolves against the working directory. Nothing is copied into the project. The class is
checked against the role's protocol (controllers/common/roles.py: its methods and their
parameters); its `Config` (a dataclass, if it has one) takes `params`, type-checked. A
missing module, class or method, or a refused param, is a ScenarioError naming the field.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import json
import os
import sys
import typing
from dataclasses import dataclass
from pathlib import Path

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
