"""The skeleton shared by the designs that estimate the gradient with a GEKF (the paper's
unicycle design and the single integrator), as ``hpf_design.py`` is for the fixed-amplitude
ones.

What is here once: the GEKF's parameters and the parameters of the ESC class both designs
belong to (dither, objective gain, HPF, adaptation, stop threshold, kappa); the layout of the
filter's block in a design's state (state ``X``, covariance ``P``, Jacobian ``C``, scratch) and
its views; the covariance initialisation; the start of the filters on the first valid
measurement; one predict and one correct step; and the stop modes' codes. What a design module
keeps is its paper's equations: its law, its measurement model, its adaptation and what its stop
rule watches.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from .._jit import inline_kernel, kernel
from ..kernels import SPIKE_SLOTS
from .base import (
    ParamsModel,
    SpikeGatedParams,
    accept_measurement,
    dither_frequency_field,
    gate_spike,
    objective_gain_field,
    tune_range,
)
from .estimators.gekf import N_GEKF, gekf_predict, gekf_update, reset_output_state
from .unicycle_law import start_hpf

Positive5 = float | list[float]

# One table of stop modes for every GEKF design (a design may allow a subset).
STOP_MODES = ("rearm", "latch", "never")
STOP_REARM, STOP_LATCH, STOP_NEVER = range(3)

# The filter's block in a design's state, from its offset: X, P (row-major), C, scratch.
B_XI = 0
B_P = B_XI + N_GEKF
B_C = B_P + N_GEKF * N_GEKF
B_WORK = B_C + N_GEKF
GEKF_BLOCK = B_WORK + 2 * N_GEKF

# Every GEKF design's state starts with these slots and the filter's block; its own follow
# from S_OWN. Its packed parameters start with these; its own follow from P_OWN.
COMMON_STATE = (
    "v",
    "omega",
    "stopped",
    "stop_time",
    "dropouts",
    "y_last",
    "ready",
    "have_prev",
    "prev_t",
    "y_out",
    "updates",
    "gate",
    "rate",
    "outliers",
    "filter_resets",
    *SPIKE_SLOTS,
)
(
    _,
    _,
    S_STOPPED,
    S_STOP_TIME,
    S_DROPOUTS,
    S_YLAST,
    S_READY,
    S_HAVE_PREV,
    S_PREV_T,
    S_YOUT,
    S_UPDATES,
    S_GATE,
    S_RATE,
    S_OUTLIERS,
    S_RESETS,
) = range(len(COMMON_STATE) - len(SPIKE_SLOTS))
S_SPIKE = COMMON_STATE.index(SPIKE_SLOTS[0])  # the first of the spike gate's slots
S_GEKF = len(COMMON_STATE)
S_OWN = S_GEKF + GEKF_BLOCK
COMMON_PARAMS = (
    "dt",
    "h",
    "hpf_init",
    "N",
    "R",
    "a0",
    "c",
    "lambda",
    "eps",
    "kappa",
    "stop_mode",
    "innovation_gate",
    "a_max",
    "spike_gate",
)
(
    P_DT,
    P_H,
    P_HPFINIT,
    P_N,
    P_R,
    P_A0,
    P_C,
    P_LAM,
    P_EPS,
    P_KAPPA,
    P_STOPMODE,
    P_GATE,
    P_AMAX,
    P_SPIKE,
) = range(len(COMMON_PARAMS))
P_Q = len(COMMON_PARAMS)  # 5 entries
P_P0 = P_Q + N_GEKF  # 5 entries
P_OWN = P_P0 + N_GEKF
X_E = 0  # the HPF state is every design's first continuous state


class GekfParams(ParamsModel):
    """The GEKF's parameters, shared by every design that estimates its gradient with one."""

    substeps: int = Field(
        10,
        ge=1,
        le=10000,
        description="[N] Euler substeps of the prediction",
        json_schema_extra={"symbol": "N"},
    )
    process_noise: Positive5 = Field(
        0.0005,
        description="[Q] process noise: q (Q = q I) or the 5 diagonal entries",
        json_schema_extra={"symbol": "Q", "tune": tune_range(1e-5, 0.1, log=True)},
    )
    measurement_noise: float = Field(
        0.00999,
        gt=0,
        description="[R] measurement noise variance",
        json_schema_extra={"symbol": "R", "tune": tune_range(1e-5, 1.0, log=True)},
    )
    initial_covariance: Positive5 = Field(
        4.0,
        description="[P0] initial covariance: p (P0 = p I) or the 5 diagonal entries",
        json_schema_extra={"symbol": "P0"},
    )

    @field_validator("process_noise", "initial_covariance")
    @classmethod
    def _positive5(cls, v: Positive5) -> Positive5:
        vals = [v] if isinstance(v, float | int) else list(v)
        if len(vals) not in (1, 5) or not all(math.isfinite(x) and x > 0 for x in vals):
            raise ValueError("must be one positive number or five positive numbers")
        return v


