"""The paper's design: unicycle forward-speed ESC, amplitude adaptation, GEKF, stop rule.

Elgohary, Eisa, Bajpai, "Model-Free and Real-Time Unicycle-Based Source Seeking with Differential
Wheeled Robotic Experiments" (arXiv 2501.02184), eq. extended_system, eqs. X_bar to C and
Algorithm 1:

    v  = (y - e h) c sqrt(w) sin(w t) + a sqrt(w) cos(w t),   theta' = Omega
    e' = -h e + y                          (high-pass filter)
    a' = -lambda (a - J)                   (amplitude adaptation; J from the GEKF)
    v  = 0 once a <= eps                   (stop rule)

The GEKF predicts its five states with a constant-velocity model (``estimators.gekf``) and
updates them with the first-order Chen-Fliess model of the filtered output ``y_out = y - e h``
over one sample ``[t1, t2]``:

    y_out(t2) = y_out(t1) (1 - h dt) + (grad f . d(t1)) phi,      d = (cos theta, sin theta)
    phi = c y_out(t1) K sin(w t_m) + a K cos(w t_m),  K = (2 / sqrt w) sin(w dt / 2),
    t_m = (t1 + t2) / 2

``phi`` is the exact one-sample integral of the continuous dither; when the command is held
between samples (a robot) the displacement actually commanded is ``v(t1) dt`` and that is used
instead (``dither_integral = "auto"``).

Every ambiguity of the paper (the ambiguity table of docs/paper.md) is a parameter whose
value ``"paper"`` is the literal reading; the defaults are the corrected readings, chosen by
measurement (``out/report.md``, made by ``make run``).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from .._jit import kernel
from ..layout import Layout
from .base import S_OMEGA, S_V, Controller, ControllerKernels, option_code, tune_range
from .estimators.gekf import N_GEKF, X1, X2, X3, X4, X5, reset_output_state
from .gekf_design import (
    B_P,
    COMMON_PARAMS,
    COMMON_STATE,
    LOG_HEAD,
    P_A0,
    P_AMAX,
    P_DT,
    P_EPS,
    P_H,
    P_LAM,
    P_R,
    P_STOPMODE,
    S_DROPOUTS,
    S_GATE,
    S_GEKF,
    S_HAVE_PREV,
    S_PREV_T,
    S_RATE,
    S_STOP_TIME,
    S_STOPPED,
    S_UPDATES,
    STOP_NEVER,
    STOP_REARM,
    X_E,
    GekfDesignParams,
    bounded_amplitude,
    close_sample,
    correct,
    init_common,
    init_covariance,
    log_common,
    log_tail,
    objective_gain,
    open_sample,
    pack_common,
)
from .gekf_design import CONT as COMMON_CONT
from .unicycle_law import dither_weight, esc_forward_speed, hpf_rate


class GekfEscParams(GekfDesignParams):
    """Parameters of the paper's design (paper symbols in brackets; SI units)."""

    turn_rate: float = Field(
        3.0,
        ge=-100.0,
        le=100.0,
        description="[Omega] fixed turn rate, rad/s",
        json_schema_extra={"symbol": "Omega", "tune": tune_range(0.1, 5.0)},
    )
    # -- readings of the paper's ambiguities (docs/paper.md; "paper" = literal) ---------------
    j_mode: Literal["norm", "abs_sum", "signed_sum"] = Field(
        "norm", description="[#1] J from the two LBS entries; signed_sum is literal (a >= 0 kept)"
    )
    pairing: Literal["fixed", "paper"] = Field(
        "fixed", description="[#2] f-term with K sin, a-term with K cos (paper: swapped)"
    )
    parametrisation: Literal["gradient", "paper"] = Field(
        "gradient",
        description="[#3] GEKF states: gradient (singularity-free) or the LBS entries "
        "divided by cos, sin and a (guarded)",
    )
    innovation: Literal["standard", "paper"] = Field(
        "standard", description="[#4] update with y - h(X) (paper: y - C X)"
    )
    hpf_drift: Literal["modelled", "paper"] = Field(
        "modelled", description="[#6] include the HPF drift -h dt y_out in the model (paper: no)"
    )
    adaptation_units: Literal["per_second", "per_sample"] = Field(
        "per_second", description="[#7] lambda per second or per sample"
    )
    output_state: Literal["reset", "paper"] = Field(
        "reset", description="GEKF x5 reset to the latest output after each update, or filtered"
    )
    dither_integral: Literal["auto", "paper"] = Field(
        "auto",
        description="one-sample displacement: commanded v dt when commands are held, K "
        "otherwise (paper: always K)",
    )
    stop_mode: Literal["rearm", "latch", "never"] = Field(
        "rearm",
        description="[#8] stop once a <= eps, then rearm: restart the dither when the "
        "smoothed measurement leaves its value at the stop by more than rearm_threshold (or, "
        "about to stop, a <= 4 eps, falls that far below its best since the last arming); "
        "latch: stay "
        "stopped for good (the paper's Algorithm 1); never: no stop rule",
    )
    rearm_threshold: float = Field(
        0.05,
        le=1e6,
        gt=0,
        description="[#8] departure of the smoothed "
        "measurement from its value at the stop that restarts, in "
        "measurement units (set it well above the sensor noise)",
        json_schema_extra={"tune": tune_range(0.005, 0.5, log=True)},
    )
    rearm_time_constant: float = Field(
        1.0, le=1e4, gt=0, description="[#8] smoothing of the measurement watched while stopped, s"
    )
    rearm_amplitude: float | None = Field(
        None,
        le=1e3,
        gt=0,
        description="[#8] amplitude a restarts with (default: initial_amplitude)",
    )
    stop_turning: Literal["halt", "paper"] = Field(
        "halt", description="after the stop also zero the turn rate (paper: keep turning)"
    )
    singularity_guard: float = Field(
        0.2,
        gt=0,
        lt=1,
        description="[#3] |cos|, |sin| clamp for "
        "the paper parametrisation (0.05 diverges on paper-sim)",
    )
    amplitude_floor: float = Field(
        1e-3, le=1.0, gt=0, description="[#3] a clamp for the paper parametrisation's division by a"
    )


