"""Where and when a lagging sensor's reading was taken: the regressor a local fit should give it.

A reading that arrives ``delay`` s late was taken where the sensor was ``delay`` s ago; a sensor
with a first-order response, ``z' = (c - z) / tau``, reports a weighted mean of the field along
its recent path. Both are linear in the field, so for a local quadratic model about the sensor
(:mod:`~sourceseek.designs.estimators.local_quadratic`) the reading's regressor is the same
weighted mean of ``phi(q - p)`` over the past positions ``q``: a six-vector that is filtered by
the sensor's own response, driven by the position ``delay`` s ago, and re-expressed about the
sensor as it moves (:func:`~sourceseek.designs.estimators.local_quadratic.shift_regressor`). The
filter is the exact discretisation of the response for a path sampled once a sample and linear
in between (a first-order hold), the same the simulator integrates, so on a quadratic field the
fit of a lagging reading is exact. With no delay and no response the regressor is ``e_0``, a
reading at the sensor.

The recent path is a ring of ``(time, x, y)`` in the design's dead-reckoned frame, one entry a
sample, looked up by linear interpolation in time.

The same linearity undoes the response (:func:`undo_reading`): what a reading adds to the share
``k`` of the last one the response still holds is the field along the path since that reading
alone, and so is its regressor's, a footprint one reading's spacing wide where the reading's
own is three time constants of path. The price is noise: the increment holds ``1 - k`` of the
field against a whole reading's noise.
"""

from __future__ import annotations

import math

from numpy.typing import NDArray

from ..._jit import kernel
from ...layout import Layout
from .local_quadratic import LQ_THETA, N_LQ, regressor, shift_regressor

# the recent path: how many entries were pushed, then RING entries of (t, x, y)
RING = 256
ENTRY = Layout()
EN_T = ENTRY.slot("t")
EN_X = ENTRY.slot("x")
EN_Y = ENTRY.slot("y")
EN_SIZE = ENTRY.size
PATH = Layout()
PA_COUNT = PATH.slot("count")  # entries pushed so far
PA_RING = PATH.block("ring", EN_SIZE * RING)
PATH_SIZE = PATH.size
# a reading's regressor under one delay hypothesis
RESPONSE = Layout()
RE_PHI = RESPONSE.block("phi", N_LQ)  # the regressor, about the sensor's current position
RE_QX = RESPONSE.slot("q_x")  # the delayed position at the last sample (dead-reckoned frame)
RE_QY = RESPONSE.slot("q_y")
RESPONSE_SIZE = RESPONSE.size
# a reading with the response undone: what the sensor took in since the last reading
UNDO = Layout()
UN_Y = UNDO.slot("y")  # the last reading
UN_KEPT = UNDO.slot("kept")  # how much of it the response still holds (NaN: no reading yet)
UN_PHI = UNDO.block("phi", N_LQ)  # its regressor, about the sensor's current position
UN_PSI = UNDO.block("psi", N_LQ)  # the regressor of the increment undo_reading returned
UNDO_SIZE = UNDO.size


@kernel
def path_push(s: NDArray, o: int, t: float, x: float, y: float) -> None:
    """The sensor's position ``(x, y)`` at time ``t`` (times non-decreasing)."""
    r = o + PA_RING + EN_SIZE * (int(s[o + PA_COUNT]) % RING)
    s[r + EN_T], s[r + EN_X], s[r + EN_Y] = t, x, y
    s[o + PA_COUNT] += 1.0


@kernel
def path_at(s: NDArray, o: int, t: float) -> tuple[float, float]:
    """The position at time ``t``, interpolated between the entries around it (held at the
    oldest entry before it, and at the newest after it). The ring must not be empty.
    """
    n = int(s[o + PA_COUNT])
    newest = (n - 1) % RING
    r = o + PA_RING + EN_SIZE * newest
    if t >= s[r + EN_T]:
        return s[r + EN_X], s[r + EN_Y]
    for back in range(1, min(n, RING)):
        r0 = o + PA_RING + EN_SIZE * ((newest - back) % RING)
        t0, t1 = s[r0 + EN_T], s[r + EN_T]
        if t0 <= t:
            a = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
            x0, y0 = s[r0 + EN_X], s[r0 + EN_Y]
            return x0 + a * (s[r + EN_X] - x0), y0 + a * (s[r + EN_Y] - y0)
        r = r0
    return s[r + EN_X], s[r + EN_Y]


