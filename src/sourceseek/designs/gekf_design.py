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
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator

from .._jit import inline_kernel, kernel
from ..kernels import COMMAND, SPIKE, SPK_SPIKES
from ..layout import Layout
from .base import (
    ParamsModel,
    SpikeGatedParams,
    accept_measurement,
    dither_frequency_field,
    gate_spike,
    objective_gain_field,
    tune_range,
)
from .estimators.gekf import (
    N_GEKF,
    N_UPDATE_WORK,
    X5,
    gekf_predict,
    gekf_update,
    reset_output_state,
)
from .unicycle_law import start_hpf

Positive5 = float | list[float]

# One table of stop modes for every GEKF design (a design may allow a subset).
STOP_MODES = ("rearm", "latch", "never")
STOP_REARM, STOP_LATCH, STOP_NEVER = range(3)

# The filter's block in a design's state, offsets from the block's start.
BLOCK = Layout()
B_XI = BLOCK.block("X", N_GEKF)
B_P = BLOCK.block("P", N_GEKF * N_GEKF)  # row-major
B_C = BLOCK.block("C", N_GEKF)
B_WORK = BLOCK.block("work", N_UPDATE_WORK)
GEKF_BLOCK = BLOCK.size

# Every GEKF design's state starts with these slots and the filter's block; its own follow
# (``Layout(after=COMMON_STATE)``). Its packed parameters start with COMMON_PARAMS likewise.
COMMON_STATE = Layout(after=COMMAND)
S_STOPPED = COMMON_STATE.slot("stopped")
S_STOP_TIME = COMMON_STATE.slot("stop_time")
S_DROPOUTS = COMMON_STATE.slot("dropouts")
S_YLAST = COMMON_STATE.slot("y_last")
S_READY = COMMON_STATE.slot("ready")
S_HAVE_PREV = COMMON_STATE.slot("have_prev")
S_PREV_T = COMMON_STATE.slot("prev_t")
S_YOUT = COMMON_STATE.slot("y_out")
S_UPDATES = COMMON_STATE.slot("updates")
S_GATE = COMMON_STATE.slot("gate")
S_RATE = COMMON_STATE.slot("rate")
S_OUTLIERS = COMMON_STATE.slot("outliers")
S_RESETS = COMMON_STATE.slot("filter_resets")
S_SPIKE = COMMON_STATE.block("spike_gate", SPIKE.size)  # kernels.SPIKE's slots
S_GEKF = COMMON_STATE.block("gekf", GEKF_BLOCK)

COMMON_PARAMS = Layout()
P_DT = COMMON_PARAMS.slot("dt")
P_H = COMMON_PARAMS.slot("h")
P_HPFINIT = COMMON_PARAMS.slot("hpf_init")
P_N = COMMON_PARAMS.slot("N")
P_R = COMMON_PARAMS.slot("R")
P_A0 = COMMON_PARAMS.slot("a0")
P_C = COMMON_PARAMS.slot("c")
P_LAM = COMMON_PARAMS.slot("lambda")
P_EPS = COMMON_PARAMS.slot("eps")
P_KAPPA = COMMON_PARAMS.slot("kappa")
P_STOPMODE = COMMON_PARAMS.slot("stop_mode")
P_GATE = COMMON_PARAMS.slot("innovation_gate")
P_AMAX = COMMON_PARAMS.slot("a_max")
P_SPIKE = COMMON_PARAMS.slot("spike_gate")
P_Q = COMMON_PARAMS.block("Q", N_GEKF)  # the diagonal
P_P0 = COMMON_PARAMS.block("P0", N_GEKF)  # the diagonal

CONT = Layout()  # the continuous states every GEKF design starts with
X_E = CONT.slot("e")  # the HPF state

# Every GEKF design's log starts with LOG_HEAD (its own signals follow: Layout(after=LOG_HEAD))
# and ends with LOG_TAIL (declared on its log by log_tail); log_common writes both.
LOG_HEAD = Layout()
L_MEASUREMENT = LOG_HEAD.slot("measurement")
L_YOUT = LOG_HEAD.slot("y_out")
L_E = LOG_HEAD.slot("e")
L_A = LOG_HEAD.slot("a")  # the amplitude (the larger one, in a design with two)
LOG_TAIL = Layout()  # offsets from the tail's start
T_GX = LOG_TAIL.slot("grad_x")
T_GY = LOG_TAIL.slot("grad_y")
T_OUTLIERS = LOG_TAIL.slot("outliers")
T_RESETS = LOG_TAIL.slot("filter_resets")
T_SPIKES = LOG_TAIL.slot("spikes")


