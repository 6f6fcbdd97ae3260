"""Study files for the MCMC numerical studies (thesis Ch. 3–4): settings × runs.

A study names a domain, a field, a sensor, a sampler and a mission, and lists settings:
each setting overrides fields of the base (`sampler.r_d: 0`, `sampler.bias: {...}`) and
is run `runs` times. Values default to the AUV case study of §3.4.1.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError

from controllers.mcmc.domains import Disc, Domain, Polygon, Rectangle
from controllers.mcmc.engine import Mission
from controllers.mcmc.fields import ExponentialSources, GaussianSources
from controllers.mcmc.samplers import HeadingBias, MCMCParams, Sampler, SpeedProposal
from rcsim.config.base import ScenarioError, Seed, Strict, field_path, read_yaml, validate

Pos = Annotated[float, Field(gt=0)]
Weight = Annotated[float, Field(gt=0, le=1)]  # a source's peak concentration, C ∈ [0, 1]
Bins = Annotated[int, Field(ge=2, le=1000)]


class DomainSpec(Strict):
    kind: Literal["disc", "rectangle", "polygon"] = "disc"
    radius: Pos = 1000.0  # m, §3.4.1
    bounds: tuple[float, float, float, float] | None = None  # rectangle
    border: bool = False  # rectangle: turn before an edge, as on the disc (docs/mcmc.md)
    vertices: list[tuple[float, float]] | None = None  # polygon

    def build(self) -> Domain:
        if self.kind == "disc":
            return Disc(self.radius)
        if self.kind == "rectangle":
            if self.bounds is None:
                raise ValueError("domain.bounds: a rectangle needs (xmin, xmax, ymin, ymax)")
            try:
                return Rectangle(*self.bounds, border=self.border)
            except ValueError:
                raise ValueError(
                    f"domain.bounds: {self.bounds} (xmin, xmax, ymin, ymax) is an empty "
                    "rectangle: xmax > xmin and ymax > ymin"
                ) from None
        if not self.vertices:
            raise ValueError("domain.vertices: a polygon needs its vertices")
        try:
            return Polygon(tuple(self.vertices))
        except ValueError as e:
            raise ValueError(f"domain.vertices: {e}") from None


class FieldSpec(Strict):
    kind: Literal["gaussian", "exponential"] = "gaussian"
    weights: Annotated[list[Weight], Field(min_length=1)] = [0.3, 0.7, 0.9]  # (3.38)
    m: Pos = 0.001  # gaussian rate (3.38)
    rates: list[Pos] | None = None  # exponential, per source (4.45)
    sources: Literal["random"] | list[tuple[float, float]] = "random"  # uniform on X per run


class SpeedSpec(Strict):
    v_min: Pos = 0.2  # m/s, §4.1
    sigma: Pos = 0.05
    accept: Annotated[float, Field(gt=0, le=1)] = 0.9


class BiasSpec(Strict):
    sigma_deg: Pos = 45.0  # §4.2.2
    d1: Annotated[float, Field(gt=0, le=1)] = 0.98
    d2: Pos = 35.0
    eps: Annotated[float, Field(gt=0, lt=1)] = 2e-16


class VirtualSpec(Strict):
    """Virtual MCMC (Alg. 4.3), §4.3.4 values."""

    bases: Annotated[int, Field(ge=1)] = 2052  # Gaussian bases on a grid over X (+1 constant)
    sigma_b: Pos = 25.0  # m
    sigma_z: Pos = 0.5
    sigma_eta: Pos = 0.05
    e_conf: Annotated[float, Field(ge=0)] = 0.004
    l_max: Annotated[int, Field(ge=1)] = 50
    # The regression: tiles of this side, each holding the bases within `margin` of it
    # (controllers/mcmc/local_regression.py); `exact` runs the dense reference instead.
    tile: Pos = 200.0  # m
    margin: Pos = 100.0  # m, 4 σ_b
    exact: bool = False


class SamplerSpec(Strict):
    speed: Pos = 1.5  # v̄ (v_max with variable velocity), m/s
    period: Pos = 20.0  # T, s
    r_d: Annotated[float, Field(ge=0)] = 3.0  # m
    g1: Annotated[float, Field(ge=0)] = 300.0
    g2: float = 0.15
    delta: Pos = 0.0101
    variable_speed: SpeedSpec | None = None  # Alg. 4.1 (VV)
    bias: BiasSpec | None = None  # Alg. 4.2 (NH)
    share_best: bool = False  # Alg. 4.4
    virtual: VirtualSpec | None = None  # Alg. 4.3 (VMCMC), one regression per group


class SettingSpec(Strict):
    name: str
    sampler: dict = {}
    field: dict = {}
    vehicles: Annotated[int, Field(ge=1)] | None = None
    mission_time_h: Pos | None = None
    sensor_sigma: Annotated[float, Field(ge=0)] | None = None


class StudySpec(Strict):
    testbed: Literal["mcmc"]
    name: str
    description: str = ""
    seed: Seed = 0
    runs: Annotated[int, Field(ge=1)] = 500
    vehicles: Annotated[int, Field(ge=1)] = 5
    mission_time_h: Pos = 5000.0
    checkpoints_h: list[Pos] = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000]
    bins: Bins | tuple[Bins, Bins] = 100  # a side, or (bx, by) as Fig. 4.14's 24 × 17
    xi: Annotated[float, Field(gt=0, le=1)] = 0.9
    # Keep every run's histogram at every checkpoint, for the TVD to the mean distribution
    # over time (Fig. 3.11's red lines); otherwise runs keep their final histogram only.
    tvd_to_mean: bool = False
    sensor_sigma: Annotated[float, Field(ge=0)] = 0.05  # σ_sens, §3.4.1
    domain: DomainSpec = DomainSpec()
    field: FieldSpec = FieldSpec()
    sampler: SamplerSpec = SamplerSpec()
    settings: list[SettingSpec] = [SettingSpec(name="base")]


class Setting:
    """One resolved setting: what a worker needs to compute any of its runs."""

    def __init__(self, study: StudySpec, spec: SettingSpec):
        self.name = spec.name
        self.study = study
        try:
            self.sampler_spec = SamplerSpec.model_validate_json(
                json.dumps({**study.sampler.model_dump(mode="json"), **spec.sampler})
            )
            self.field_spec = FieldSpec.model_validate_json(
                json.dumps({**study.field.model_dump(mode="json"), **spec.field})
            )
        except ValidationError as e:
            err = e.errors()[0]
            raise ScenarioError(
                f"settings[{spec.name}]: {field_path(err['loc'])}: {err['msg']}"
            ) from None
        self.vehicles = spec.vehicles or study.vehicles
        self.sensor_sigma = study.sensor_sigma if spec.sensor_sigma is None else spec.sensor_sigma
        hours = spec.mission_time_h or study.mission_time_h
        self.steps = round(hours * 3600.0 / self.sampler_spec.period)
        where = f"settings[{spec.name}]"
        if self.steps < 1:
            what = "mission_time_h" if spec.mission_time_h else "mission_time_h (the study's)"
            raise ScenarioError(
                f"{where}: {what}: {hours} h is {hours * 3600.0 / self.sampler_spec.period:.3g} "
                f"steps of T = {self.sampler_spec.period} s: a mission needs at least one step"
            )
        cps = [
            round(h * 3600.0 / self.sampler_spec.period) for h in study.checkpoints_h if h <= hours
        ]
        self.checkpoints = np.unique(
            np.clip(np.array(cps + [self.steps], dtype=np.int64), 1, self.steps)
        )
        try:
            self.domain = study.domain.build()
        except ValueError as e:  # the message names the field
            raise ScenarioError(f"{e}") from None
        self._check_field(where)
        s = self.sampler_spec
        try:
            params = MCMCParams(s.speed, s.period, s.r_d, s.g1, s.g2, s.delta)
            speed = (
                SpeedProposal(
                    s.variable_speed.v_min, s.variable_speed.sigma, s.variable_speed.accept
                )
                if s.variable_speed
                else None
            )
            bias = (
                HeadingBias(np.deg2rad(s.bias.sigma_deg), s.bias.d1, s.bias.d2, s.bias.eps)
                if s.bias
                else None
            )
            self.sampler = Sampler(self.domain, params, speed, bias, s.share_best)
        except ValueError as e:
            raise ScenarioError(f"settings[{spec.name}]: sampler: {e}") from None

    def _check_field(self, where: str) -> None:
        """Sources that match the weights (and rates), inside X, and a maximiser inside X:
        otherwise every run's κ would mean nothing (a target no vehicle may reach)."""
        f = self.field_spec
        n = len(f.weights)
        if f.kind == "exponential":
            if f.rates is None:
                raise ScenarioError(f"{where}: field.rates: an exponential field needs a rate "
                                    f"per source ({n} weights)")  # fmt: skip
            if len(f.rates) != n:
                raise ScenarioError(f"{where}: field.rates: {len(f.rates)} rates for {n} weights")
        if f.sources == "random":
            return
        pos = np.asarray(f.sources, dtype=float)
        if len(pos) != n:
            raise ScenarioError(f"{where}: field.sources: {len(pos)} sources for {n} weights")
        outside = np.flatnonzero(~self.domain.contains(pos))
        if len(outside):
            i = int(outside[0])
            raise ScenarioError(
                f"{where}: field.sources[{i}]: {tuple(pos[i].tolist())} lies outside the domain "
                f"(bounds {tuple(round(b, 3) for b in self.domain.bounds)})"
            )
        top = np.asarray(self.field_of_run(np.random.default_rng(0)).maximiser())
        if not self.domain.contains(top[None])[0]:
            raise ScenarioError(
                f"{where}: field: the field's maximum {tuple(np.round(top, 3).tolist())} "
                "lies outside the domain"
            )

    def mission(self, seed: int) -> Mission:
        """The engines' run settings of this setting."""
        st = self.study
        return Mission(
            self.vehicles, self.steps, seed, self.sensor_sigma, st.bins, self.checkpoints
        )

    def field_of_run(self, rg: np.random.Generator):
        f = self.field_spec
        w = np.asarray(f.weights, dtype=float)
        pos = (
            self.domain.sample(rg, len(w))
            if f.sources == "random"
            else np.asarray(f.sources, dtype=float)
        )
        if len(pos) != len(w):
            raise ValueError(f"field: {len(pos)} sources for {len(w)} weights")
        if f.kind == "gaussian":
            return GaussianSources(pos, w, f.m)
        return ExponentialSources(pos, w, np.asarray(f.rates, dtype=float))


def load_study(name_or_path: str | Path, overrides: dict | None = None) -> StudySpec:
    path, data = read_yaml(name_or_path, overrides)
    study = validate(StudySpec, data, str(path))
    names = [s.name for s in study.settings]
    if len(set(names)) != len(names):
        raise ScenarioError(f"{path}: settings: names must be unique, got {names}")
    for spec in study.settings:
        Setting(study, spec)  # refuse impossible settings before any run starts
    return study
