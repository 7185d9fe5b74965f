"""Scenarios as data: a TOML file names the field, the robot, the controllers and their
parameters, the noise, the duration, the clock and the metric radius, with the same names as the
code. Files are validated on load: an unknown key or a wrong type fails naming the key.

Built-in scenarios ship as TOML files in ``sourceseek/scenarios/``; anywhere a scenario is asked
for, a built-in name or a path to a file will do.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from .controllers import REGISTRY, Controller, controller_class
from .errors import ParameterError, ScenarioError, UnknownNameError
from .fields import Field as ScalarField
from .fields import QuadraticField
from .metrics import DEFAULT_RADIUS
from .results import RunResult
from .robots import Unicycle
from .sensors import MeasurementNoise
from .sim import simulate


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class QuadraticFieldConfig(_Strict):
    """``[field]`` with ``type = "quadratic"``: see :class:`sourceseek.fields.QuadraticField`."""

    type: Literal["quadratic"] = "quadratic"
    peak: float = 10.0
    center: tuple[float, float] = (1.0, 1.0)
    curvature: tuple[float, float] | tuple[tuple[float, float], tuple[float, float]] = (1.0, 3.0)

    def build(self) -> ScalarField:
        return QuadraticField(self.peak, self.center, self.curvature)


class UnicycleConfig(_Strict):
    """``[robot]`` with ``type = "unicycle"``: an ideal unicycle."""

    type: Literal["unicycle"] = "unicycle"
    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    sensor_offset: float = Field(0.0, description="sensor ahead of the axle centre, m")

    def build(self) -> Unicycle:
        return Unicycle(self.start, self.heading, self.sensor_offset)


class NoiseConfig(_Strict):
    """``[noise]``: additive Gaussian measurement noise and dropouts."""

    std: float = Field(0.0, ge=0)
    dropout_probability: float = Field(0.0, ge=0, lt=1)

    def build(self) -> MeasurementNoise:
        return MeasurementNoise(self.std, self.dropout_probability)


class Scenario(_Strict):
    """A complete, runnable scenario."""

    name: str
    description: str = ""
    duration: float = Field(gt=0, description="run length, s")
    clock: Literal["continuous", "sampled"] = "continuous"
    plant_step: float = Field(1e-3, gt=0, le=1e-2, description="largest plant step, s")
    metric_radius: float = Field(DEFAULT_RADIUS, gt=0, description="radius of 'at the source', m")
    seed: int = 0
    field: QuadraticFieldConfig
    robot: UnicycleConfig
    noise: NoiseConfig = NoiseConfig()
    controllers: dict[str, dict[str, Any]] = Field(min_length=1)

    @field_validator("controllers")
    @classmethod
    def _known_and_valid(cls, value: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        resolved = {}
        for name, params in value.items():
            if name not in REGISTRY:
                raise ValueError(f"unknown controller {name!r}; known: {', '.join(REGISTRY)}")
            try:
                model = controller_class(name).Params.build(f"controllers.{name}", **params)
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
            resolved[name] = model.model_dump()
        return resolved

    def make_controller(self, name: str) -> Controller:
        """The controller ``name`` with this scenario's parameters (or its defaults)."""
        cls = controller_class(name)
        return cls(**self.controllers.get(name, {}))

    def to_toml(self) -> str:
        """The resolved scenario (every parameter explicit) as TOML that loads back as is."""
        data = self.model_dump(mode="json")
        return tomli_w.dumps(data)


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with sourceseek."""
    folder = resources.files("sourceseek") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _format_validation(exc: ValidationError, source: str) -> str:
    lines = [f"scenario {source} is invalid:"]
    for err in exc.errors():
        key = ".".join(str(x) for x in err["loc"])
        if err["type"] == "extra_forbidden":
            lines.append(f"  unknown key {key!r} (check its spelling against "
                         "`sourceseek show paper-sim`)")
        elif err["type"] == "missing":
            lines.append(f"  missing key {key!r}")
        else:
            got = err.get("input")
            msg = err["msg"].removeprefix("Value error, ")
            lines.append(f"  {key}: {msg} (got {got!r})")
    return "\n".join(lines)


def parse_scenario(data: dict[str, Any], source: str = "<data>") -> Scenario:
    """Validate a scenario given as a dict (e.g. parsed TOML)."""
    try:
        return Scenario(**data)
    except ValidationError as exc:
        raise ScenarioError(_format_validation(exc, source)) from None


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name, or a scenario file by path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(f"scenario file {str(path)!r} does not exist; built-in "
                                f"scenarios: {', '.join(builtin_names())}")
        text, source = path.read_text(), str(path)
    else:
        name = str(name_or_path)
        if name not in builtin_names():
            raise UnknownNameError("scenario", name, builtin_names())
        text = (resources.files("sourceseek") / "scenarios" / f"{name}.toml").read_text()
        source = name
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario {source} is not valid TOML: {exc}") from None
    return parse_scenario(data, source)


def run_scenario(scenario: Scenario, controllers: list[str] | None = None, *,
                 seed: int | None = None, duration: float | None = None,
                 log_every: int = 1) -> list[RunResult]:
    """Run the named controllers (default: all the scenario configures) once each."""
    names = controllers or list(scenario.controllers)
    ctrls = [scenario.make_controller(n) for n in names]  # fail on a bad name before running
    field, robot = scenario.field.build(), scenario.robot.build()
    runs = []
    for ctrl in ctrls:
        runs.append(simulate(ctrl, field, robot, duration or scenario.duration,
                             clock=scenario.clock, plant_step=scenario.plant_step,
                             noise=scenario.noise.build(),
                             seed=scenario.seed if seed is None else seed,
                             log_every=log_every, metric_radius=scenario.metric_radius,
                             scenario=scenario.name))
    return runs
