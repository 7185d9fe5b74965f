"""Robots: how the robot moves.

The plant state is ``[x, y, theta, path_length]`` (m, m, rad, m); the inputs are the forward speed
``v`` (m/s) and the turn rate ``omega`` (rad/s). ``path_length`` integrates ``|v|`` so that the path
length metric is exact at the plant's fine step rather than estimated from logged samples.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._jit import inline_kernel, kernel
from .errors import ParameterError

N_PLANT = 4
X, Y, THETA, PATH = range(N_PLANT)


@inline_kernel
def unicycle_rhs(theta: float, v: float, omega: float) -> tuple[float, float, float, float]:
    """Unicycle kinematics ``(x', y', θ', path')`` = ``(v cos θ, v sin θ, ω, |v|)``."""
    return v * math.cos(theta), v * math.sin(theta), omega, abs(v)


@inline_kernel
def unicycle_rk4(x: float, y: float, theta: float, path: float, v: float, omega: float,
                 h: float) -> tuple[float, float, float, float]:
    """One RK4 step of length ``h`` with ``v, omega`` held; returns the new ``(x, y, θ, path)``.

    Scalars in, scalars out, so the compiled loops keep the state in registers.
    """
    a1, b1, c1, d1 = unicycle_rhs(theta, v, omega)
    a2, b2, c2, d2 = unicycle_rhs(theta + 0.5 * h * c1, v, omega)
    a3, b3, c3, d3 = unicycle_rhs(theta + 0.5 * h * c2, v, omega)
    a4, b4, c4, d4 = unicycle_rhs(theta + h * c3, v, omega)
    k = h / 6.0
    return (x + k * (a1 + 2.0 * a2 + 2.0 * a3 + a4), y + k * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            theta + k * (c1 + 2.0 * c2 + 2.0 * c3 + c4), path + k * (d1 + 2.0 * d2 + 2.0 * d3 + d4))


@kernel
def unicycle_hold(state: NDArray, v: float, omega: float, h: float, n: int) -> None:
    """Advance ``state = [x, y, θ, path]`` in place: ``n`` RK4 steps of ``h``, command held."""
    x, y, th, path = state[X], state[Y], state[THETA], state[PATH]
    for _ in range(n):
        x, y, th, path = unicycle_rk4(x, y, th, path, v, omega, h)
    state[X], state[Y], state[THETA], state[PATH] = x, y, th, path


class Unicycle:
    """An ideal unicycle: no speed limits, no quantisation, no noise.

    Parameters
    ----------
    start
        Initial position ``(x, y)`` (m).
    heading
        Initial heading ``theta0`` (rad), measured from the x axis.
    sensor_offset
        Where the sensor sits, in m ahead of the wheel axle's centre along the heading (0: on
        the centre). Steering-based seekers (Cochran & Krstić) need it ahead.
    """

    def __init__(self, start: tuple[float, float] = (0.0, 0.0), heading: float = 0.0,
                 sensor_offset: float = 0.0) -> None:
        s = np.asarray(start, dtype=float)
        if s.shape != (2,) or not np.all(np.isfinite(s)):
            raise ParameterError("Unicycle", "start", start, "two finite numbers (m)")
        if not math.isfinite(heading):
            raise ParameterError("Unicycle", "heading", heading, "a finite angle (rad)")
        if not math.isfinite(sensor_offset):
            raise ParameterError("Unicycle", "sensor_offset", sensor_offset,
                                 "a finite distance (m)")
        self.start = s
        self.heading = float(heading)
        self.sensor_offset = float(sensor_offset)
        self.state = np.zeros(N_PLANT)
        self.reset()

    def reset(self) -> None:
        """Back to the start pose, with zero path length."""
        self.state[:] = (self.start[0], self.start[1], self.heading, 0.0)

    @property
    def pose(self) -> tuple[float, float, float]:
        """Current ``(x, y, theta)``."""
        return float(self.state[X]), float(self.state[Y]), float(self.state[THETA])

    def step(self, v: float, omega: float, duration: float, max_step: float = 1e-3) -> None:
        """Hold ``(v, omega)`` for ``duration`` seconds, integrated in RK4 steps <= ``max_step``."""
        n = max(1, math.ceil(duration / max_step - 1e-9))
        unicycle_hold(self.state, float(v), float(omega), duration / n, n)

    @property
    def sensor_position(self) -> tuple[float, float]:
        """Where the sensor is now (m)."""
        x, y, th = self.pose
        return x + self.sensor_offset * math.cos(th), y + self.sensor_offset * math.sin(th)

    def to_config(self) -> dict:
        return {"type": "unicycle", "start": self.start.tolist(), "heading": self.heading,
                "sensor_offset": self.sensor_offset}
