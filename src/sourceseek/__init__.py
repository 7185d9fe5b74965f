"""sourceseek: model-free source seeking by wheeled robots with extremum seeking control."""

from .controllers import (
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
from .fields import Field, QuadraticField
from .results import RunResult
from .robots import Unicycle
from .sensors import MeasurementNoise
from .sim import simulate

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