# -- packed parameters: the common ones (gekf_design.COMMON_PARAMS), then these ----------------
PARAMS = Layout(after=COMMON_PARAMS)
P_W = PARAMS.slot("w")
P_OMEGA = PARAMS.slot("Omega")
P_JMODE = PARAMS.slot("j_mode")
P_PAIRING = PARAMS.slot("pairing")
P_PARAM = PARAMS.slot("parametrisation")
P_INNOV = PARAMS.slot("innovation")
P_DRIFT = PARAMS.slot("hpf_drift")
P_LAMUNITS = PARAMS.slot("adaptation_units")
P_OUTSTATE = PARAMS.slot("output_state")
P_DITHER = PARAMS.slot("dither_integral")
P_STOPTURN = PARAMS.slot("stop_turning")
P_GUARD = PARAMS.slot("singularity_guard")
P_AMIN = PARAMS.slot("amplitude_floor")
P_REARM_TH = PARAMS.slot("rearm_threshold")
P_REARM_TAU = PARAMS.slot("rearm_time_constant")
P_REARM_A = PARAMS.slot("rearm_amplitude")
P_K = PARAMS.slot("dither_gain")
N_PARAMS = PARAMS.size

# -- state: the common slots and the filter's block (gekf_design.COMMON_STATE), then these -----
STATE = Layout(after=COMMON_STATE)
S_J = STATE.slot("J")
S_PREV_A = STATE.slot("prev_a")
S_PREV_V = STATE.slot("prev_v")
S_HEADING = STATE.slot("heading")
S_INNOV = STATE.slot("innovation")
S_INNOV_VAR = STATE.slot("innovation_var")
S_CEFF = STATE.slot("c_eff")
S_EMA = STATE.slot("ema")
S_YSTOP = STATE.slot("y_stop")
S_REARMS = STATE.slot("rearms")
S_YMAX = STATE.slot("y_max")
S_PREV_COS = STATE.slot("prev_cos")
S_PREV_SIN = STATE.slot("prev_sin")
N_STATE = STATE.size

CONT = Layout(after=COMMON_CONT)
X_A = CONT.slot("a")  # the amplitude
N_CONT = CONT.size

LOG = Layout(after=LOG_HEAD)
L_J = LOG.slot("J")
L_STOPPED = LOG.slot("stopped")
L_STOP_TIME = LOG.slot("stop_time")
L_DROPOUTS = LOG.slot("dropouts")
L_UPDATES = LOG.slot("updates")
L_REARMS = LOG.slot("rearms")
L_INNOV = LOG.slot("innovation")
L_X = LOG.slots("x1", "x2", "x3", "x4", "x5")  # x1, x2 always as the paper's LBS entries
L_PDIAG = LOG.slots("P11", "P22", "P33", "P44", "P55")
L_TAIL = log_tail(LOG)
SIGNALS = LOG.names


