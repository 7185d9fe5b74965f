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

import math
from typing import Literal

import numpy as np
from pydantic import Field

from .._jit import kernel
from ..loop import closed_loop
from .base import S_OMEGA, S_V, Controller, ControllerKernels, ParamsModel, option_code
from .unicycle_law import esc_forward_speed, hpf_rate, hpf_rest_state


class DurrParams(ParamsModel):
    """Parameters of the Dürr et al. baseline (paper symbols in brackets; SI units)."""

    dither_frequency: float = Field(120.0, gt=0, description="[w] dither frequency, rad/s",
                                    json_schema_extra={"symbol": "w"})
    objective_gain: float = Field(0.3, gt=0, description="[c] gain on the filtered objective",
                                  json_schema_extra={"symbol": "c"})
    turn_rate: float = Field(3.0, description="[Omega] fixed turn rate, rad/s",
                             json_schema_extra={"symbol": "Omega"})
    hpf_gain: float = Field(1.0, ge=0, description="[h] high-pass filter gain, 1/s (0 = no HPF)",
                            json_schema_extra={"symbol": "h"})
    amplitude: float = Field(1.0, gt=0, description="[a] constant dither amplitude",
                             json_schema_extra={"symbol": "a"})
    sample_time: float = Field(0.01, gt=0, description="[dt] controller sample time, s",
                               json_schema_extra={"symbol": "dt"})
    hpf_init: Literal["rest", "zero"] = Field(
        "rest", description="e(0) = y(0)/h (filter at rest) or e(0) = 0")


P_W, P_C, P_OMEGA, P_H, P_A, P_DT, P_HPFINIT = range(7)
N_PARAMS = 7
_, _, S_DROPOUTS, S_YLAST, S_READY, S_YOUT, S_GATE = range(7)
N_STATE = 7
X_E = 0
N_CONT = 1
SIGNALS = ("measurement", "y_out", "e", "a", "dropouts")


@kernel
def _init(p, s, xc, t0, heading0):
    s[:] = 0.0
    s[S_OMEGA] = p[P_OMEGA]
    s[S_YLAST] = np.nan
    xc[X_E] = 0.0


@kernel
def _sample(p, s, xc, t, y, heading, held):
    valid = not (y != y or abs(y) == math.inf)
    if valid:
        s[S_YLAST] = y
    else:
        s[S_DROPOUTS] += 1.0
        y = s[S_YLAST]
    h = p[P_H]
    if valid and s[S_READY] == 0.0:
        s[S_READY] = 1.0
        if int(p[P_HPFINIT]) == 0:
            xc[X_E] = hpf_rest_state(y, h)
    ready = s[S_READY] > 0.0
    s[S_GATE] = 1.0 if ready else 0.0   # no motion before the first valid measurement
    e = xc[X_E]
    yout = y - h * e if ready else 0.0
    s[S_YOUT] = yout
    if held:
        s[S_V] = esc_forward_speed(t, yout, p[P_A], p[P_W], p[P_C]) if ready else 0.0
        s[S_OMEGA] = p[P_OMEGA]
        if ready:
            xc[X_E] = e + p[P_DT] * hpf_rate(e, y, h)


@kernel
def _command(p, s, xc, t, y):
    v = esc_forward_speed(t, y - p[P_H] * xc[X_E], p[P_A], p[P_W], p[P_C])
    return s[S_GATE] * v, p[P_OMEGA]


@kernel
def _deriv(p, s, xc, t, y):
    return hpf_rate(xc[X_E], y, p[P_H]), 0.0, 0.0, 0.0


@kernel
def _log(p, s, xc, row):
    row[0] = s[S_YLAST]
    row[1] = s[S_YOUT]
    row[2] = xc[X_E]
    row[3] = p[P_A]
    row[4] = s[S_DROPOUTS]


@kernel
def _run(n_state, n_log, cp, spec, start, t0, n_samples, dt, n_sub, continuous, noise, log_every,
         out):
    return closed_loop(_init, _sample, _command, _deriv, _log, n_state, n_log, cp, spec, start,
                       t0, n_samples, dt, n_sub, continuous, noise, log_every, out)


KERNELS = ControllerKernels(_init, _sample, _command, _deriv, _log, _run, N_STATE, N_CONT,
                            len(SIGNALS))


class Durr(Controller):
    """The Dürr et al. (2013) forward-speed ESC with constant amplitude (the paper's baseline)."""

    name = "durr"
    summary = "literature baseline (Durr et al. 2013): same law, constant amplitude, no stop"
    Params = DurrParams
    kernels = KERNELS
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: DurrParams) -> np.ndarray:
        p = np.zeros(N_PARAMS)
        p[P_W] = params.dither_frequency
        p[P_C] = params.objective_gain
        p[P_OMEGA] = params.turn_rate
        p[P_H] = params.hpf_gain
        p[P_A] = params.amplitude
        p[P_DT] = params.sample_time
        p[P_HPFINIT] = option_code(params, "hpf_init")
        return p
