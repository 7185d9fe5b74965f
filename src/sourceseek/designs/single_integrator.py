"""The single-integrator design the paper compares with (its ref. ECC_2024), reconstructed.

Bajpai, Elgohary, Eisa, "Model-Free Source Seeking by a Novel Single-Integrator with Attenuating
Oscillations and Better Convergence Rate: Robotic Experiments" (arXiv 2311.04330). That paper
was not available here, so this is a **reconstruction** from what the unicycle paper says of it:
the class of its Section 2 (eqs. generalizedSystem and law) applied per axis to a holonomic point
robot ``p' = u``, "two separate ESC and adaptation laws", each with GEKF gradient estimation:

    u_i = c_i (y - e h) sqrt(w_i) sin(w_i t) + a_i sqrt(w_i) cos(w_i t),     i = x, y
    e'  = -h e + y,    a_i' = -lambda (a_i - J_i),    J_i = (c_i a_i / 2) |g_i|,
    u = 0 once max(a_x, a_y) <= eps,

with distinct dither frequencies ``w_x = w``, ``w_y = r w`` (so that the two axes' brackets
decouple) and ``c_i = c (a_i / a0)^kappa`` as in the unicycle design. Each axis' Lie-bracket
average is ``z_i' = (c_i a_i / 2) d_i f``: a diagonal gradient ascent with no turn to average
over. One GEKF, the same constant-velocity filter as the unicycle design's, estimates both
gradient components ``g`` from the first-order Chen-Fliess model

    y_out(t2) = y_out(t1) (1 - h dt) + g_x phi_x + g_y phi_y,
    phi_i = c_i y_out(t1) K_i sin(w_i t_m) + a_i K_i cos(w_i t_m),  K_i = (2/sqrt w_i) sin(w_i dt/2)

(or ``phi_i = u_i(t1) dt`` when commands are held). The command is a velocity ``(u_x, u_y)``.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator

from .._jit import kernel
from ..layout import Layout
from .base import S_OMEGA, S_V, Controller, ControllerKernels, PointCommand, tune_range
from .estimators.gekf import X1, X2, X3, X4, X5
from .gekf_design import (
    B_XI,
    COMMON_PARAMS,
    COMMON_STATE,
    LOG_HEAD,
    P_A0,
    P_AMAX,
    P_DT,
    P_H,
    P_LAM,
    S_DROPOUTS,
    S_GATE,
    S_GEKF,
    S_PREV_T,
    S_RATE,
    S_STOP_TIME,
    S_STOPPED,
    S_UPDATES,
    X_E,
    GekfDesignParams,
    bounded_amplitude,
    close_sample,
    correct,
    init_common,
    latch_stop,
    log_common,
    log_tail,
    objective_gain,
    open_sample,
    pack_common,
)
from .gekf_design import CONT as COMMON_CONT
from .unicycle_law import dither_weight, esc_forward_speed, hpf_rate


class SingleIntegratorParams(GekfDesignParams):
    """Parameters of the reconstructed single-integrator design (SI units); ``dither_frequency``
    is the x axis', ``frequency_ratio`` sets the y axis'.
    """

    frequency_ratio: float = Field(
        1.3,
        le=100.0,
        gt=0,
        description="[r] y-axis dither frequency / w (not 1: the axes must not share a frequency)",
        json_schema_extra={"symbol": "r", "tune": tune_range(1.1, 2.0)},
    )
    stop_mode: Literal["latch", "never"] = Field("latch", description="stop rule on or off")

    @field_validator("frequency_ratio")
    @classmethod
    def _distinct(cls, v: float) -> float:
        if abs(v - 1.0) < 1e-3:
            raise ValueError("must differ from 1 (the two axes need distinct dither frequencies)")
        return v


# after the common slots and the filter's block (gekf_design.COMMON_STATE)
STATE = Layout(after=COMMON_STATE)
S_JX = STATE.slot("J_x")
S_JY = STATE.slot("J_y")
S_PREV_AX = STATE.slot("prev_a_x")
S_PREV_AY = STATE.slot("prev_a_y")
S_PREV_UX = STATE.slot("prev_u_x")
S_PREV_UY = STATE.slot("prev_u_y")
S_CX = STATE.slot("c_x")
S_CY = STATE.slot("c_y")
N_STATE = STATE.size

# after the common parameters (gekf_design.COMMON_PARAMS)
PARAMS = Layout(after=COMMON_PARAMS)
P_WX = PARAMS.slot("w_x")
P_WY = PARAMS.slot("w_y")
N_PARAMS = PARAMS.size

CONT = Layout(after=COMMON_CONT)
X_AX = CONT.slot("a_x")
X_AY = CONT.slot("a_y")
N_CONT = CONT.size
LOG = Layout(after=LOG_HEAD)
L_AX = LOG.slot("a_x")
L_AY = LOG.slot("a_y")
L_JX = LOG.slot("J_x")
L_JY = LOG.slot("J_y")
L_STOPPED = LOG.slot("stopped")
L_STOP_TIME = LOG.slot("stop_time")
L_DROPOUTS = LOG.slot("dropouts")
L_UPDATES = LOG.slot("updates")
L_TAIL = log_tail(LOG)
SIGNALS = LOG.names


@kernel
def _init(p, s, xc, t0, heading0):
    init_common(p, s, xc, t0)
    xc[X_AX] = p[P_A0]
    xc[X_AY] = p[P_A0]


@kernel
def _regressor(w, c, a, y1, t1, dt, u1, held):
    """One axis' displacement over the sample, and its derivative in y1."""
    if held:
        return u1 * dt, 0.0
    K = dither_weight(w, dt)
    tm = t1 + 0.5 * dt
    sf = math.sin(w * tm)
    return c * y1 * K * sf + a * K * math.cos(w * tm), c * K * sf


