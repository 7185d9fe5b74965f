"""sourceseek: model-free source seeking by wheeled robots with extremum seeking control."""

from .controllers import REGISTRY, Command, Controller, Durr, GekfEsc, controller_class
from .errors import ParameterError, ScenarioError, SourceseekError, UnknownNameError
from .fields import Field, QuadraticField
from .results import RunResult
from .robots import Unicycle
from .sensors import MeasurementNoise
from .sim import simulate

__version__ = "0.1.0"

__all__ = ["REGISTRY", "Command", "Controller", "Durr", "Field", "GekfEsc", "MeasurementNoise",
           "ParameterError", "QuadraticField", "RunResult", "ScenarioError", "SourceseekError",
           "Unicycle", "UnknownNameError", "controller_class", "simulate"]
