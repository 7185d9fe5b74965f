"""The GEKF's generic parts: constant-velocity prediction and the scalar EKF update.

The GEKF of Pokhrel & Eisa (the paper's eqs. X_bar to C) has five states: two LBS entries (or,
in the singularity-free parametrisation, two gradient components), their rates, and the last
filtered output. Its prediction is the constant-velocity model

    X' = A X,  A = [[0 0 1 0 0], [0 0 0 1 0], 0, 0, 0],

integrated with ``N`` Euler substeps over the sample time together with the Riccati equation
``P' = A P + P A^T + Q`` (Algorithm 1). The measurement model is design-specific and lives with
the design; this module takes its prediction ``h(X)`` and Jacobian ``C``.
"""

from __future__ import annotations

from numpy.typing import NDArray

from ..._jit import kernel
from ...layout import Layout

# The filter's state X
X = Layout()
X1 = X.slot("x1")  # the first LBS entry (or gradient component)
X2 = X.slot("x2")  # the second
X3 = X.slot("x3")  # the rate of x1
X4 = X.slot("x4")  # the rate of x2
X5 = X.slot("x5")  # the last filtered output
N_GEKF = X.size
# gekf_update's scratch: P C^T and the gain L
UPDATE_WORK = Layout()
W_PC = UPDATE_WORK.block("PC", N_GEKF)
W_L = UPDATE_WORK.block("L", N_GEKF)
N_UPDATE_WORK = UPDATE_WORK.size


@kernel
def gekf_predict(xi: NDArray, P: NDArray, dt: float, substeps: int, q: NDArray) -> None:
    """Constant-velocity prediction over ``dt``: ``substeps`` Euler steps (in place), in closed
    form.

    ``q`` holds the diagonal of the process-noise covariance ``Q``. With ``h = dt / N`` one Euler
    step is ``X += h A X`` and ``P += h (L(P) + Q)``, ``L(P) = A P + P A^T``. ``A`` is nilpotent
    (``A^2 = 0``), so ``L^2(P) = 2 A P A^T`` and ``L^3 = 0``, and the ``N`` steps sum exactly to

        X_N = X + dt A X,
        P_N = P + dt Q + L(dt P + alpha Q) + L^2(alpha P + beta Q),

    ``alpha = C(N, 2) h^2``, ``beta = C(N, 3) h^3``: the Euler substeps of Algorithm 1 at the cost
    of one (the same numbers up to rounding).
    """
    n = float(substeps)
    h = dt / n
    alpha = 0.5 * n * (n - 1.0) * h * h
    beta = n * (n - 1.0) * (n - 2.0) / 6.0 * h * h * h
    xi[X1] += dt * xi[X3]
    xi[X2] += dt * xi[X4]
    # (A M)[i, j] = M[i + 2, j] for i < 2 and (A M A^T)[i, j] = M[i + 2, j + 2] for i, j < 2.
    # Each block reads only the blocks updated after it, so P is updated in place:
    # first rows and columns 0-1, then their coupling to 2-4, then the block 2-4.
    for i in range(2):
        for j in range(i, 2):
            d = dt * (P[i + 2, j] + P[i, j + 2]) + 2.0 * alpha * P[i + 2, j + 2]
            if i == j:
                d += dt * q[i] + 2.0 * beta * q[i + 2]
            P[i, j] += d
            P[j, i] = P[i, j]
    for i in range(2):
        for j in range(2, N_GEKF):
            d = dt * P[i + 2, j]
            if i + 2 == j:
                d += alpha * q[j]
            P[i, j] += d
            P[j, i] = P[i, j]
    for i in range(2, N_GEKF):
        P[i, i] += dt * q[i]


@kernel
def gekf_update(
    xi: NDArray,
    P: NDArray,
    innovation: float,
    C: NDArray,
    R: float,
    work: NDArray,
    gate: float = 0.0,
) -> float:
    """Scalar EKF update ``L = P C^T / (C P C^T + R)``, ``X += L e``, ``P = (I - L C) P``.

    Returns the innovation variance ``C P C^T + R``. ``work`` is ``N_UPDATE_WORK``-long
    scratch. The update is
    skipped (and 0 returned) if the innovation or the variance is not finite, so a bad sample can
    never poison the filter, and skipped (-1 returned) if the innovation lies more than ``gate``
    standard deviations out (an outlier; ``gate <= 0``: no gate).
    """
    pc = work[W_PC : W_PC + N_GEKF]
    L = work[W_L : W_L + N_GEKF]
    s = R
    for i in range(N_GEKF):
        acc = 0.0
        for j in range(N_GEKF):
            acc += P[i, j] * C[j]
        pc[i] = acc
        s += C[i] * acc
    if (
        not (s > 0.0)
        or s == float("inf")
        or innovation != innovation
        or abs(innovation) == float("inf")
    ):
        return 0.0
    if gate > 0.0 and innovation * innovation > gate * gate * s:
        return -1.0
    for i in range(N_GEKF):
        L[i] = pc[i] / s
        xi[i] += L[i] * innovation
    # (I - L C) P = P - L (C P) = P - L pc^T, kept symmetric.
    for i in range(N_GEKF):
        for j in range(i, N_GEKF):
            v = P[i, j] - 0.5 * (L[i] * pc[j] + L[j] * pc[i])
            P[i, j] = v
            P[j, i] = v
    return s


@kernel
def reset_output_state(xi: NDArray, P: NDArray, y_out: float, R: float) -> None:
    """After an update, make x5 the latest output (the start of the next interval), known to
    within the measurement variance and uncorrelated with the rest.
    """
    xi[X5] = y_out
    for i in range(N_GEKF):
        P[X5, i] = 0.0
        P[i, X5] = 0.0
    P[X5, X5] = R
