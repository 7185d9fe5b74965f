"""Nonholonomic source seeking with tuning of angular velocity (Cochran & Krstić 2009).

Cochran & Krstić, "Nonholonomic source seeking with tuning of angular velocity", IEEE TAC 54(4),
2009: a constant forward speed and an extremum-seeking turn rate,

    v = V_c,   theta' = a w cos(w t) + c xi sin(w t),   xi = y - e h,   e' = -h e + y,

with the sensor mounted ``R`` ahead of the axle (the robot's ``sensor_offset``). The heading
dither ``a sin(w t)`` swings the sensor sideways by ``R a``; demodulating the filtered reading
gives, on average, ``theta' = (c a R / 2) grad f . (-sin theta, cos theta)``: the robot turns
towards the gradient while driving at ``V_c``, so it converges to a neighbourhood of the source
and keeps circling it (it never stops). With the sensor on the axle (``R = 0``) that first-order
steering term vanishes and the design cannot seek. The averaged system is not checked by a test
here; the tests check that it climbs and then circles within a bounded ring.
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
    objective_gain_field,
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


class CochranParams(HpfParams):
    """Parameters of the angular-velocity seeker (SI units)."""

    forward_speed: float = Field(
        0.05,
        le=10.0,
        gt=0,
        description="[V_c] constant forward speed, m/s",
        json_schema_extra={"symbol": "Vc", "tune": tune_range(0.01, 0.5, log=True)},
    )
    dither_frequency: float = dither_frequency_field(40.0)
    dither_amplitude: float = Field(
        0.5,
        le=3.2,
        gt=0,
        description="[a] heading dither amplitude, rad",
        json_schema_extra={"symbol": "a", "tune": tune_range(0.05, 1.5)},
    )
    objective_gain: float = objective_gain_field(200.0, "demodulation gain", 1.0, 1e4)


PARAMS = Layout(after=HPF_PARAMS)
P_V = PARAMS.slot("v")
P_W = PARAMS.slot("w")
P_A = PARAMS.slot("a")
P_C = PARAMS.slot("c")


@inline_kernel
def _law(p, t, y_hp):
    w = p[P_W]
    return p[P_V], p[P_A] * w * math.cos(w * t) + p[P_C] * y_hp * math.sin(w * t)


@kernel
def _sample(p, s, xc, t, y, heading, held):
    sample_hpf(_law, p, s, xc, t, y, heading, held)


@kernel
def _command(p, s, xc, t, y):
    return command_hpf(_law, p, s, xc, t, y)


class Cochran(Controller):
    """Cochran & Krstić (2009): constant forward speed, extremum-seeking turn rate."""

    name = "cochran"
    summary = "angular-velocity tuning at constant speed (Cochran & Krstic 2009); never stops"
    Params = CochranParams
    kernels = ControllerKernels(
        init_hpf, _sample, _command, deriv_hpf, log_hpf, N_STATE, N_CONT, len(SIGNALS)
    )
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: CochranParams) -> np.ndarray:
        return pack_hpf(
            params,
            PARAMS,
            v=params.forward_speed,
            w=params.dither_frequency,
            a=params.dither_amplitude,
            c=params.objective_gain,
        )
