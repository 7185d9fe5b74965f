"""The closed loop: field -> sensor -> controller -> robot, integrated at a fine plant step.

Two clocks (DESIGN.md section 3):

``continuous``
    The paper's Simulink runs: the ESC law, the HPF and the adaptation evolve with the plant, in
    one RK4 integration of ``[x, y, theta, path, e, a]`` at the fine step; the controller's
    sampled parts (the GEKF, the stop rule) run every ``sample_time``.
``sampled``
    A robot: the whole controller runs every ``sample_time`` and its command is held (zero-order
    hold) while the plant is integrated at the fine step.

Measurement noise is drawn up front from ``numpy.random.default_rng(seed)``: one sample per fine
step in the continuous clock (held over the RK4 stages), one per controller sample in the sampled
clock. Same seed, same inputs: bit-identical arrays.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ._jit import inline_kernel, kernel
from .controllers.base import S_OMEGA, S_V, XC_SIZE, Controller
from .errors import ParameterError
from .fields import Field, field_value_kernel
from .results import BASE_SIGNALS, RunResult
from .robots import PATH, THETA, Unicycle, X, Y, unicycle_rhs, unicycle_rk4
from .sensors import MeasurementNoise

Clock = Literal["continuous", "sampled"]
CLOCKS = ("continuous", "sampled")
N_BASE = len(BASE_SIGNALS)


@inline_kernel
def _measure(spec, x, y, t, noise, hold):
    """Sensor reading: field plus noise; a NaN noise sample is a dropout (hold the last value)."""
    if noise != noise:
        return hold
    return field_value_kernel(spec, x, y, t) + noise


@inline_kernel
def _closed_loop_rhs(command, deriv, cp, s, th, xc, t, y):
    """Derivatives of the plant and the controller's continuous states for one RK4 stage."""
    v, w = command(cp, s, xc, t, y)
    dx, dy, dth, dpath = unicycle_rhs(th, v, w)
    return dx, dy, dth, dpath, deriv(cp, s, xc, t, y)


@inline_kernel
def _axpy(a, x, y):
    """``y + a x`` for the 4-tuples of continuous controller states."""
    return (y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2], y[3] + a * x[3])


@kernel
def _simulate(init, sample, command, deriv, log, n_state, n_log, cp, spec, start, t0,
              n_samples, dt, n_sub, continuous, noise, log_every, out):
    """Run the loop; fill ``out`` (rows: every ``log_every``-th sample and the final one).

    The fine-step state lives in scalars and 4-tuples, not arrays, so that the compiler keeps it
    in registers: this loop is where a run spends its time.
    """
    s = np.zeros(n_state)
    xc_arr = np.zeros(XC_SIZE)
    init(cp, s, xc_arr, t0, start[THETA])
    x, y, th, path = start[X], start[Y], start[THETA], start[PATH]
    row = np.zeros(n_log)
    h = dt / n_sub
    hold = np.nan
    r = 0
    for k in range(n_samples + 1):
        t = t0 + k * dt
        nz = noise[k * n_sub] if continuous else noise[k]
        meas = _measure(spec, x, y, t, nz, hold)
        if meas == meas:
            hold = meas
        sample(cp, s, xc_arr, t, meas, th, not continuous)
        # a sample may start, advance or clamp the controller's continuous states
        xc = (xc_arr[0], xc_arr[1], xc_arr[2], xc_arr[3])
        if continuous:
            v, w = command(cp, s, xc, t, meas)
        else:
            v, w = s[S_V], s[S_OMEGA]
        if k % log_every == 0 or k == n_samples:
            out[r, 0] = t
            out[r, 1] = x
            out[r, 2] = y
            out[r, 3] = th
            out[r, 4] = path
            out[r, 5] = v
            out[r, 6] = w
            out[r, 7] = field_value_kernel(spec, x, y, t)
            log(cp, s, xc_arr, row)
            for i in range(n_log):
                out[r, N_BASE + i] = row[i]
            r += 1
        if k == n_samples:
            break
        if not continuous:
            for _ in range(n_sub):
                x, y, th, path = unicycle_rk4(x, y, th, path, v, w, h)
            continue
        for j in range(n_sub):
            tj = t + j * h
            tmid = t + (j + 0.5) * h
            nz = noise[k * n_sub + j]
            a1, b1, c1, d1, e1 = _closed_loop_rhs(command, deriv, cp, s, th, xc, tj,
                                                  _measure(spec, x, y, tj, nz, hold))
            x2, y2, th_2 = x + 0.5 * h * a1, y + 0.5 * h * b1, th + 0.5 * h * c1
            xc2 = _axpy(0.5 * h, e1, xc)
            a2, b2, c2, d2, e2 = _closed_loop_rhs(command, deriv, cp, s, th_2, xc2, tmid,
                                                  _measure(spec, x2, y2, tmid, nz, hold))
            x3, y3, th_3 = x + 0.5 * h * a2, y + 0.5 * h * b2, th + 0.5 * h * c2
            xc3 = _axpy(0.5 * h, e2, xc)
            a3, b3, c3, d3, e3 = _closed_loop_rhs(command, deriv, cp, s, th_3, xc3, tmid,
                                                  _measure(spec, x3, y3, tmid, nz, hold))
            x4, y4, th_4 = x + h * a3, y + h * b3, th + h * c3
            xc4 = _axpy(h, e3, xc)
            a4, b4, c4, d4, e4 = _closed_loop_rhs(command, deriv, cp, s, th_4, xc4, tj + h,
                                                  _measure(spec, x4, y4, tj + h, nz, hold))
            k6 = h / 6.0
            x += k6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            y += k6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            th += k6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
            path += k6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            xc = _axpy(k6, _axpy(2.0, e2, _axpy(2.0, e3, _axpy(1.0, e4, e1))), xc)
        for i in range(XC_SIZE):
            xc_arr[i] = xc[i]
    return r