class GekfDesignParams(SpikeGatedParams, GekfParams):
    """The parameters of the ESC class with amplitude adaptation and a GEKF (paper symbols in
    brackets; SI units).
    """

    dither_frequency: float = dither_frequency_field(120.0, " (the single integrator's x axis)")
    objective_gain: float = objective_gain_field(0.3, "gain on the filtered objective", 0.01, 100.0)
    hpf_gain: float = Field(
        1.0,
        ge=0,
        description="[h] high-pass filter gain, 1/s (0 = no HPF)",
        json_schema_extra={"symbol": "h", "tune": tune_range(0.1, 10.0, log=True)},
    )
    initial_amplitude: float = Field(
        1.0,
        gt=0,
        description="[a(0)] initial dither amplitude (each axis')",
        json_schema_extra={"symbol": "a0", "tune": tune_range(0.01, 2.0, log=True)},
    )
    adaptation_rate: float = Field(
        0.0105,
        gt=0,
        description="[lambda] amplitude adaptation rate",
        json_schema_extra={"symbol": "lambda", "tune": tune_range(0.001, 0.3, log=True)},
    )
    stop_threshold: float = Field(
        0.01,
        ge=0,
        description="[eps] stop when the amplitude (every axis') is <= eps",
        json_schema_extra={"symbol": "eps", "tune": tune_range(1e-4, 0.05, log=True)},
    )
    sample_time: float = Field(
        0.01,
        gt=0,
        le=10.0,
        description="[dt] GEKF/controller sample time, s",
        json_schema_extra={"symbol": "dt"},
    )
    hpf_init: Literal["rest", "zero"] = Field(
        "rest", description="[#10] e(0) = y(0)/h (filter at rest) or e(0) = 0"
    )
    objective_gain_exponent: float = Field(
        0.5,
        ge=0,
        le=1,
        description="[A18] kappa: the objective gain is c (a / a0)^kappa. 0 is "
        "eq. extended_system (a scales the dither only), 1 the class of Section 2 (a scales both "
        "terms); 0.5, measured, keeps sensor noise from driving the robot about as a decays",
        json_schema_extra={"symbol": "kappa", "tune": tune_range(0.0, 1.0)},
    )
    # -- bounds that keep the state finite whatever arrives (not in the paper) ---------------
    innovation_gate: float = Field(
        0.0,
        ge=0,
        le=1e6,
        description="a measurement whose "
        "innovation lies more than this many of its standard "
        "deviations out is an outlier: counted, not fed to the GEKF "
        "(0, the default: no gate; the paper has none, and at 10 it "
        "changes the moving-light runs, whose innovations after a "
        "re-arm are large)",
    )
    amplitude_limit: float = Field(
        10.0,
        ge=1,
        le=1e6,
        description="the amplitude (and J) are held within [0, amplitude_limit * a(0)]",
    )


def five(v: Positive5) -> list[float]:
    """A scalar or 5-list covariance setting as the 5 diagonal entries."""
    return [float(v)] * 5 if isinstance(v, float | int) else [float(x) for x in v]


def pack_common(params: GekfDesignParams, n_params: int, stop_mode: str) -> np.ndarray:
    """A design's packed parameters (``n_params`` long) with the common ones filled in."""
    p = np.zeros(n_params)
    p[P_DT] = params.sample_time
    p[P_H] = params.hpf_gain
    p[P_HPFINIT] = 0.0 if params.hpf_init == "rest" else 1.0
    p[P_N] = params.substeps
    p[P_R] = params.measurement_noise
    p[P_A0] = params.initial_amplitude
    p[P_C] = params.objective_gain
    p[P_LAM] = params.adaptation_rate
    p[P_EPS] = params.stop_threshold
    p[P_KAPPA] = params.objective_gain_exponent
    p[P_STOPMODE] = STOP_MODES.index(stop_mode)
    p[P_GATE] = params.innovation_gate
    p[P_AMAX] = params.amplitude_limit * params.initial_amplitude
    p[P_SPIKE] = params.spike_gate
    p[P_Q : P_Q + N_GEKF] = five(params.process_noise)
    p[P_P0 : P_P0 + N_GEKF] = five(params.initial_covariance)
    return p


@inline_kernel
def views(s, o):
    """The filter's state ``X``, covariance ``P`` (5x5), Jacobian ``C`` and scratch, as views
    into the design state ``s`` from offset ``o``.
    """
    return (
        s[o + B_XI : o + B_XI + N_GEKF],
        s[o + B_P : o + B_P + N_GEKF * N_GEKF].reshape((N_GEKF, N_GEKF)),
        s[o + B_C : o + B_C + N_GEKF],
        s[o + B_WORK : o + B_WORK + 2 * N_GEKF],
    )


