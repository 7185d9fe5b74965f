"""sourceseek: model-free source seeking by wheeled robots with extremum seeking control."""

from .designs import (
    REGISTRY,
    Cochran,
    Command,
    Controller,
    Durr,
    GekfEsc,
    PointCommand,
    Scheinker,
    SingleIntegrator,
    Zhang,
    controller_class,
)
from .errors import ParameterError, ScenarioError, SourceseekError, UnknownNameError
from .sim.results import RunResult
from .sim.simulation import simulate
from .world.fields import Field, QuadraticField
from .world.robots import Unicycle
from .world.sensors import MeasurementNoise

__version__ = "0.1.0"

__all__ = [
    "REGISTRY",
    "Cochran",
    "Command",
    "Controller",
    "Durr",
    "Field",
    "GekfEsc",
    "MeasurementNoise",
    "ParameterError",
    "PointCommand",
    "QuadraticField",
    "RunResult",
    "ScenarioError",
    "Scheinker",
    "SingleIntegrator",
    "SourceseekError",
    "Unicycle",
    "UnknownNameError",
    "Zhang",
    "controller_class",
    "simulate",
]