@kernel
def _sample(p, s, xc, t, y, heading, held):
    valid, y, xi, P, C, work, ready, e, yout, stopped, predicted = open_sample(p, s, xc, y)
    dt, h = p[P_DT], p[P_H]
    ax, ay = bounded_amplitude(p, xc[X_AX]), bounded_amplitude(p, xc[X_AY])
    xc[X_AX], xc[X_AY] = ax, ay
    if predicted:
        if valid:
            # y_out(t2) = y_out(t1) (1 - h dt) + g_x phi_x + g_y phi_y
            y1, t1 = xi[X5], s[S_PREV_T]
            pax, pay = s[S_PREV_AX], s[S_PREV_AY]
            phx, dphx = _regressor(
                p[P_WX], objective_gain(p, pax), pax, y1, t1, dt, s[S_PREV_UX], held
            )
            phy, dphy = _regressor(
                p[P_WY], objective_gain(p, pay), pay, y1, t1, dt, s[S_PREV_UY], held
            )
            drift = 1.0 - h * dt
            C[X1], C[X2], C[X3], C[X4] = phx, phy, 0.0, 0.0
            C[X5] = drift + xi[X1] * dphx + xi[X2] * dphy
            hx = y1 * drift + xi[X1] * phx + xi[X2] * phy
            correct(p, s, xi, P, C, work, yout - hx, yout, True)
    cx, cy = objective_gain(p, ax), objective_gain(p, ay)
    s[S_JX] = min(0.5 * cx * ax * abs(xi[X1]), p[P_AMAX])
    s[S_JY] = min(0.5 * cy * ay * abs(xi[X2]), p[P_AMAX])
    stopped = latch_stop(s, p, max(ax, ay), t)
    s[S_GATE] = 1.0 if (ready and not stopped) else 0.0
    s[S_RATE] = 0.0 if stopped else p[P_LAM]
    s[S_CX], s[S_CY] = cx, cy
    if held:
        go = ready and not stopped
        s[S_V] = esc_forward_speed(t, yout, ax, p[P_WX], cx) if go else 0.0
        s[S_OMEGA] = esc_forward_speed(t, yout, ay, p[P_WY], cy) if go else 0.0
        if ready:
            xc[X_E] = e + dt * hpf_rate(e, y, h)
        xc[X_AX] = ax - dt * s[S_RATE] * (ax - s[S_JX])
        xc[X_AY] = ay - dt * s[S_RATE] * (ay - s[S_JY])
    close_sample(s, t)
    s[S_PREV_AX], s[S_PREV_AY] = ax, ay
    s[S_PREV_UX], s[S_PREV_UY] = s[S_V], s[S_OMEGA]


@kernel
def _command(p, s, xc, t, y):
    yh = y - p[P_H] * xc[X_E]
    g = s[S_GATE]
    return (
        g * esc_forward_speed(t, yh, max(xc[X_AX], 0.0), p[P_WX], s[S_CX]),
        g * esc_forward_speed(t, yh, max(xc[X_AY], 0.0), p[P_WY], s[S_CY]),
    )


@kernel
def _deriv(p, s, xc, t, y):
    r = s[S_RATE]
    return (hpf_rate(xc[X_E], y, p[P_H]), -r * (xc[X_AX] - s[S_JX]), -r * (xc[X_AY] - s[S_JY]), 0.0)


@kernel
def _log(p, s, xc, row):
    row[L_AX] = xc[X_AX]
    row[L_AY] = xc[X_AY]
    row[L_JX] = s[S_JX]
    row[L_JY] = s[S_JY]
    row[L_STOPPED] = s[S_STOPPED]
    row[L_STOP_TIME] = s[S_STOP_TIME]
    row[L_DROPOUTS] = s[S_DROPOUTS]
    row[L_UPDATES] = s[S_UPDATES]
    a = max(xc[X_AX], xc[X_AY])
    # this design's X1, X2 are the gradient
    log_common(s, xc, row, a, L_TAIL, s[S_GEKF + B_XI + X1], s[S_GEKF + B_XI + X2])


class SingleIntegrator(Controller):
    """The reconstructed single-integrator design (ECC 2024) on a holonomic point robot."""

    name = "single-integrator"
    summary = (
        "single-integrator design (ECC 2024, reconstructed): per-axis law, adaptation "
        "and GEKF on a holonomic point robot"
    )
    robot_kind: ClassVar[str] = "holonomic"
    Params = SingleIntegratorParams
    kernels = ControllerKernels(
        _init, _sample, _command, _deriv, _log, N_STATE, N_CONT, len(SIGNALS)
    )
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: SingleIntegratorParams) -> np.ndarray:
        return pack_common(
            params,
            PARAMS,
            params.stop_mode,
            w_x=params.dither_frequency,
            w_y=params.dither_frequency * params.frequency_ratio,
        )

    def step(  # type: ignore[override]
        self, t: float, measurement: float | None, heading: float | None = None
    ) -> PointCommand:
        """One sample; returns the velocity ``(vx, vy)`` of the point robot (m/s)."""
        super().step(t, measurement, 0.0 if heading is None else heading)
        return PointCommand(float(self.s[S_V]), float(self.s[S_OMEGA]))
