"""Bounded-update ESC in its forward-velocity form (Scheinker & Krstić).

Scheinker & Krstić, "Extremum seeking with bounded update rates", Systems & Control Letters 63,
2014, with the forward speed as the seeking channel and a constant turn rate, as in a public
TurtleBot3 implementation of it:

    v = sqrt(alpha w) cos(w t - k xi),   theta' = Omega,   xi = y - e h,   e' = -h e + y

The speed is bounded by ``sqrt(alpha w)`` whatever the measurement: a noisy or badly scaled
objective changes the dither's phase, never its size. It belongs to the generating-function
class with ``F1 = cos(k xi), F2 = sin(k xi)``; its Lie-bracket average is

    z' = (alpha k / 2) d d^T grad f,   (alpha k / 4) grad f over a turn,

gradient ascent for ``k > 0`` (derivation in docs/designs/scheinker.md). Defaults match the
paper's averaged gain, ``alpha k = 0.3``, at the paper's w and Omega.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from .._jit import inline_kernel, kernel
from ..layout import Layout
from .base import (
    Controller,
    ControllerKernels,
    dither_frequency_field,
    tune_range,
)
from .hpf_design import (
    N_CONT,
    N_STATE,
    SIGNALS,
    HpfParams,
    command_hpf,
    deriv_hpf,
    init_hpf,
    log_hpf,
    pack_hpf,
    sample_hpf,
)
from .hpf_design import PARAMS as HPF_PARAMS


class ScheinkerParams(HpfParams):
    """Parameters of the bounded-update forward-velocity seeker (SI units)."""

    dither_frequency: float = dither_frequency_field(120.0)
    amplitude: float = Field(
        0.05,
        le=1e3,
        gt=0,
        description="[alpha] speed bound is sqrt(alpha w), m^2/s",
        json_schema_extra={"symbol": "alpha", "tune": tune_range(0.001, 1.0, log=True)},
    )
    gain: float = Field(
        6.0,
        le=1e6,
        gt=0,
        description="[k] phase gain on the filtered objective",
        json_schema_extra={"symbol": "k", "tune": tune_range(0.1, 100.0, log=True)},
    )
    turn_rate: float = Field(
        3.0,
        ge=-100.0,
        le=100.0,
        description="[Omega] fixed turn rate, rad/s",
        json_schema_extra={"symbol": "Omega", "tune": tune_range(0.1, 5.0)},
    )


PARAMS = Layout(after=HPF_PARAMS)
P_W = PARAMS.slot("w")
P_VMAX = PARAMS.slot("vmax")
P_K = PARAMS.slot("k")
P_OMEGA = PARAMS.slot("Omega")


@inline_kernel
def _law(p, t, y_hp):
    return p[P_VMAX] * math.cos(p[P_W] * t - p[P_K] * y_hp), p[P_OMEGA]


@kernel
def _sample(p, s, xc, t, y, heading, held):
    sample_hpf(_law, p, s, xc, t, y, heading, held)


@kernel
def _command(p, s, xc, t, y):
    return command_hpf(_law, p, s, xc, t, y)


class Scheinker(Controller):
    """Scheinker & Krstić bounded-update ESC, forward-velocity form."""

    name = "scheinker"
    summary = "bounded-update ESC, forward-velocity form (Scheinker & Krstic 2014)"
    Params = ScheinkerParams
    kernels = ControllerKernels(
        init_hpf, _sample, _command, deriv_hpf, log_hpf, N_STATE, N_CONT, len(SIGNALS)
    )
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: ScheinkerParams) -> np.ndarray:
        vmax = math.sqrt(params.amplitude * params.dither_frequency)
        return pack_hpf(
            params,
            PARAMS,
            w=params.dither_frequency,
            vmax=vmax,
            k=params.gain,
            Omega=params.turn_rate,
        )
