"""A local quadratic model of the field around the sensor, fitted by weighted least squares.

The parameters are the field's value, gradient and Hessian *at the sensor's current position*:

    theta = [f, f_x, f_y, f_xx, f_xy, f_yy],
    y(q) ~ f + g . d + 1/2 d^T H d,      d = q - p (the offset of a reading's position q).

The fit is kept in information form, ``A = sum_i w_i phi_i phi_i^T`` and ``z = sum_i w_i phi_i
y_i`` with ``phi(d) = [1, d_x, d_y, d_x^2/2, d_x d_y, d_y^2/2]``, and moved with the sensor: when
the sensor moves by ``delta`` (dead-reckoned), every stored regressor becomes
``phi(d - delta) = M^T phi(d)`` with ``M`` the exact re-expansion of a quadratic about a point
``delta`` away (:func:`shift_matrix`), so ``A <- M^T A M`` and ``z <- M^T z``. A new reading is
then always taken at ``d = 0``: ``phi = e_0``. Old readings fade by a forgetting factor per
sample, ``exp(-dt / tau - |delta| / ell)``: a memory in time (the source may move) and in
distance (the quadratic is only local).

Why this form: it needs no prior in the reading's units, so the estimates scale with the reading
(multiply the field by 100 and the gradient is 100 times larger, its t-statistic the same), and
the information matrix depends on the path alone. The reading's noise level is the fit's own
residual variance (which also absorbs the model's misfit, so confidence stays honest where the
field is not quadratic). A small relative prior saying "zero gradient and curvature"
(:func:`solve`) resolves directions the path has not excited (a circle cannot tell the
curvature's trace from a radial gradient) without biasing directions it has.
"""

from __future__ import annotations

import math

from numpy.typing import NDArray

from ..._jit import kernel
from ...layout import Layout

# the fitted quadratic's parameters: f + g.d + d^T H d / 2 about the sensor
THETA = Layout()
TH_F = THETA.slot("f")
TH_GX = THETA.slot("g_x")
TH_GY = THETA.slot("g_y")
TH_HXX = THETA.slot("H_xx")
TH_HXY = THETA.slot("H_xy")
TH_HYY = THETA.slot("H_yy")
N_LQ = THETA.size
# the estimator's slice of a design's state, offsets from the slice's start
LQ = Layout()
LQ_A = LQ.block("A", N_LQ * N_LQ)  # the weighted normal matrix
LQ_Z = LQ.block("z", N_LQ)  # the weighted regressor-times-reading sums
LQ_YY = LQ.slot("yy")  # sum w y^2
LQ_N = LQ.slot("n")  # sum w
LQ_THETA = LQ.block("theta", N_LQ)  # the solution
LQ_COV = LQ.block("cov", N_LQ * N_LQ)  # its unscaled covariance (A + prior)^-1
LQ_SIZE = LQ.size
# scratch: two 6x6 matrices for lq_move (solve uses them for its Cholesky factor and a column)
WORK = Layout()
W_M = WORK.block("M", N_LQ * N_LQ)
W_T = WORK.block("T", N_LQ * N_LQ)
LQ_WORK = WORK.size


@kernel
def lq_reset(s: NDArray, o: int) -> None:
    """Forget everything (``s[o:o + LQ_SIZE]`` is the estimator's slice)."""
    for i in range(LQ_SIZE):
        s[o + i] = 0.0


@kernel
def lq_copy(s: NDArray, src: int, dst: int) -> None:
    """Make the fit at ``dst`` the fit at ``src`` (readings, solution and all)."""
    for i in range(LQ_SIZE):
        s[dst + i] = s[src + i]


