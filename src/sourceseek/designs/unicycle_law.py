"""The forward-speed ESC law shared by the paper's design and the Dürr et al. baseline.

    v = (y - e h) c sqrt(w) sin(w t) + a sqrt(w) cos(w t),    e' = -h e + y,    theta' = Omega

with ``y`` the measured objective, ``e`` the high-pass-filter state, ``h >= 0`` its gain, ``c``
the objective gain, ``a`` the dither amplitude and ``w`` the dither frequency (the paper's eq.
extended_system). Its Lie-bracket average over one dither period is

    z' = (c a / 2) d d^T grad f(z),   d = (cos theta, sin theta),

which is ``(c a / 4) grad f`` averaged over a turn: gradient *ascent*, so the law maximises.
"""

from __future__ import annotations

import math

from .._jit import inline_kernel


@inline_kernel
def esc_forward_speed(t: float, y_hp: float, a: float, w: float, c: float) -> float:
    """Forward speed (m/s) from the high-passed output ``y_hp = y - e h`` at time ``t``."""
    sw = math.sqrt(w)
    v = sw * (c * y_hp * math.sin(w * t) + a * math.cos(w * t))
    if v != v or abs(v) == math.inf:  # a huge measurement must not become a non-finite command
        return 0.0
    return v


@inline_kernel
def dither_weight(w: float, dt: float) -> float:
    """``K = 2 / sqrt(w) sin(w dt / 2)``: the dither's weight in the displacement over one
    sample (the integral of ``sqrt(w) cos(w t)`` over the sample, about its middle).
    """
    return 2.0 / math.sqrt(w) * math.sin(0.5 * w * dt)


@inline_kernel
def hpf_rate(e: float, y: float, h: float) -> float:
    """``e' = -h e + y``: the high-pass filter's state derivative (its output is ``y - e h``)."""
    return -h * e + y


@inline_kernel
def hpf_rest_state(y: float, h: float) -> float:
    """HPF state at rest for a constant input ``y`` (output zero); 0 when there is no filter."""
    return y / h if h > 0.0 else 0.0


@inline_kernel
def start_hpf(
    s, xc, y: float, valid: bool, h: float, at_rest: bool, i_ready: int, i_e: int
) -> bool:
    """On the first valid measurement, start the HPF state ``xc[i_e]`` (at rest, ``y / h``, or
    at 0) and mark ``s[i_ready]``. Returns whether the filter has started.
    """
    if valid and s[i_ready] == 0.0:
        s[i_ready] = 1.0
        if at_rest:
            xc[i_e] = hpf_rest_state(y, h)
    return s[i_ready] > 0.0
