"""Scalar fields: what the world is.

A field gives the value ``f(p, t)`` the robot's sensor would read at position ``p`` (m) and time
``t`` (s). Controllers only ever see measured values; the gradient, Hessian and source position
exist here for analysis, figures and metrics (see ``metrics.py``), never for control.

Every field compiles to a flat ``float64`` *spec* array that :func:`field_value_kernel` evaluates
inside the compiled simulator, and the Python ``value`` method calls that same kernel, so the
object path and the compiled path cannot disagree.

Spec layout: ``[n_components, kind_0, n_params_0, params_0..., kind_1, n_params_1, ...]``; the value
is the sum of the components (sums of sources arrive with the light-source fields).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._jit import inline_kernel, kernel
from .errors import ParameterError

# Component kinds understood by the compiled evaluator.
KIND_QUADRATIC = 1


@inline_kernel
def _quadratic_value(spec: NDArray, i: int, x: float, y: float) -> float:
    peak = spec[i]
    dx = x - spec[i + 1]
    dy = y - spec[i + 2]
    hxx = spec[i + 3]
    hxy = spec[i + 4]
    hyy = spec[i + 5]
    return peak - 0.5 * (hxx * dx * dx + 2.0 * hxy * dx * dy + hyy * dy * dy)


@inline_kernel
def field_value_kernel(spec: NDArray, x: float, y: float, t: float) -> float:
    """Value of the field described by ``spec`` at ``(x, y)`` and time ``t``."""
    n = int(spec[0])
    i = 1
    total = 0.0
    for _ in range(n):
        kind = int(spec[i])
        n_params = int(spec[i + 1])
        if kind == KIND_QUADRATIC:
            total += _quadratic_value(spec, i + 2, x, y)
        else:
            return np.nan
        i += 2 + n_params
    return total


@kernel
def _field_values(spec: NDArray, xs: NDArray, ys: NDArray, t: float) -> NDArray:
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = field_value_kernel(spec, xs[k], ys[k], t)
    return out


def _as_points(points: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(points, dtype=float)
    if p.shape == (2,):
        return p.reshape(1, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"positions must have shape (2,) or (n, 2); got {p.shape}")
    return p


class Field(ABC):
    """A scalar field ``f(p, t)`` to be maximised."""

    def value(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64] | float:
        """Field value at one position ``(2,)`` or many ``(n, 2)`` at time ``t`` (s)."""
        p = _as_points(points)
        out = _field_values(self.kernel_spec(), np.ascontiguousarray(p[:, 0]),
                            np.ascontiguousarray(p[:, 1]), float(t))
        return float(out[0]) if np.ndim(points) == 1 else out

    @abstractmethod
    def gradient(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """Gradient ``∇f`` at ``(2,)`` or ``(n, 2)`` positions (for analysis only)."""

    @abstractmethod
    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        """Position of the maximum at time ``t`` (for metrics only)."""

    @abstractmethod
    def kernel_spec(self) -> NDArray[np.float64]:
        """Flat spec array for :func:`field_value_kernel`."""

    @abstractmethod
    def to_config(self) -> dict:
        """The field as scenario data (the ``[field]`` table)."""


class QuadraticField(Field):
    """``f(p) = peak - 1/2 (p - c)^T H (p - c)``, a concave quadratic with its peak at ``c``.

    Parameters
    ----------
    peak
        Maximum value ``f(c)``.
    center
        Source position ``c`` (m).
    curvature
        Hessian of ``-f``: either two diagonal entries ``(h_xx, h_yy)`` or a symmetric 2x2 matrix;
        it must be positive definite so that ``c`` is the unique maximum.

    The paper's objective ``10 - 1/2 (x-1)^2 - 3/2 (y-1)^2`` is
    ``QuadraticField(peak=10, center=(1, 1), curvature=(1, 3))``.
    """

    def __init__(self, peak: float = 10.0, center: Sequence[float] = (1.0, 1.0),
                 curvature: ArrayLike = (1.0, 3.0)) -> None:
        c = np.asarray(center, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ParameterError("QuadraticField", "center", center, "two finite numbers (m)")
        h = np.asarray(curvature, dtype=float)
        if h.shape == (2,):
            h = np.diag(h)
        if h.shape != (2, 2) or not np.all(np.isfinite(h)) or not np.allclose(h, h.T):
            raise ParameterError("QuadraticField", "curvature", curvature,
                                 "two positive numbers or a symmetric positive-definite 2x2 matrix")
        if np.any(np.linalg.eigvalsh(h) <= 0):
            raise ParameterError("QuadraticField", "curvature", curvature,
                                 "positive definite (the peak must be a strict maximum)")
        if not np.isfinite(peak):
            raise ParameterError("QuadraticField", "peak", peak, "a finite number")
        self.peak = float(peak)
        self.center = c
        self.hessian = h  # Hessian of -f

    def gradient(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        p = _as_points(points)
        g = -(p - self.center) @ self.hessian.T
        return g[0] if np.ndim(points) == 1 else g

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center.copy()

    def kernel_spec(self) -> NDArray[np.float64]:
        h = self.hessian
        return np.array([1.0, KIND_QUADRATIC, 6.0, self.peak, self.center[0], self.center[1],
                         h[0, 0], h[0, 1], h[1, 1]])

    def to_config(self) -> dict:
        h = self.hessian
        diag = h[0, 1] == 0.0
        return {"type": "quadratic", "peak": self.peak, "center": self.center.tolist(),
                "curvature": [h[0, 0], h[1, 1]] if diag else h.tolist()}

    def __repr__(self) -> str:
        return (f"QuadraticField(peak={self.peak}, center={self.center.tolist()}, "
                f"curvature={self.hessian.tolist()})")