@kernel
def shift_matrix(dx: float, dy: float, M: NDArray) -> None:
    """``M`` (6x6) with ``theta(p + delta) = M theta(p)`` for a quadratic, ``delta = (dx, dy)``.
    Its inverse is ``shift_matrix(-dx, -dy)``.
    """
    for i in range(N_LQ * N_LQ):
        M.flat[i] = 0.0
    for i in range(N_LQ):
        M[i, i] = 1.0
    M[0, 1], M[0, 2] = dx, dy
    M[0, 3], M[0, 4], M[0, 5] = 0.5 * dx * dx, dx * dy, 0.5 * dy * dy
    M[1, 3], M[1, 4] = dx, dy
    M[2, 4], M[2, 5] = dx, dy


@kernel
def lq_move(s: NDArray, o: int, dx: float, dy: float, forget: float, work: NDArray) -> None:
    """The sensor moved by ``(dx, dy)``: re-express the stored fit (and the last solution) about
    the new position and fade the fit by ``forget`` (in (0, 1]). ``work`` is ``LQ_WORK``-long
    scratch.
    """
    M = work[W_M : W_M + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    T = work[W_T : W_T + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    shift_matrix(-dx, -dy, M)
    A = s[o + LQ_A : o + LQ_A + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    z = s[o + LQ_Z : o + LQ_Z + N_LQ]
    # T = A M, then A = M^T T; M is unit upper triangular, so most products vanish (kept plain)
    for i in range(N_LQ):
        for j in range(N_LQ):
            acc = 0.0
            for k in range(N_LQ):
                acc += A[i, k] * M[k, j]
            T[i, j] = acc
    for i in range(N_LQ):
        for j in range(i, N_LQ):
            acc = 0.0
            for k in range(N_LQ):
                acc += M[k, i] * T[k, j]
            A[i, j] = forget * acc
            A[j, i] = A[i, j]
    for j in range(N_LQ):
        acc = 0.0
        for k in range(N_LQ):
            acc += M[k, j] * z[k]
        T[0, j] = acc
    for j in range(N_LQ):
        z[j] = forget * T[0, j]
    # the last solution, re-expanded about the new position too (a prediction of the reading)
    shift_matrix(dx, dy, M)
    th = s[o + LQ_THETA : o + LQ_THETA + N_LQ]
    for i in range(N_LQ):
        acc = 0.0
        for k in range(N_LQ):
            acc += M[i, k] * th[k]
        T[0, i] = acc
    for i in range(N_LQ):
        th[i] = T[0, i]
    s[o + LQ_YY] *= forget
    s[o + LQ_N] *= forget


@kernel
def lq_add(s: NDArray, o: int, y: float) -> None:
    """A reading ``y`` at the current position (regressor ``e_0``)."""
    s[o + LQ_A] += 1.0
    s[o + LQ_Z] += y
    s[o + LQ_YY] += y * y
    s[o + LQ_N] += 1.0


@kernel
def solve(s: NDArray, o: int, loading: float, work: NDArray) -> bool:
    """Solve ``(A + prior) theta = z`` by Cholesky; store ``theta`` and ``(A + prior)^-1``.

    The prior, ``loading`` times the diagonal of ``A`` (plus 1e-300), says "no gradient and no
    curvature" with a weight relative to the data in each direction: it resolves directions the
    path has left unexcited without biasing the others, at any scale of the path. Returns False
    (and leaves the last solution) if the system is not positive definite.
    """
    L = work[W_M : W_M + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    A = s[o + LQ_A : o + LQ_A + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    for i in range(N_LQ):
        for j in range(N_LQ):
            L[i, j] = 0.0
    for j in range(N_LQ):
        d = A[j, j] * (1.0 + loading) + 1e-300
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, N_LQ):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    # the inverse, column by column: L L^T x = e_c
    cov = s[o + LQ_COV : o + LQ_COV + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    col = work[W_T : W_T + N_LQ]
    for c in range(N_LQ):
        for i in range(N_LQ):
            acc = 1.0 if i == c else 0.0
            for k in range(i):
                acc -= L[i, k] * col[k]
            col[i] = acc / L[i, i]
        for i in range(N_LQ - 1, -1, -1):
            acc = col[i]
            for k in range(i + 1, N_LQ):
                acc -= L[k, i] * col[k]
            col[i] = acc / L[i, i]
        for i in range(N_LQ):
            cov[i, c] = col[i]
    z = s[o + LQ_Z : o + LQ_Z + N_LQ]
    for i in range(N_LQ):
        acc = 0.0
        for k in range(N_LQ):
            acc += cov[i, k] * z[k]
        s[o + LQ_THETA + i] = acc
    return True


@kernel
def residual_variance(s: NDArray, o: int) -> float:
    """The fit's weighted residual variance ``sum w (y - phi^T theta)^2 / (sum w - 6)`` (NaN
    while fewer than 7 readings' weight is stored).
    """
    n = s[o + LQ_N]
    if n <= N_LQ + 1.0:
        return math.nan
    A = s[o + LQ_A : o + LQ_A + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    th = s[o + LQ_THETA : o + LQ_THETA + N_LQ]
    z = s[o + LQ_Z : o + LQ_Z + N_LQ]
    rss = s[o + LQ_YY]
    for i in range(N_LQ):
        rss -= 2.0 * th[i] * z[i]
        acc = 0.0
        for k in range(N_LQ):
            acc += A[i, k] * th[k]
        rss += th[i] * acc
    return max(rss, 0.0) / (n - N_LQ)


# -- readings taken elsewhere, or through a sensor's response ---------------------------------
# A reading taken at offset d from the sensor has the regressor phi(d); one that is a sensor's
# first-order response to the field along its path has a weighted mean of such regressors, and
# moves with the sensor in the same way: the fit stays linear in theta either way.


@kernel
def regressor(dx: float, dy: float, out: NDArray, o: int) -> None:
    """``out[o:o + 6]`` = ``phi(d)``, the regressor of a reading taken at offset ``d``."""
    out[o] = 1.0
    out[o + 1], out[o + 2] = dx, dy
    out[o + 3], out[o + 4], out[o + 5] = 0.5 * dx * dx, dx * dy, 0.5 * dy * dy


@kernel
def shift_regressor(phi: NDArray, dx: float, dy: float) -> None:
    """The sensor moved by ``(dx, dy)``: re-express ``phi`` (a weighted sum of ``phi(d_i)``)
    about the new position, ``phi(d_i) -> phi(d_i - delta)`` (``M^T phi`` of :func:`lq_move`,
    without the matrix).
    """
    p0, p1, p2 = phi[0], phi[1], phi[2]
    phi[3] += -dx * p1 + 0.5 * dx * dx * p0
    phi[4] += -dy * p1 - dx * p2 + dx * dy * p0
    phi[5] += -dy * p2 + 0.5 * dy * dy * p0
    phi[1] = p1 - dx * p0
    phi[2] = p2 - dy * p0


@kernel
def lq_add_at(s: NDArray, o: int, y: float, phi: NDArray) -> None:
    """A reading ``y`` with regressor ``phi`` (``e_0``: :func:`lq_add`)."""
    for i in range(N_LQ):
        for j in range(N_LQ):
            s[o + LQ_A + i * N_LQ + j] += phi[i] * phi[j]
        s[o + LQ_Z + i] += phi[i] * y
    s[o + LQ_YY] += y * y
    s[o + LQ_N] += 1.0


@kernel
def lq_predict(s: NDArray, o: int, phi: NDArray) -> tuple[float, float]:
    """The last solution's prediction of a reading with regressor ``phi``, and its unscaled
    variance ``phi^T (A + prior)^-1 phi``.
    """
    mean, var = 0.0, 0.0
    for i in range(N_LQ):
        mean += s[o + LQ_THETA + i] * phi[i]
        acc = 0.0
        for j in range(N_LQ):
            acc += s[o + LQ_COV + i * N_LQ + j] * phi[j]
        var += phi[i] * acc
    return mean, var
