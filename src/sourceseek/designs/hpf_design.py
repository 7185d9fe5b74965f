"""The skeleton shared by every design that is a fixed-amplitude law behind a high-pass filter.

Such a design (the Dürr et al. baseline, Zhang et al., Cochran & Krstić, Scheinker & Krstić) has
one continuous state, the HPF state ``e`` with ``e' = -h e + y``, and a law
``(v, omega) = law(p, t, y - e h)``. Everything else is here once: the spike gate and the
dropouts, the filter started at rest on the first valid measurement, no motion before it, the
sampled and continuous clocks, logging. A design module writes its ``_law`` and passes it to
``sample_hpf`` and ``command_hpf`` from thin wrappers; those two are inlined into the wrappers
(numba IR), so the law is bound at compile time and the wrappers cache like any kernel.
``init_hpf``, ``deriv_hpf`` and ``log_hpf`` do not depend on the law and serve every such
design as they are.

Packed parameters start with ``PARAMS`` (``h``, ``dt``, ``hpf_init``, ``spike_gate``); a law's
own follow in the design's layout, declared after them (``Layout(after=PARAMS)``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .._jit import inline_kernel, kernel
from ..kernels import COMMAND, SPIKE, SPK_SPIKES
from ..layout import Layout
from .base import (
    S_OMEGA,
    S_V,
    SpikeGatedParams,
    accept_measurement,
    gate_spike,
    option_code,
    tune_range,
)
from .unicycle_law import hpf_rate, start_hpf


class HpfParams(SpikeGatedParams):
    """The parameters every fixed-amplitude HPF design has (its own follow in its subclass)."""

    hpf_gain: float = Field(
        1.0,
        le=1e4,
        ge=0,
        description="[h] high-pass filter gain, 1/s (0 = no HPF)",
        json_schema_extra={"symbol": "h", "tune": tune_range(0.1, 10.0, log=True)},
    )
    sample_time: float = Field(
        0.01,
        ge=1e-4,
        le=10.0,
        description="[dt] controller sample time, s",
        json_schema_extra={"symbol": "dt"},
    )
    hpf_init: Literal["rest", "zero"] = Field(
        "rest", description="e(0) = y(0)/h (filter at rest) or e(0) = 0"
    )


# packed parameters: these, then the law's own (each design's PARAMS = Layout(after=PARAMS))
PARAMS = Layout()
P_H = PARAMS.slot("h")
P_DT = PARAMS.slot("dt")
P_HPFINIT = PARAMS.slot("hpf_init")
P_SPIKE = PARAMS.slot("spike_gate")

STATE = Layout(after=COMMAND)
S_DROPOUTS = STATE.slot("dropouts")
S_YLAST = STATE.slot("y_last")
S_READY = STATE.slot("ready")
S_YOUT = STATE.slot("y_out")
S_GATE = STATE.slot("gate")
S_SPIKE = STATE.block("spike_gate", SPIKE.size)  # kernels.SPIKE's slots
N_STATE = STATE.size

CONT = Layout()
X_E = CONT.slot("e")
N_CONT = CONT.size

LOG = Layout()
L_MEASUREMENT = LOG.slot("measurement")
L_YOUT = LOG.slot("y_out")
L_E = LOG.slot("e")
L_DROPOUTS = LOG.slot("dropouts")
L_SPIKES = LOG.slot("spikes")
SIGNALS = LOG.names


@kernel
def init_hpf(p, s, xc, t0, heading0):
    """Every state at rest; the first valid measurement starts the filter."""
    s[:] = 0.0
    s[S_YLAST] = np.nan
    xc[:] = 0.0


@inline_kernel
def sample_hpf(law, p, s, xc, t, y, heading, held):
    """One sample of a fixed-amplitude design with the law ``law`` (see ``kernels``)."""
    y = gate_spike(s, y, p[P_SPIKE], S_YLAST, S_SPIKE)
    valid, y = accept_measurement(s, y, S_YLAST, S_DROPOUTS)
    h = p[P_H]
    ready = start_hpf(s, xc, y, valid, h, int(p[P_HPFINIT]) == 0, S_READY, X_E)
    s[S_GATE] = 1.0 if ready else 0.0  # no motion before the first valid measurement
    e = xc[X_E]
    yout = y - h * e if ready else 0.0
    s[S_YOUT] = yout
    v, w = law(p, t, yout)
    s[S_OMEGA] = w if ready else 0.0
    if held:
        s[S_V] = v if ready else 0.0
        if ready:
            xc[X_E] = e + p[P_DT] * hpf_rate(e, y, h)


@inline_kernel
def command_hpf(law, p, s, xc, t, y):
    """The continuous-time law on the high-passed output, gated off until the filter starts."""
    v, w = law(p, t, y - p[P_H] * xc[X_E])
    g = s[S_GATE]
    return g * v, g * w


@kernel
def deriv_hpf(p, s, xc, t, y):
    """The HPF state's rate; the other continuous states are unused."""
    return hpf_rate(xc[X_E], y, p[P_H]), 0.0, 0.0, 0.0


@kernel
def log_hpf(p, s, xc, row):
    """The logged signals (``SIGNALS``) into ``row``."""
    row[L_MEASUREMENT] = s[S_YLAST]
    row[L_YOUT] = s[S_YOUT]
    row[L_E] = xc[X_E]
    row[L_DROPOUTS] = s[S_DROPOUTS]
    row[L_SPIKES] = s[S_SPIKE + SPK_SPIKES]


def pack_hpf(params: HpfParams, layout: Layout, **law: float) -> np.ndarray:
    """The packed parameters: the HPF's (``PARAMS``), then the law's, by name (``layout`` is the
    design's, continuing ``PARAMS``).
    """
    return layout.pack(
        h=params.hpf_gain,
        dt=params.sample_time,
        hpf_init=option_code(params, "hpf_init"),
        spike_gate=params.spike_gate,
        **law,
    )
