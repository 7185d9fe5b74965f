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

import numba as nb
import numpy as np
from numpy.typing import NDArray

from .controllers.base import S_OMEGA, S_V, Controller
from .errors import ParameterError
from .fields import Field, field_value_kernel
from .results import BASE_SIGNALS, RunResult
from .robots import N_PLANT, PATH, THETA, X, Y, Unicycle, unicycle_rhs, unicycle_rk4
from .sensors import MeasurementNoise

Clock = Literal["continuous", "sampled"]
CLOCKS = ("continuous", "sampled")
N_BASE = len(BASE_SIGNALS)


@nb.njit(cache=True, inline="always")
def _measure(spec, x, y, t, noise, hold):
    """Sensor reading: field plus noise; a NaN noise sample is a dropout (hold the last value)."""
    if noise != noise:
        return hold
    return field_value_kernel(spec, x, y, t) + noise


@nb.njit(cache=True)
def _augmented_rhs(command, deriv, cp, s, X_aug, t, spec, noise, hold, xc, dxc, out, n_cont):
    for i in range(n_cont):
        xc[i] = X_aug[N_PLANT + i]
    y = _measure(spec, X_aug[X], X_aug[Y], t, noise, hold)
    v, w = command(cp, s, xc, t, y)
    unicycle_rhs(X_aug, v, w, out)
    deriv(cp, s, xc, t, y, dxc)
    for i in range(n_cont):
        out[N_PLANT + i] = dxc[i]
    return v, w


@nb.njit(cache=True)
def _simulate(init, sample, command, deriv, log, n_state, n_cont, n_log, cp, spec, start, t0,
              n_samples, dt, n_sub, continuous, noise, log_every, out):
    """Run the loop; fill ``out`` (rows: every ``log_every``-th sample and the final one)."""
    s = np.zeros(n_state)
    xc = np.zeros(n_cont)
    init(cp, s, xc, t0, start[THETA])
    n_aug = N_PLANT + n_cont
    X_aug = np.zeros(n_aug)
    for i in range(N_PLANT):
        X_aug[i] = start[i]
    for i in range(n_cont):
        X_aug[N_PLANT + i] = xc[i]
    k1 = np.zeros(n_aug)
    k2 = np.zeros(n_aug)
    k3 = np.zeros(n_aug)
    k4 = np.zeros(n_aug)
    tmp = np.zeros(n_aug)
    xc_buf = np.zeros(max(n_cont, 1))
    dxc = np.zeros(max(n_cont, 1))
    work = np.zeros((5, N_PLANT))
    row = np.zeros(n_log)
    h = dt / n_sub
    hold = np.nan
    r = 0
    v_log = 0.0
    w_log = 0.0
    for k in range(n_samples + 1):
        t = t0 + k * dt
        nz = noise[k * n_sub] if continuous else noise[k]
        y = _measure(spec, X_aug[X], X_aug[Y], t, nz, hold)
        if y == y:
            hold = y
        for i in range(n_cont):
            xc[i] = X_aug[N_PLANT + i]
        sample(cp, s, xc, t, y, X_aug[THETA], not continuous)
        if continuous:
            v_log, w_log = command(cp, s, xc, t, y)
        else:
            for i in range(n_cont):
                X_aug[N_PLANT + i] = xc[i]
            v_log, w_log = s[S_V], s[S_OMEGA]
        if k % log_every == 0 or k == n_samples:
            out[r, 0] = t
            out[r, 1] = X_aug[X]
            out[r, 2] = X_aug[Y]
            out[r, 3] = X_aug[THETA]
            out[r, 4] = X_aug[PATH]
            out[r, 5] = v_log
            out[r, 6] = w_log
            out[r, 7] = field_value_kernel(spec, X_aug[X], X_aug[Y], t)
            log(cp, s, xc, row)
            for i in range(n_log):
                out[r, N_BASE + i] = row[i]
            r += 1
        if k == n_samples:
            break
        if continuous:
            for j in range(n_sub):
                tj = t + j * h
                nz = noise[k * n_sub + j]
                _augmented_rhs(command, deriv, cp, s, X_aug, tj, spec, nz, hold, xc_buf, dxc,
                               k1, n_cont)
                for i in range(n_aug):
                    tmp[i] = X_aug[i] + 0.5 * h * k1[i]
                _augmented_rhs(command, deriv, cp, s, tmp, tj + 0.5 * h, spec, nz, hold, xc_buf,
                               dxc, k2, n_cont)
                for i in range(n_aug):
                    tmp[i] = X_aug[i] + 0.5 * h * k2[i]
                _augmented_rhs(command, deriv, cp, s, tmp, tj + 0.5 * h, spec, nz, hold, xc_buf,
                               dxc, k3, n_cont)
                for i in range(n_aug):
                    tmp[i] = X_aug[i] + h * k3[i]
                _augmented_rhs(command, deriv, cp, s, tmp, tj + h, spec, nz, hold, xc_buf, dxc,
                               k4, n_cont)
                for i in range(n_aug):
                    X_aug[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                yj = _measure(spec, X_aug[X], X_aug[Y], tj + h, nz, hold)
                if yj == yj:
                    hold = yj
        else:
            v, w = s[S_V], s[S_OMEGA]
            for j in range(n_sub):
                unicycle_rk4(X_aug[:N_PLANT], v, w, h, work)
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
    r = _simulate(k.init, k.sample, k.command, k.deriv, k.log, k.n_state, k.n_cont, k.n_log,
                  controller.p, field.kernel_spec(), start, 0.0, n_samples, dt, n_sub,
                  continuous, noise_arr, int(log_every), out)
    data: NDArray = out[:r]
    signals = {name: data[:, i] for i, name in enumerate(BASE_SIGNALS)}
    for i, name in enumerate(controller.signal_names):
        signals.setdefault(name, data[:, N_BASE + i])
    return RunResult(controller=controller.name, params=controller.params.model_dump(),
                     scenario=scenario, seed=seed, clock=clock, signals=signals,
                     source=field.source_position(), metric_radius=metric_radius)