def fine_substeps(sample_time: float, plant_step: float) -> int:
    """Plant steps per controller sample: the smallest count whose step is <= ``plant_step``."""
    return max(1, math.ceil(sample_time / plant_step - 1e-9))


def simulate(controller: Controller, field: Field, robot: Unicycle, duration: float, *,
             clock: Clock = "continuous", plant_step: float = 1e-3,
             noise: MeasurementNoise | None = None, seed: int = 0, log_every: int = 1,
             metric_radius: float = 0.05, scenario: str = "") -> RunResult:
    """Simulate one closed-loop run and return every signal.

    Parameters
    ----------
    controller
        Any registered design; its ``sample_time`` sets the sample clock.
    field, robot
        The world and the robot (start pose taken from ``robot``).
    duration
        Run length (s).
    clock
        ``"continuous"`` (the paper's simulations) or ``"sampled"`` (a robot's zero-order hold).
    plant_step
        Largest plant integration step (s); the step used divides the sample time exactly.
    noise, seed
        Measurement noise model and the seed of its generator.
    log_every
        Keep every n-th controller sample (the final sample is always kept).
    """
    if clock not in CLOCKS:
        raise ParameterError("simulate", "clock", clock, "one of 'continuous', 'sampled'")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError("simulate", "duration", duration, "a number > 0 (s)")
    if not (math.isfinite(plant_step) and 0 < plant_step <= 1e-2):
        raise ParameterError("simulate", "plant_step", plant_step, "a number in (0, 0.01] s")
    if int(log_every) < 1:
        raise ParameterError("simulate", "log_every", log_every, "an integer >= 1")
    dt = float(controller.params.sample_time)
    n_samples = int(round(duration / dt))
    n_sub = fine_substeps(dt, plant_step)
    continuous = clock == "continuous"
    noise = noise or MeasurementNoise()
    rng = np.random.default_rng(seed)
    noise_arr = noise.draw(rng, (n_samples + 1) * n_sub if continuous else n_samples + 1)
    k = controller.kernels
    n_rows = n_samples // int(log_every) + 2
    out = np.zeros((n_rows, N_BASE + k.n_log))
    start = np.array([robot.start[0], robot.start[1], robot.heading, 0.0])
    r = _simulate(k.init, k.sample, k.command, k.deriv, k.log, k.n_state, k.n_log,
                  controller.p, field.kernel_spec(), start, 0.0, n_samples, dt, n_sub,
                  continuous, noise_arr, int(log_every), out)
    data: NDArray = out[:r]
    signals = {name: data[:, i] for i, name in enumerate(BASE_SIGNALS)}
    for i, name in enumerate(controller.signal_names):
        signals.setdefault(name, data[:, N_BASE + i])
    return RunResult(controller=controller.name, params=controller.params.model_dump(),
                     scenario=scenario, seed=seed, clock=clock, signals=signals,
                     source=field.source_position(), metric_radius=metric_radius)