@kernel
def _init(p, s, xc, t0, heading0):
    init_common(p, s, xc, t0)
    s[S_OMEGA] = p[P_OMEGA]
    s[S_EMA] = np.nan
    s[S_YMAX] = np.nan
    s[S_HEADING] = heading0
    s[S_PREV_COS] = 1.0  # (never read before a sample sets it)
    xc[X_A] = p[P_A0]


@kernel
def _guarded(x, delta):
    if abs(x) >= delta:
        return x
    return delta if x >= 0.0 else -delta


@kernel
def _lbs_entries(p, xi, ct, st, a):
    """The paper's LBS entries x1 = (c a / 2) f_x cos^2, x2 = (c a / 2) f_y sin^2, at the
    heading whose cosine and sine are ``ct``, ``st``.
    """
    if int(p[P_PARAM]) == 1:
        return xi[X1], xi[X2]
    k = 0.5 * objective_gain(p, a) * a
    return k * xi[X1] * ct * ct, k * xi[X2] * st * st


@kernel
def _gradient_estimate(p, xi, theta, a):
    """World-frame gradient estimate (from the LBS entries in the paper parametrisation)."""
    if int(p[P_PARAM]) == 0:
        return xi[X1], xi[X2]
    d = p[P_GUARD]
    ct = _guarded(math.cos(theta), d)
    st = _guarded(math.sin(theta), d)
    a = max(a, p[P_AMIN])
    k = 0.5 * objective_gain(p, a) * a
    return xi[X1] / (k * ct * ct), xi[X2] / (k * st * st)


@kernel
def _j_value(p, xi, ct, st, a):
    x1, x2 = _lbs_entries(p, xi, ct, st, a)
    mode = int(p[P_JMODE])
    if mode == 0:
        return math.sqrt(x1 * x1 + x2 * x2)
    if mode == 1:
        return abs(x1) + abs(x2)
    return x1 + x2


@kernel
def _measurement_model(p, xi, dt, t1, ct, st, a1, v1, held, C):
    """Predicted y_out(t2) and its Jacobian C (written in place) for one sample interval that
    started at ``t1`` with heading ``(cos, sin) = (ct, st)``, amplitude ``a1`` and speed ``v1``.
    """
    w, c, h = p[P_W], objective_gain(p, a1), p[P_H]
    y1 = xi[X5]
    drift = 1.0 - h * dt if int(p[P_DRIFT]) == 0 else 1.0
    if held and int(p[P_DITHER]) == 0:
        phi = v1 * dt  # the displacement actually commanded (a known number)
        dphi = 0.0
    else:
        K = p[P_K]
        tm = t1 + 0.5 * dt
        sf, sa = math.sin(w * tm), math.cos(w * tm)
        if int(p[P_PAIRING]) == 1:  # the paper's printed pairing
            sf, sa = sa, sf
        phi = c * y1 * K * sf + a1 * K * sa
        dphi = c * K * sf
    if int(p[P_PARAM]) == 0:
        dd0, dd1 = ct, st
    else:
        g = p[P_GUARD]
        am = max(a1, p[P_AMIN])
        k = 2.0 / (objective_gain(p, am) * am)
        dd0 = k / _guarded(ct, g)
        dd1 = k / _guarded(st, g)
    D = dd0 * xi[X1] + dd1 * xi[X2]
    C[X1] = dd0 * phi
    C[X2] = dd1 * phi
    C[X3] = 0.0
    C[X4] = 0.0
    C[X5] = drift + D * dphi
    return y1 * drift + D * phi