def log_tail(log: Layout) -> int:
    """Declare ``LOG_TAIL``'s signals at the end of a design's log; where they start."""
    return log.slots(*LOG_TAIL.names)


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
        le=1e6,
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
        if len(vals) not in (1, 5) or not all(math.isfinite(x) and 0 < x <= 1e6 for x in vals):
            raise ValueError("must be one number or five numbers, each > 0 and <= 1e6")
        return v


class GekfDesignParams(SpikeGatedParams, GekfParams):
    """The parameters of the ESC class with amplitude adaptation and a GEKF (paper symbols in
    brackets; SI units).
    """

    dither_frequency: float = dither_frequency_field(120.0, " (the single integrator's x axis)")
    objective_gain: float = objective_gain_field(0.3, "gain on the filtered objective", 0.01, 100.0)
    hpf_gain: float = Field(
        1.0,
        le=1e4,
        ge=0,
        description="[h] high-pass filter gain, 1/s (0 = no HPF)",
        json_schema_extra={"symbol": "h", "tune": tune_range(0.1, 10.0, log=True)},
    )
    initial_amplitude: float = Field(
        1.0,
        le=1e3,
        gt=0,
        description="[a(0)] initial dither amplitude (each axis')",
        json_schema_extra={"symbol": "a0", "tune": tune_range(0.01, 2.0, log=True)},
    )
    adaptation_rate: float = Field(
        0.0105,
        le=1e3,
        gt=0,
        description="[lambda] amplitude adaptation rate",
        json_schema_extra={"symbol": "lambda", "tune": tune_range(0.001, 0.3, log=True)},
    )
    stop_threshold: float = Field(
        0.01,
        le=1e3,
        ge=0,
        description="[eps] stop when the amplitude (every axis') is <= eps",
        json_schema_extra={"symbol": "eps", "tune": tune_range(1e-4, 0.05, log=True)},
    )
    sample_time: float = Field(
        0.01,
        ge=1e-4,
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
    """A scalar, a 1-list or a 5-list covariance setting as the 5 diagonal entries."""
    vals = [float(v)] if isinstance(v, float | int) else [float(x) for x in v]
    return vals * 5 if len(vals) == 1 else vals


def pack_common(params: GekfDesignParams, layout: Layout, stop_mode: str, **own: Any) -> np.ndarray:
    """A design's packed parameters: the common ones (``COMMON_PARAMS``) from ``params``, then
    the design's own (``own``, by name; ``layout`` is the design's, continuing
    ``COMMON_PARAMS``).
    """
    return layout.pack(
        dt=params.sample_time,
        h=params.hpf_gain,
        hpf_init=0.0 if params.hpf_init == "rest" else 1.0,
        N=params.substeps,
        R=params.measurement_noise,
        a0=params.initial_amplitude,
        c=params.objective_gain,
        **{"lambda": params.adaptation_rate},
        eps=params.stop_threshold,
        kappa=params.objective_gain_exponent,
        stop_mode=STOP_MODES.index(stop_mode),
        innovation_gate=params.innovation_gate,
        a_max=params.amplitude_limit * params.initial_amplitude,
        spike_gate=params.spike_gate,
        Q=five(params.process_noise),
        P0=five(params.initial_covariance),
        **own,
    )


@inline_kernel
def views(s, o):
    """The filter's state ``X``, covariance ``P`` (5x5), Jacobian ``C`` and scratch, as views
    into the design state ``s`` from offset ``o``.
    """
    return (
        s[o + B_XI : o + B_XI + N_GEKF],
        s[o + B_P : o + B_P + N_GEKF * N_GEKF].reshape((N_GEKF, N_GEKF)),
        s[o + B_C : o + B_C + N_GEKF],
        s[o + B_WORK : o + B_WORK + N_UPDATE_WORK],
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
        xi[X5] = y - h * xc[X_E]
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


@inline_kernel
def log_common(s, xc, row, a, tail, gx, gy):
    """The signals every GEKF design logs: ``LOG_HEAD`` with the amplitude ``a``, and
    ``LOG_TAIL`` from ``tail`` with the gradient estimate ``(gx, gy)``.
    """
    row[L_MEASUREMENT] = s[S_YLAST]
    row[L_YOUT] = s[S_YOUT]
    row[L_E] = xc[X_E]
    row[L_A] = a
    row[tail + T_GX] = gx
    row[tail + T_GY] = gy
    row[tail + T_OUTLIERS] = s[S_OUTLIERS]
    row[tail + T_RESETS] = s[S_RESETS]
    row[tail + T_SPIKES] = s[S_SPIKE + SPK_SPIKES]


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