@kernel
def init_covariance(s, p):
    """``P = diag(P0)``."""
    for i in range(N_GEKF):
        for j in range(N_GEKF):
            s[S_GEKF + B_P + N_GEKF * i + j] = p[P_P0 + i] if i == j else 0.0


@kernel
def init_common(p, s, xc, t0):
    """Every common state for a run starting at ``t0``; the covariance at ``P0``."""
    s[:] = 0.0
    s[S_YLAST] = np.nan
    s[S_STOP_TIME] = np.nan
    s[S_PREV_T] = t0
    xc[:] = 0.0
    init_covariance(s, p)


@inline_kernel
def open_sample(p, s, xc, y):
    """The start of every GEKF design's sample: the spike gate and the dropout rule; on the
    first valid
    measurement the HPF (see ``start_hpf``) and the GEKF's output state ``x5 = y - h e``
    started; the filtered output ``y_out = y - h e``; and the GEKF's prediction over the
    interval just ended (unless stopped or not started). Returns ``(valid, y, xi, P, C, work,
    ready, e, y_out, stopped, predicted)``.
    """
    y = gate_spike(s, y, p[P_SPIKE], S_YLAST, S_SPIKE)
    valid, y = accept_measurement(s, y, S_YLAST, S_DROPOUTS)
    h = p[P_H]
    xi, P, C, work = views(s, S_GEKF)
    first = valid and s[S_READY] == 0.0
    ready = start_hpf(s, xc, y, valid, h, int(p[P_HPFINIT]) == 0, S_READY, X_E)
    if first:
        xi[4] = y - h * xc[X_E]
    e = xc[X_E]
    yout = y - h * e if ready else 0.0
    s[S_YOUT] = yout
    stopped = s[S_STOPPED] > 0.0
    predicted = s[S_HAVE_PREV] > 0.0 and not stopped and ready
    if predicted:
        gekf_predict(xi, P, p[P_DT], int(p[P_N]), p[P_Q : P_Q + N_GEKF])
    return valid, y, xi, P, C, work, ready, e, yout, stopped, predicted


@inline_kernel
def correct(p, s, xi, P, C, work, innovation, y_out, reset_output):
    """The EKF update with this sample's innovation (counted in ``updates`` when taken; an
    outlier beyond the innovation gate is counted in ``outliers`` and skipped), then, with
    ``reset_output``, x5 made the latest output. A filter whose state is no longer finite
    starts afresh (counted in ``filter_resets``). Returns the innovation variance (<= 0: the
    update was skipped).
    """
    R = p[P_R]
    var = gekf_update(xi, P, innovation, C, R, work, p[P_GATE])
    if var > 0.0:
        s[S_UPDATES] += 1.0
    elif var < 0.0:
        s[S_OUTLIERS] += 1.0
    if reset_output:
        reset_output_state(xi, P, y_out, R)
    total = 0.0
    for i in range(N_GEKF):
        total += xi[i] + P[i, i]
    if not abs(total) < math.inf:
        s[S_RESETS] += 1.0
        xi[:] = 0.0
        init_covariance(s, p)
        reset_output_state(xi, P, y_out, R)
    return var


@kernel
def objective_gain(p, a):
    """Objective gain ``c (a / a0)^kappa`` (kappa = 0: the paper's eq. extended_system)."""
    if p[P_KAPPA] == 0.0:  # the paper's case, without the power (x^0 = 1, NaN included)
        return p[P_C]
    return p[P_C] * (max(a, 0.0) / p[P_A0]) ** p[P_KAPPA]


@inline_kernel
def bounded_amplitude(p, a):
    """An amplitude (or J) held within ``[0, amplitude_limit * a(0)]``; NaN becomes 0."""
    return min(a, p[P_AMAX]) if a > 0.0 else 0.0


@inline_kernel
def latch_stop(s, p, a, t):
    """The stop rule of Algorithm 1: once the amplitude ``a`` is at most ``eps`` (and the mode
    is not ``never``), the design is stopped from time ``t``. Returns whether it is stopped.
    """
    if s[S_STOPPED] == 0.0 and int(p[P_STOPMODE]) != STOP_NEVER and a <= p[P_EPS]:
        s[S_STOPPED] = 1.0
        s[S_STOP_TIME] = t
    return s[S_STOPPED] > 0.0


@inline_kernel
def close_sample(s, t):
    """The end of every GEKF design's sample: the next interval starts at ``t``."""
    s[S_HAVE_PREV] = 1.0
    s[S_PREV_T] = t