@kernel
def _stop_or_rearm(p, s, xc, xi, P, t, a, y_out, stopped):
    """The stop rule (Algorithm 1) and, in ``rearm`` mode, the restart: watch the smoothed
    measurement; the source has moved if, stopped, it leaves its level at the stop, or, about
    to stop (a within 4 eps: the design believes it is there), it falls below the best level
    seen since the last arming. Returns ``(stopped, a)``.
    """
    mode = int(p[P_STOPMODE])
    moved = mode == STOP_REARM and (
        (stopped and abs(s[S_EMA] - s[S_YSTOP]) > p[P_REARM_TH])
        or (not stopped and a <= 4.0 * p[P_EPS] and s[S_YMAX] - s[S_EMA] > p[P_REARM_TH])
    )
    if mode != STOP_NEVER and not stopped and a <= p[P_EPS] and not moved:
        stopped = True
        s[S_STOPPED] = 1.0
        s[S_STOP_TIME] = t
        s[S_YSTOP] = s[S_EMA]
    elif moved:
        # restart the dither, forget the stale gradient estimate
        s[S_YMAX] = s[S_EMA]
        stopped = False
        s[S_STOPPED] = 0.0
        s[S_REARMS] += 1.0
        a = p[P_REARM_A]
        xc[X_A] = a
        xi[:] = 0.0
        init_covariance(s, p)
        reset_output_state(xi, P, y_out, p[P_R])
    return stopped, a


@kernel
def _sample(p, s, xc, t, y, heading, held):
    if heading != heading:  # no heading measured: integrate our own turn-rate command
        heading = (
            s[S_HEADING] + s[S_OMEGA] * (t - s[S_PREV_T]) if s[S_HAVE_PREV] > 0 else s[S_HEADING]
        )
    s[S_HEADING] = heading
    # dropouts, the filters' start, y_out and the GEKF's prediction over the interval just ended
    valid, y, xi, P, C, work, ready, e, yout, stopped, predicted = open_sample(p, s, xc, y)
    dt, h = p[P_DT], p[P_H]
    # a within [0, its limit] whatever arrived (J's signed_sum reading needs the 0 too)
    a = bounded_amplitude(p, xc[X_A])
    xc[X_A] = a
    if predicted:  # then the update with this sample
        if valid:
            hx = _measurement_model(
                p,
                xi,
                dt,
                s[S_PREV_T],
                s[S_PREV_COS],
                s[S_PREV_SIN],
                s[S_PREV_A],
                s[S_PREV_V],
                held,
                C,
            )
            if int(p[P_INNOV]) == 0:
                innov = yout - hx
            else:  # the paper's y - C X
                cx = 0.0
                for i in range(N_GEKF):
                    cx += C[i] * xi[i]
                innov = yout - cx
            # with output_state "reset", x5 is the output at the start of the next interval
            var = correct(p, s, xi, P, C, work, innov, yout, int(p[P_OUTSTATE]) == 0)
            if var > 0.0:
                s[S_INNOV] = innov
                s[S_INNOV_VAR] = var
    # the heading's cosine and sine, once: J now, the measurement model at the next sample
    ct, st = math.cos(heading), math.sin(heading)
    J = min(_j_value(p, xi, ct, st, a), p[P_AMAX])
    s[S_J] = J

    # the smoothed measurement, watched for a departure while stopped
    if valid:
        ema = s[S_EMA]
        s[S_EMA] = y if ema != ema else ema + min(1.0, dt / p[P_REARM_TAU]) * (y - ema)
        s[S_YMAX] = s[S_EMA] if s[S_YMAX] != s[S_YMAX] else max(s[S_YMAX], s[S_EMA])
    stopped, a = _stop_or_rearm(p, s, xc, xi, P, t, a, yout, stopped)

    # What the continuous-time law needs until the next sample: gate, turn rate, adaptation rate.
    s[S_GATE] = 1.0 if (ready and not stopped) else 0.0
    s[S_OMEGA] = 0.0 if (stopped and int(p[P_STOPTURN]) == 0) else p[P_OMEGA]
    rate = p[P_LAM] if int(p[P_LAMUNITS]) == 0 else p[P_LAM] / dt
    s[S_RATE] = 0.0 if stopped else rate
    # the objective gain c (a/a0)^kappa, held between samples on the hot path (a moves by less
    # than lambda dt, relatively, in one sample)
    s[S_CEFF] = objective_gain(p, a)
    if held:
        s[S_V] = 0.0 if (stopped or not ready) else esc_forward_speed(t, yout, a, p[P_W], s[S_CEFF])
        if ready:
            xc[X_E] = e + dt * hpf_rate(e, y, h)
        xc[X_A] = a - dt * s[S_RATE] * (a - J)

    close_sample(s, t)
    s[S_PREV_COS], s[S_PREV_SIN] = ct, st
    s[S_PREV_A] = a
    s[S_PREV_V] = s[S_V]


