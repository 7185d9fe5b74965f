"""Robots: how the robot moves.

The plant state is ``[x, y, theta, path_length]`` (m, m, rad, m); the inputs are the forward speed
``v`` (m/s) and the turn rate ``omega`` (rad/s). ``path_length`` integrates ``|v|`` so that the path
length metric is exact at the plant's fine step rather than estimated from logged samples.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from .errors import ParameterError

N_PLANT = 4
X, Y, THETA, PATH = range(N_PLANT)


@nb.njit(cache=True, inline="always")
def unicycle_rhs(state: NDArray, v: float, omega: float, out: NDArray) -> None:
    """Unicycle kinematics ``x' = v cos θ, y' = v sin θ, θ' = ω`` (plus ``|v|`` for path length)."""
    th = state[THETA]
    out[X] = v * math.cos(th)
    out[Y] = v * math.sin(th)
    out[THETA] = omega
    out[PATH] = abs(v)


@nb.njit(cache=True)
def unicycle_rk4(state: NDArray, v: float, omega: float, h: float, work: NDArray) -> None:
    """Advance ``state`` in place by one RK4 step of length ``h`` with ``v, omega`` held.

    ``work`` is a ``(5, N_PLANT)`` scratch array so the hot loop allocates nothing.
    """
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    unicycle_rhs(state, v, omega, k1)
    for i in range(N_PLANT):
        tmp[i] = state[i] + 0.5 * h * k1[i]
    unicycle_rhs(tmp, v, omega, k2)
    for i in range(N_PLANT):
        tmp[i] = state[i] + 0.5 * h * k2[i]
    unicycle_rhs(tmp, v, omega, k3)
    for i in range(N_PLANT):
        tmp[i] = state[i] + h * k3[i]
    unicycle_rhs(tmp, v, omega, k4)
    for i in range(N_PLANT):
        state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


class Unicycle:
    """An ideal unicycle: no speed limits, no quantisation, no noise.

    Parameters
    ----------
    start
        Initial position ``(x, y)`` (m).
    heading
        Initial heading ``theta0`` (rad), measured from the x axis.
    """

    def __init__(self, start: tuple[float, float] = (0.0, 0.0), heading: float = 0.0) -> None:
        s = np.asarray(start, dtype=float)
        if s.shape != (2,) or not np.all(np.isfinite(s)):
            raise ParameterError("Unicycle", "start", start, "two finite numbers (m)")
        if not math.isfinite(heading):
            raise ParameterError("Unicycle", "heading", heading, "a finite angle (rad)")
        self.start = s
        self.heading = float(heading)
        self.state = np.zeros(N_PLANT)
        self._work = np.zeros((5, N_PLANT))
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
        h = duration / n
        for _ in range(n):
            unicycle_rk4(self.state, float(v), float(omega), h, self._work)

    def to_config(self) -> dict:
        return {"type": "unicycle", "start": self.start.tolist(), "heading": self.heading}
