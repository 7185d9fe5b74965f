"""Designs: what the robot decides. One module per design, one registry of names."""

from __future__ import annotations

from ..errors import UnknownNameError
from ..kernels import ControllerKernels
from .base import Command, Controller, ParamsModel, PointCommand
from .cochran import Cochran, CochranParams
from .durr import Durr, DurrParams
from .gekf_esc import GekfEsc, GekfEscParams
from .robust import Robust, RobustParams
from .scheinker import Scheinker, ScheinkerParams
from .single_integrator import SingleIntegrator, SingleIntegratorParams
from .zhang import Zhang, ZhangParams

REGISTRY: dict[str, type[Controller]] = {
    cls.name: cls for cls in (GekfEsc, Durr, SingleIntegrator, Zhang, Cochran, Scheinker, Robust)
}


def controller_class(name: str) -> type[Controller]:
    """The controller class registered under ``name`` (``sourceseek list`` shows them)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnknownNameError("controller", name, list(REGISTRY)) from None


__all__ = [
    "REGISTRY",
    "Cochran",
    "CochranParams",
    "Command",
    "Controller",
    "ControllerKernels",
    "Durr",
    "DurrParams",
    "GekfEsc",
    "GekfEscParams",
    "ParamsModel",
    "PointCommand",
    "Robust",
    "RobustParams",
    "Scheinker",
    "ScheinkerParams",
    "SingleIntegrator",
    "SingleIntegratorParams",
    "Zhang",
    "ZhangParams",
    "controller_class",
]