@kernel
def _command(p, s, xc, t, y):
    # No branches here (this runs four times per fine step): the stop gate, the adaptation rate
    # and the turn rate are set once per sample by _sample.
    v = esc_forward_speed(t, y - p[P_H] * xc[X_E], max(xc[X_A], 0.0), p[P_W], s[S_CEFF])
    return s[S_GATE] * v, s[S_OMEGA]


@kernel
def _deriv(p, s, xc, t, y):
    return hpf_rate(xc[X_E], y, p[P_H]), -s[S_RATE] * (xc[X_A] - s[S_J]), 0.0, 0.0


@kernel
def _log(p, s, xc, row):
    xi = s[S_GEKF : S_GEKF + N_GEKF]
    row[L_J] = s[S_J]
    row[L_STOPPED] = s[S_STOPPED]
    row[L_STOP_TIME] = s[S_STOP_TIME]
    row[L_DROPOUTS] = s[S_DROPOUTS]
    row[L_UPDATES] = s[S_UPDATES]
    row[L_REARMS] = s[S_REARMS]
    row[L_INNOV] = s[S_INNOV]
    th = s[S_HEADING]
    x1, x2 = _lbs_entries(p, xi, math.cos(th), math.sin(th), xc[X_A])
    row[L_X + X1] = x1
    row[L_X + X2] = x2
    for i in range(X3, N_GEKF):
        row[L_X + i] = xi[i]
    for i in range(N_GEKF):
        row[L_PDIAG + i] = s[S_GEKF + B_P + N_GEKF * i + i]
    gx, gy = _gradient_estimate(p, xi, s[S_HEADING], xc[X_A])
    log_common(s, xc, row, xc[X_A], L_TAIL, gx, gy)


KERNELS = ControllerKernels(_init, _sample, _command, _deriv, _log, N_STATE, N_CONT, len(SIGNALS))


class GekfEsc(Controller):
    """The paper's unicycle ESC with amplitude adaptation, GEKF gradient estimation and stop rule.

    Parameters are those of :class:`GekfEscParams`, by keyword::

        GekfEsc(dither_frequency=120, objective_gain=0.3, turn_rate=3, hpf_gain=1,
                initial_amplitude=1, adaptation_rate=0.0105, sample_time=0.01)

    Internal signals (``signals``): the HPF state ``e`` and output ``y_out``, amplitude ``a``,
    ``J``, the GEKF state ``x1..x5`` (``x1, x2`` always as the paper's LBS entries) and covariance
    (:attr:`covariance`), the gradient estimate, the stop flag and time, dropout count.
    """

    name = "gekf"
    summary = "the paper's design: unicycle ESC + amplitude adaptation + GEKF + stop rule"
    Params = GekfEscParams
    kernels = KERNELS
    signal_names = SIGNALS

    @classmethod
    def pack(cls, params: GekfEscParams) -> np.ndarray:
        options = (
            "j_mode",
            "pairing",
            "parametrisation",
            "innovation",
            "hpf_drift",
            "adaptation_units",
            "output_state",
            "dither_integral",
            "stop_turning",
        )
        return pack_common(
            params,
            PARAMS,
            params.stop_mode,
            w=params.dither_frequency,
            Omega=params.turn_rate,
            **{name: option_code(params, name) for name in options},
            rearm_threshold=params.rearm_threshold,
            rearm_time_constant=params.rearm_time_constant,
            rearm_amplitude=params.rearm_amplitude or params.initial_amplitude,
            singularity_guard=params.singularity_guard,
            amplitude_floor=params.amplitude_floor,
            # a constant of the run: computed here once (the plain Python of the same kernel)
            dither_gain=dither_weight.py_func(params.dither_frequency, params.sample_time),
        )

    @property
    def gekf_state(self) -> np.ndarray:
        """GEKF state ``X`` (5,), in the chosen parametrisation."""
        return self.s[S_GEKF : S_GEKF + N_GEKF].copy()

    @property
    def covariance(self) -> np.ndarray:
        """GEKF covariance ``P`` (5, 5)."""
        o = S_GEKF + B_P
        return self.s[o : o + N_GEKF * N_GEKF].reshape(N_GEKF, N_GEKF).copy()

    @property
    def amplitude(self) -> float:
        return float(self.xc[X_A])

    @property
    def stopped(self) -> bool:
        return bool(self.s[S_STOPPED] > 0)


__all__ = ["GekfEsc", "GekfEscParams", "KERNELS", "S_V", "S_OMEGA"]