@kernel
def response_reset(s: NDArray, o: int, qx: float, qy: float, px: float, py: float) -> None:
    """Start the response settled: the reading is the field at ``q``, seen from the sensor at
    ``p``.
    """
    regressor(qx - px, qy - py, s, o + RE_PHI)
    s[o + RE_QX], s[o + RE_QY] = qx, qy


@kernel
def response_step(
    s: NDArray,
    o: int,
    qx: float,
    qy: float,
    px: float,
    py: float,
    dx: float,
    dy: float,
    h: float,
    rise: float,
    decay: float,
    fit: NDArray,
    ft: int,
    have_fit: bool,
) -> float:
    """One sample of ``h`` s: the sensor moved by ``(dx, dy)`` to ``p``, and the delayed position
    went from the last one to ``q``. The regressor is re-expressed about ``p`` and filtered by
    the response (``rise`` while the reading rises, ``decay`` while it falls: which, the fit's
    solution ``fit[ft + LQ_THETA ...]`` says, if ``have_fit``; else ``rise``). Returns how much
    of the reading before the sample is left in the one after it (0: no response).
    """
    phi = s[o + RE_PHI : o + RE_PHI + N_LQ]
    shift_regressor(phi, dx, dy)
    ux0, uy0 = s[o + RE_QX] - px, s[o + RE_QY] - py
    ux1, uy1 = qx - px, qy - py
    s[o + RE_QX], s[o + RE_QY] = qx, qy
    if rise <= 0.0 and decay <= 0.0:
        regressor(ux1, uy1, s, o + RE_PHI)
        return 0.0
    u0 = (1.0, ux0, uy0, 0.5 * ux0 * ux0, ux0 * uy0, 0.5 * uy0 * uy0)
    u1 = (1.0, ux1, uy1, 0.5 * ux1 * ux1, ux1 * uy1, 0.5 * uy1 * uy1)
    tau = rise
    if have_fit and decay != rise:
        u, z = 0.0, 0.0
        for i in range(N_LQ):
            th = fit[ft + LQ_THETA + i]
            u += th * u1[i]
            z += th * phi[i]
        tau = rise if u >= z else decay
    if tau <= 0.0:
        for i in range(N_LQ):
            phi[i] = u1[i]
        return 0.0
    beta = math.exp(-h / tau)
    ramp = 1.0 - tau / h * (1.0 - beta)
    for i in range(N_LQ):
        phi[i] = beta * phi[i] + (1.0 - beta) * u0[i] + (u1[i] - u0[i]) * ramp
    return beta


@kernel
def undo_reset(s: NDArray, o: int) -> None:
    """No reading yet: the next one is taken as it is."""
    s[o + UN_KEPT] = math.nan


@kernel
def undo_step(s: NDArray, o: int, kept: float, dx: float, dy: float) -> None:
    """One sample: the response kept ``kept`` of what it held (:func:`response_step`'s return),
    and the sensor moved by ``(dx, dy)`` (the last reading's regressor re-expressed about it).
    """
    s[o + UN_KEPT] *= kept
    shift_regressor(s[o + UN_PHI : o + UN_PHI + N_LQ], dx, dy)


@kernel
def undo_reading(s: NDArray, o: int, y: float, phi: NDArray) -> float:
    """A reading ``y`` with regressor ``phi`` (:func:`response_step`'s), with the response undone:
    ``(y - k y_last) / sqrt(1 + k^2)``, where ``k`` is how much of the last reading the response
    still holds, is returned, and its regressor, ``(phi - k phi_last) / sqrt(1 + k^2)``, left at
    ``UN_PSI``. Both are linear in the field, so the pair is fitted like any reading; the
    increment is the field along the path since the last reading alone (``1 - k`` times a
    weighted mean of it), where the reading is a mean over three time constants of path; the
    scale leaves it one reading's white noise. The first reading, or with no response
    (``k = 0``), is the reading itself.
    """
    k = s[o + UN_KEPT]
    psi = s[o + UN_PSI : o + UN_PSI + N_LQ]
    if not k == k:
        k = 0.0
    scale = 1.0 / math.sqrt(1.0 + k * k)
    u = (y - k * s[o + UN_Y]) * scale
    for i in range(N_LQ):
        psi[i] = (phi[i] - k * s[o + UN_PHI + i]) * scale
        s[o + UN_PHI + i] = phi[i]
    s[o + UN_Y] = y
    s[o + UN_KEPT] = 1.0
    return u
