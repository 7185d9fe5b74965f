"""Classic perturbation ESC on a unicycle, tuning the forward speed (Zhang et al. 2007).

Zhang, Arnold, Ghods, Siranosian, Krstić, "Source seeking with non-holonomic unicycle without
position measurement and with tuning of forward velocity", Systems & Control Letters 56(3), 2007;
the law as restated by Todorovski & Krstić (arXiv 2307.11923) and in their public MATLAB code:

    v = c xi sin(w t) + a w cos(w t),   theta' = Omega,   xi = y - e h,   e' = -h e + y

``a`` is the amplitude of the position dither (m), ``c`` the demodulation gain. The classic
average (first order in 1/w) is ``z' = (c a / 2) d d^T grad f`` with ``d = (cos, sin)(Omega t)``,
``(c a / 4) grad f`` over a turn: the same Lie-bracket average as the paper's law, which is this
law in the sqrt(w) scaling (``c_paper = c / sqrt w``, ``a_paper = a sqrt w``). So it runs on the
baseline's kernels; what differs is the parametrisation a user tunes, and hence the defaults:
a 0.05 m position dither and ``c a = 0.3``, the paper's averaged gain, at the paper's w and Omega.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from .base import Controller, dither_frequency_field, objective_gain_field, tune_range
from .durr import KERNELS, pack_forward_speed_law
from .hpf_design import SIGNALS, HpfParams


class ZhangParams(HpfParams):
    """Parameters of Zhang et al.'s forward-velocity seeker (SI units)."""

    dither_frequency: float = dither_frequency_field(120.0)
    dither_amplitude: float = Field(
        0.05,
        le=10.0,
        gt=0,
        description="[a] position dither amplitude, m",
        json_schema_extra={"symbol": "a", "tune": tune_range(0.005, 0.5, log=True)},
    )
    objective_gain: float = objective_gain_field(6.0, "demodulation gain", 0.1, 1000.0)
    turn_rate: float = Field(
        3.0,
        ge=-100.0,
        le=100.0,
        description="[Omega] fixed turn rate, rad/s",
        json_schema_extra={"symbol": "Omega", "tune": tune_range(0.1, 5.0)},
    )


class Zhang(Controller):
    """Zhang et al. (2007): forward-velocity tuning with a constant turn rate."""

    name = "zhang"
    summary = "classic perturbation ESC, forward-velocity tuning (Zhang et al. 2007)"
    Params = ZhangParams
    kernels = KERNELS
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: ZhangParams) -> np.ndarray:
        sw = math.sqrt(params.dither_frequency)
        return pack_forward_speed_law(
            params, params.objective_gain / sw, params.dither_amplitude * sw
        )
