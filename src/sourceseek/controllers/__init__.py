"""Controllers: what the robot decides. One module per design, one registry of names."""

from __future__ import annotations

from ..errors import UnknownNameError
from .base import Command, Controller, ControllerKernels, ParamsModel
from .cochran import Cochran, CochranParams
from .durr import Durr, DurrParams
from .gekf_esc import GekfEsc, GekfEscParams
from .scheinker import Scheinker, ScheinkerParams
from .zhang import Zhang, ZhangParams

REGISTRY: dict[str, type[Controller]] = {
    cls.name: cls for cls in (GekfEsc, Durr, Zhang, Cochran, Scheinker)}


def controller_class(name: str) -> type[Controller]:
    """The controller class registered under ``name`` (``sourceseek list`` shows them)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnknownNameError("controller", name, list(REGISTRY)) from None


__all__ = ["REGISTRY", "Cochran", "CochranParams", "Command", "Controller", "ControllerKernels",
           "Durr", "DurrParams", "GekfEsc", "GekfEscParams", "ParamsModel", "Scheinker",
           "ScheinkerParams", "Zhang", "ZhangParams", "controller_class"]
