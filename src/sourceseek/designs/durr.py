"""The literature baseline: the same forward-speed law with a constant dither amplitude.

Dürr, Stanković, Ebenbauer, Johansson, "Lie bracket approximation of extremum seeking systems",
Automatica 49(6), 2013, in the form the paper compares with (its Figs. 2-4, "no GEKF"):

    v = (y - e h) c sqrt(w) sin(w t) + a sqrt(w) cos(w t),   theta' = Omega,   e' = -h e + y

with ``a`` held at its initial value: no estimator, no adaptation, no stop. Its average is the
same gradient ascent ``(c a / 4) grad f`` as the paper's design, but the dither never dies out,
so the robot keeps oscillating about the source with an amplitude of order ``a / sqrt(w)``.
Whether the paper's baseline used the high-pass filter is not stated; it is kept, with the same
``h`` as the proposed design (``hpf_gain = 0`` removes it).
"""

from __future__ import annotations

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
from .unicycle_law import esc_forward_speed


class DurrParams(HpfParams):
    """Parameters of the Dürr et al. baseline (paper symbols in brackets; SI units)."""

    dither_frequency: float = dither_frequency_field(120.0)
    objective_gain: float = objective_gain_field(0.3, "gain on the filtered objective", 0.01, 100.0)
    turn_rate: float = Field(
        3.0,
        ge=-100.0,
        le=100.0,
        description="[Omega] fixed turn rate, rad/s",
        json_schema_extra={"symbol": "Omega", "tune": tune_range(0.1, 5.0)},
    )
    amplitude: float = Field(
        1.0,
        le=1e3,
        gt=0,
        description="[a] constant dither amplitude",
        json_schema_extra={"symbol": "a", "tune": tune_range(0.01, 2.0, log=True)},
    )


PARAMS = Layout(after=HPF_PARAMS)
P_W = PARAMS.slot("w")
P_C = PARAMS.slot("c")
P_A = PARAMS.slot("a")
P_OMEGA = PARAMS.slot("Omega")


@inline_kernel
def _law(p, t, y_hp):
    return esc_forward_speed(t, y_hp, p[P_A], p[P_W], p[P_C]), p[P_OMEGA]


@kernel
def _sample(p, s, xc, t, y, heading, held):
    sample_hpf(_law, p, s, xc, t, y, heading, held)


@kernel
def _command(p, s, xc, t, y):
    return command_hpf(_law, p, s, xc, t, y)


KERNELS = ControllerKernels(
    init_hpf, _sample, _command, deriv_hpf, log_hpf, N_STATE, N_CONT, len(SIGNALS)
)


def pack_forward_speed_law(params, c: float, a: float) -> np.ndarray:
    """Packed parameters of the forward-speed law with objective gain ``c`` and amplitude ``a``
    (in the paper's sqrt(w) scaling), for this design and the ones that are it in other units.
    """
    return pack_hpf(params, PARAMS, w=params.dither_frequency, c=c, a=a, Omega=params.turn_rate)


class Durr(Controller):
    """The Dürr et al. (2013) forward-speed ESC with constant amplitude (the paper's baseline)."""

    name = "durr"
    summary = "literature baseline (Durr et al. 2013): same law, constant amplitude, no stop"
    Params = DurrParams
    kernels = KERNELS
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: DurrParams) -> np.ndarray:
        return pack_forward_speed_law(params, params.objective_gain, params.amplitude)
