"""The exact two-input quadratic program of the safety layer.

Minimise ``(u1 - r1)^2 + (u2 - r2)^2`` subject to ``a_i . u >= c_i`` (``i < m``): the point of a
convex polygon nearest a reference, which is what a barrier-function filter asks once its
inputs are scaled so that the cost is round. Solved by the dual active-set method of Goldfarb and
Idnani, which in two dimensions is a few lines: start at the reference, add the most violated
constraint, solve the small problem on the active constraints and that one (the new one is
always active at its optimum; at most two are in the plane), drop the others, repeat. The
distance to the reference grows at every step, so no active set comes back and it ends after
finitely many; the last answer is feasible for every constraint and optimal for its active set,
so it is the optimum. The tests check it against a well-kept QP solver on random instances.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import kernel

QP_OK, QP_INFEASIBLE, QP_ITERATIONS = 0, 1, 2
QP_TOL = 1e-10  # a violation (in the units of u) below this is none


@kernel
def _candidate(ax, ay, c, r1, r2, i, k):
    """The nearest point to ``r`` on line ``i`` (``k < 0``) or on lines ``i`` and ``k``, and
    whether its multipliers are >= 0 (NaN point: parallel lines).
    """
    if k < 0:
        nn = ax[i] * ax[i] + ay[i] * ay[i]
        lam = (c[i] - ax[i] * r1 - ay[i] * r2) / nn
        return r1 + lam * ax[i], r2 + lam * ay[i], lam >= -QP_TOL
    g11 = ax[i] * ax[i] + ay[i] * ay[i]
    g22 = ax[k] * ax[k] + ay[k] * ay[k]
    g12 = ax[i] * ax[k] + ay[i] * ay[k]
    det = g11 * g22 - g12 * g12
    if det <= 1e-14 * g11 * g22:
        return math.nan, math.nan, False
    e1 = c[i] - ax[i] * r1 - ay[i] * r2
    e2 = c[k] - ax[k] * r1 - ay[k] * r2
    l1 = (g22 * e1 - g12 * e2) / det
    l2 = (g11 * e2 - g12 * e1) / det
    ok = l1 >= -QP_TOL and l2 >= -QP_TOL
    return r1 + l1 * ax[i] + l2 * ax[k], r2 + l1 * ay[i] + l2 * ay[k], ok


@kernel
def _satisfies(ax, ay, c, norm, i, u1, u2):
    return i < 0 or ax[i] * u1 + ay[i] * u2 - c[i] >= -QP_TOL * norm[i]


@kernel
def nearest_in_polygon(ax, ay, c, norm, m, r1, r2):
    """``(u1, u2, status, active constraints)``: the point nearest ``(r1, r2)`` where
    ``ax[i] u1 + ay[i] u2 >= c[i]`` for every ``i < m`` (``norm[i]``: the row's length;
    a row of length 0 is ``0 >= c[i]``). ``status``: ``QP_OK``; ``QP_INFEASIBLE`` (no such
    point: the answer is the reference); ``QP_ITERATIONS`` (a safeguard that rounding never
    reaches in the tests: the answer is the last feasible-for-its-set point).
    """
    u1, u2 = r1, r2
    a1, a2 = -1, -1  # the active set
    for i in range(m):
        if norm[i] == 0.0 and c[i] > QP_TOL:
            return r1, r2, QP_INFEASIBLE, 0
    for _ in range(4 * m + 8):
        worst, j = 0.0, -1
        for i in range(m):
            if norm[i] > 0.0:
                slack = (ax[i] * u1 + ay[i] * u2 - c[i]) / norm[i]
                if slack < worst - QP_TOL:
                    worst, j = slack, i
        if j < 0:
            return u1, u2, QP_OK, (a1 >= 0) + (a2 >= 0)
        # the optimum on the active set and j: j is active there; try j alone, then j with each
        found = False
        for pick in range(3):  # j alone (the others kept), then j with each of the others
            if pick == 0:
                k, o1, o2 = -1, a1, a2
            elif pick == 1:
                k, o1, o2 = a1, a2, -1
            else:
                k, o1, o2 = a2, a1, -1
            if pick > 0 and k < 0:
                continue
            x1, x2, ok = _candidate(ax, ay, c, r1, r2, j, k)
            if ok and _satisfies(ax, ay, c, norm, o1, x1, x2):
                if _satisfies(ax, ay, c, norm, o2, x1, x2):
                    u1, u2, found = x1, x2, True
                    a1, a2 = j, k
                    break
        if not found:
            return r1, r2, QP_INFEASIBLE, 0
    return u1, u2, QP_ITERATIONS, (a1 >= 0) + (a2 >= 0)


def nearest(
    a: NDArray[np.float64], c: NDArray[np.float64], reference: tuple[float, float]
) -> tuple[float, float, int]:
    """The compiled solver from Python (for the tests and for checking a single instance):
    rows ``a`` (m x 2), bounds ``c`` (m), the reference point. Returns ``(u1, u2, status)``.
    """
    a = np.ascontiguousarray(a, dtype=float).reshape(-1, 2)
    c = np.ascontiguousarray(c, dtype=float).ravel()
    ax, ay = np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1])
    norm = np.hypot(ax, ay)
    u1, u2, status, _ = nearest_in_polygon(
        ax, ay, c, norm, len(c), float(reference[0]), float(reference[1])
    )
    return float(u1), float(u2), int(status)
