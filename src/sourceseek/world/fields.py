"""Scalar fields: what the world is.

A field gives the value ``f(p, t)`` the robot's sensor would read at position ``p`` (m) and time
``t`` (s). Controllers only ever see measured values; the gradient and source position exist
here for analysis, figures and metrics (see ``metrics.py``), never for control.

Fields compose: primitive sources (quadratic, Gaussian, point light, constant, measured map) add
up in a :class:`SumField`, are scaled and offset by :class:`ScaledField` (normalised intensity) and
moved along a schedule by :class:`MovingSource`. Every field flattens into one ``float64`` *spec*
array of primitive components that :func:`field_value_kernel` evaluates inside the compiled
simulator, and the Python ``value`` method calls that same kernel, so the object path and the
compiled path cannot disagree.

Spec layout: ``[n_components, component_0, component_1, ...]``, each component
``[kind, scale, mode, n_waypoints, (t, dx, dy) * n_waypoints, n_params, params...]``: the
primitive's value times ``scale``, evaluated at ``p`` minus the schedule's shift at ``t``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from .._jit import alloc_kernel, inline_kernel, kernel
from ..errors import ParameterError
from .obstacles import Obstacles, occluded

# Primitive kinds understood by the compiled evaluator.
KIND_QUADRATIC, KIND_GAUSSIAN, KIND_LIGHT, KIND_CONSTANT, KIND_MAP = 1, 2, 3, 4, 5
MODE_JUMP, MODE_LINEAR = 0, 1


@inline_kernel
def _quadratic_value(spec: NDArray, i: int, x: float, y: float) -> float:
    peak = spec[i]
    dx = x - spec[i + 1]
    dy = y - spec[i + 2]
    return peak - 0.5 * (
        spec[i + 3] * dx * dx + 2.0 * spec[i + 4] * dx * dy + spec[i + 5] * dy * dy
    )


@kernel
def _map_value(spec: NDArray, i: int, x: float, y: float) -> float:
    """Bilinear interpolation on the grid, clamped to its edges."""
    x0, y0, dx, dy = spec[i], spec[i + 1], spec[i + 2], spec[i + 3]
    nx, ny = int(spec[i + 4]), int(spec[i + 5])
    gx = min(max((x - x0) / dx, 0.0), nx - 1.0)
    gy = min(max((y - y0) / dy, 0.0), ny - 1.0)
    ix = min(int(gx), nx - 2)
    iy = min(int(gy), ny - 2)
    fx, fy = gx - ix, gy - iy
    b = i + 6
    v00 = spec[b + iy * nx + ix]
    v01 = spec[b + iy * nx + ix + 1]
    v10 = spec[b + (iy + 1) * nx + ix]
    v11 = spec[b + (iy + 1) * nx + ix + 1]
    return (v00 * (1 - fx) + v01 * fx) * (1 - fy) + (v10 * (1 - fx) + v11 * fx) * fy


@kernel
def _schedule_shift(spec: NDArray, j: int, n: int, mode: int, t: float) -> tuple[float, float]:
    """Shift of a moving component at time ``t``: jump to each waypoint at its time, or move
    linearly between waypoints (clamped at both ends).
    """
    if t <= spec[j]:
        return spec[j + 1], spec[j + 2]
    for k in range(1, n):
        tk = spec[j + 3 * k]
        if t < tk:
            if mode == MODE_JUMP:
                return spec[j + 3 * (k - 1) + 1], spec[j + 3 * (k - 1) + 2]
            tp = spec[j + 3 * (k - 1)]
            w = (t - tp) / (tk - tp)
            return (
                (1 - w) * spec[j + 3 * (k - 1) + 1] + w * spec[j + 3 * k + 1],
                (1 - w) * spec[j + 3 * (k - 1) + 2] + w * spec[j + 3 * k + 2],
            )
    return spec[j + 3 * (n - 1) + 1], spec[j + 3 * (n - 1) + 2]


@kernel
def field_value_kernel(spec: NDArray, x: float, y: float, t: float) -> float:
    """Value of the field described by ``spec`` at ``(x, y)`` and time ``t``."""
    n, shade = int(spec[0]), int(spec[1])  # shade: where the obstacles that cast shadows are
    i = 2
    total = 0.0
    for _ in range(n):
        kind = int(spec[i])
        scale = spec[i + 1]
        n_way = int(spec[i + 3])
        j = i + 4
        px, py, sx, sy = x, y, 0.0, 0.0
        if n_way > 0:
            sx, sy = _schedule_shift(spec, j, n_way, int(spec[i + 2]), t)
            px, py = x - sx, y - sy
        j += 3 * n_way
        n_params = int(spec[j])
        j += 1
        if kind == KIND_QUADRATIC:
            v = _quadratic_value(spec, j, px, py)
        elif kind == KIND_LIGHT:  # point light at height H: I cos(angle) / d^2 = I H / d^3
            dx, dy, hh = px - spec[j + 1], py - spec[j + 2], spec[j + 3]
            d2 = dx * dx + dy * dy + hh * hh
            v = spec[j] * hh / (d2 * math.sqrt(d2))
            if shade > 0 and occluded(spec, shade, spec[j + 1] + sx, spec[j + 2] + sy, hh, x, y):
                v = 0.0  # the direct light is blocked; ambient (a constant part) is not
        elif kind == KIND_GAUSSIAN:
            ux = (px - spec[j + 1]) / spec[j + 3]
            uy = (py - spec[j + 2]) / spec[j + 4]
            v = spec[j] * math.exp(-0.5 * (ux * ux + uy * uy))
        elif kind == KIND_CONSTANT:
            v = spec[j]
        elif kind == KIND_MAP:
            v = _map_value(spec, j, px, py)
        else:
            return np.nan
        total += scale * v
        i = j + n_params
    return total


@alloc_kernel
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


# The ranges that keep a world physical (and every reading far from overflow): positions
# within 10 km, levels and gains within 1e6 of the sensor's unit.
EXTENT = 1e4  # m
LEVEL = 1e6


def _point(owner: str, name: str, value: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(value, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)) or np.any(np.abs(p) > EXTENT):
        raise ParameterError(owner, name, value, f"two finite numbers within {EXTENT:g} m")
    return p


def _positive(owner: str, name: str, value: float, unit: str = "", high: float = LEVEL) -> float:
    if not (math.isfinite(value) and 0 < value <= high):
        raise ParameterError(owner, name, value, f"a finite number > 0 and <= {high:g}{unit}")
    return float(value)


def _level(owner: str, name: str, value: float, low: float = -LEVEL) -> float:
    if not (math.isfinite(value) and low <= value <= LEVEL):
        raise ParameterError(owner, name, value, f"a finite number from {low:g} to {LEVEL:g}")
    return float(value)


class Component:
    """One primitive of a flattened field: kind, parameters, scale and an optional schedule."""

    def __init__(
        self,
        kind: int,
        params: list[float],
        scale: float = 1.0,
        schedule: tuple[int, NDArray] | None = None,
    ) -> None:
        self.kind, self.params, self.scale, self.schedule = kind, params, scale, schedule

    def flat(self) -> list[float]:
        mode, way = self.schedule if self.schedule is not None else (MODE_JUMP, np.zeros((0, 3)))
        return [
            float(self.kind),
            self.scale,
            float(mode),
            float(len(way)),
            *way.ravel().tolist(),
            float(len(self.params)),
            *self.params,
        ]


class Field(ABC):
    """A scalar field ``f(p, t)`` to be maximised."""

    def value(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64] | float:
        """Field value at one position ``(2,)`` or many ``(n, 2)`` at time ``t`` (s)."""
        p = _as_points(points)
        out = _field_values(
            self.kernel_spec(),
            np.ascontiguousarray(p[:, 0]),
            np.ascontiguousarray(p[:, 1]),
            float(t),
        )
        return float(out[0]) if np.ndim(points) == 1 else out

    def gradient(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """Gradient ``∇f`` at ``(2,)`` or ``(n, 2)`` positions (for analysis only): central
        differences of :meth:`value`, unless a field knows better.
        """
        p = _as_points(points)
        h = 1e-6
        g = np.column_stack(
            [
                (np.asarray(self.value(p + h * e, t)) - np.asarray(self.value(p - h * e, t)))
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        return g[0] if np.ndim(points) == 1 else g

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        """Position of the maximum at time ``t`` (for metrics only): the best of the
        components' own peaks, refined numerically.
        """
        cands = self.candidates(t)
        vals = np.asarray(self.value(cands, t))
        best = cands[int(np.argmax(vals))]
        res = minimize(
            lambda q: -self.value(q, t),
            best,
            method="Nelder-Mead",
            options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 2000},
        )
        return res.x if -res.fun >= vals.max() else best

    def source_track(self, times: NDArray) -> NDArray[np.float64]:
        """Source position at each time: ``(2,)`` for a fixed source, else ``(n, 2)``."""
        return self.source_position(float(times[0]) if len(times) else 0.0)

    @property
    def moving(self) -> bool:
        return False

    def varies(self) -> bool:
        """Whether the field has a source to seek (a map of one value has none)."""
        return True

    def kernel_spec(self) -> NDArray[np.float64]:
        """Flat spec array for :func:`field_value_kernel` (built once: a field does not change,
        and a large map's spec is millions of numbers).
        """
        spec = self.__dict__.get("_spec")
        if spec is None:
            comps = self.components()
            out = [float(len(comps)), 0.0]
            for c in comps:
                out.extend(c.flat())
            shade = self.shadows()
            if shade is not None:
                out[1] = float(len(out))
                out.extend(shade.tolist())
            spec = self.__dict__["_spec"] = np.array(out)
        return spec

    def shadows(self) -> NDArray[np.float64] | None:
        """The obstacles (their kernel array) whose shadows the field's lights cast; none."""
        return None

    @abstractmethod
    def components(self) -> list[Component]:
        """The field as a list of primitive components."""

    @abstractmethod
    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        """Points ``(n, 2)`` where the maximum may be (each primitive's own peak)."""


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

    def __init__(
        self,
        peak: float = 10.0,
        center: Sequence[float] = (1.0, 1.0),
        curvature: ArrayLike = (1.0, 3.0),
    ) -> None:
        c = _point("QuadraticField", "center", center)
        h = np.asarray(curvature, dtype=float)
        if h.shape == (2,):
            h = np.diag(h)
        if (
            h.shape != (2, 2)
            or not np.all(np.isfinite(h))
            or np.any(np.abs(h) > LEVEL)
            or not np.allclose(h, h.T)
        ):
            raise ParameterError(
                "QuadraticField",
                "curvature",
                curvature,
                f"two positive numbers or a symmetric positive-definite 2x2 matrix, entries "
                f"within {LEVEL:g}",
            )
        if np.any(np.linalg.eigvalsh(h) <= 0):
            raise ParameterError(
                "QuadraticField",
                "curvature",
                curvature,
                "positive definite (the peak must be a strict maximum)",
            )
        self.peak = _level("QuadraticField", "peak", peak)
        self.center = c
        self.hessian = h  # Hessian of -f

    def gradient(self, points: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        p = _as_points(points)
        g = -(p - self.center) @ self.hessian.T
        return g[0] if np.ndim(points) == 1 else g

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center.copy()

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center[None, :].copy()

    def components(self) -> list[Component]:
        h = self.hessian
        return [Component(KIND_QUADRATIC, [self.peak, *self.center, h[0, 0], h[0, 1], h[1, 1]])]

    def __repr__(self) -> str:
        return (
            f"QuadraticField(peak={self.peak}, center={self.center.tolist()}, "
            f"curvature={self.hessian.tolist()})"
        )


class GaussianField(Field):
    """``f(p) = peak exp(-((x - cx)^2 / sx^2 + (y - cy)^2 / sy^2) / 2)``: a Gaussian plume."""

    def __init__(
        self,
        peak: float = 1.0,
        center: Sequence[float] = (0.0, 0.0),
        sigma: float | Sequence[float] = 0.5,
    ) -> None:
        s = np.broadcast_to(np.asarray(sigma, dtype=float), (2,)).copy()
        for v in s:
            _positive("GaussianField", "sigma", float(v), " m", EXTENT)
        _positive("GaussianField", "peak", peak)
        self.peak, self.center, self.sigma = (
            float(peak),
            _point("GaussianField", "center", center),
            s,
        )

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center.copy()

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center[None, :].copy()

    def components(self) -> list[Component]:
        return [Component(KIND_GAUSSIAN, [self.peak, *self.center, *self.sigma])]


class LightField(Field):
    """Illuminance on the floor under a point light of intensity ``I`` at height ``H`` (m).

    The light is above ``center``: inverse-square falloff with the cosine of the incidence
    angle,

        E(p) = I cos(angle) / d^2 = I H / (|p - c|^2 + H^2)^(3/2),

    plus a uniform ``ambient`` level. The peak, ``I / H^2 + ambient``, is under the light.
    """

    def __init__(
        self,
        intensity: float = 1.0,
        center: Sequence[float] = (0.0, 0.0),
        height: float = 0.5,
        ambient: float = 0.0,
    ) -> None:
        self.intensity = _positive("LightField", "intensity", intensity)
        self.center = _point("LightField", "center", center)
        self.height = _positive("LightField", "height", height, " m", 100.0)
        # (compared as a product: a height whose square underflows to 0 is too bright, not a
        # division by zero)
        if self.intensity > LEVEL * self.height**2:
            peak = self.intensity / self.height**2 if self.height**2 > 0 else math.inf
            raise ParameterError(
                "LightField",
                "intensity",
                intensity,
                f"a peak intensity / height^2 of at most {LEVEL:g} (this light gives "
                f"{peak:g} under it)",
            )
        self.ambient = _level("LightField", "ambient", ambient, 0.0)

    @property
    def peak(self) -> float:
        return self.intensity / self.height**2 + self.ambient

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center.copy()

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.center[None, :].copy()

    def components(self) -> list[Component]:
        comps = [Component(KIND_LIGHT, [self.intensity, *self.center, self.height])]
        if self.ambient:
            comps.append(Component(KIND_CONSTANT, [self.ambient]))
        return comps


MAX_MAP_CELLS = 10**8  # 800 MB of float64: a map of a room at 1 mm is 10^7


def _read_npy(path: Path) -> NDArray:
    """A ``.npy`` file's array, its header checked before any data is allocated (a header can
    claim any shape).
    """
    size = path.stat().st_size
    try:
        with path.open("rb") as fh:
            version = np.lib.format.read_magic(fh)
            read = (
                np.lib.format.read_array_header_1_0
                if version == (1, 0)
                else np.lib.format.read_array_header_2_0
            )
            shape, _, dtype = read(fh)
            offset = fh.tell()
    except (ValueError, OSError, SyntaxError) as exc:
        raise ParameterError(
            "MapField", "path", str(path), f"a .npy file with a valid header ({exc})"
        ) from None
    cells = int(np.prod(shape, dtype=object))
    if cells > MAX_MAP_CELLS:
        raise ParameterError(
            "MapField", "path", f"{path} of shape {shape}", f"at most {MAX_MAP_CELLS:.0e} cells"
        )
    if offset + cells * dtype.itemsize > size:
        raise ParameterError(
            "MapField",
            "path",
            f"{path}: its header claims {shape} of {dtype}, {cells * dtype.itemsize} bytes, "
            f"but the file has {size - offset}",
            "a complete .npy file",
        )
    return np.load(path, allow_pickle=False)


class MapField(Field):
    """A measured map: values on a regular grid, bilinear in between, clamped at the edges.

    ``values[iy, ix]`` is the value at ``(origin_x + ix * spacing_x, origin_y + iy * spacing_y)``.
    """

    def __init__(
        self,
        values: ArrayLike,
        origin: Sequence[float] = (0.0, 0.0),
        spacing: float | Sequence[float] = 0.1,
        source: str = "<array>",
    ) -> None:
        raw = np.asarray(values)
        if raw.dtype.kind not in "fiu":  # complex parts would be dropped, booleans are no data
            raise ParameterError(
                "MapField",
                "values",
                f"{source} of dtype {raw.dtype}",
                "real numbers (float or integer), not complex, boolean or text",
            )
        v = raw.astype(float)
        if v.ndim != 2 or v.shape[0] < 2 or v.shape[1] < 2:
            raise ParameterError(
                "MapField",
                "values",
                f"{source} with shape {v.shape}",
                "a 2-D grid of at least 2 x 2 cells (rows = y, columns = x)",
            )
        bad = np.argwhere(~np.isfinite(v))
        if bad.size:
            iy, ix = bad[0]
            raise ParameterError(
                "MapField",
                "values",
                f"{source}: cell row {iy}, column {ix} is {v[iy, ix]}",
                f"finite numbers in every cell (fill the {len(bad)} missing cells)",
            )
        if np.any(np.abs(v) > 1e12):
            raise ParameterError(
                "MapField",
                "values",
                f"{source}: a cell of {np.max(np.abs(v)):g}",
                "cells within 1e12",
            )

        sp = np.broadcast_to(np.asarray(spacing, dtype=float), (2,)).copy()
        for s in sp:
            _positive("MapField", "spacing", float(s), " m", 1e3)
        self.values, self.origin, self.spacing = v, _point("MapField", "origin", origin), sp
        self.source = source

    @classmethod
    def from_file(
        cls,
        path: str | Path,
        origin: Sequence[float] = (0.0, 0.0),
        spacing: float | Sequence[float] = 0.1,
    ) -> MapField:
        """Load a grid from ``.npy`` or ``.csv`` (comma-separated, one row per y)."""
        path = Path(path)
        if not path.is_file():
            raise ParameterError("MapField", "path", str(path), "an existing .csv or .npy file")
        if path.suffix == ".npy":
            data = _read_npy(path)
        elif path.suffix == ".csv":
            try:
                data = np.genfromtxt(path, delimiter=",", dtype=float)
            except ValueError as exc:
                raise ParameterError(
                    "MapField", "path", str(path), f"a rectangular CSV of numbers ({exc})"
                ) from None
        else:
            raise ParameterError("MapField", "path", str(path), "a .csv or .npy file")
        return cls(data, origin, spacing, source=str(path))

    def varies(self) -> bool:
        return float(np.ptp(self.values)) > 1e-12 * max(1.0, float(np.max(np.abs(self.values))))

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        iy, ix = np.unravel_index(int(np.argmax(self.values)), self.values.shape)
        return (self.origin + self.spacing * np.array([ix, iy]))[None, :]

    def components(self) -> list[Component]:
        ny, nx = self.values.shape
        return [
            Component(
                KIND_MAP,
                [*self.origin, *self.spacing, float(nx), float(ny), *self.values.ravel().tolist()],
            )
        ]


MAX_COMPONENTS = 256


class SumField(Field):
    """The sum of several fields (several sources, a source plus a background...)."""

    def __init__(self, fields: Sequence[Field]) -> None:
        if not fields:
            raise ParameterError("SumField", "fields", fields, "at least one field")
        self.fields = list(fields)
        parts = len(self.components())
        if parts > MAX_COMPONENTS:  # each sample evaluates every part: the run would crawl
            raise ParameterError(
                "SumField",
                "fields",
                f"a sum of {parts} parts",
                f"at most {MAX_COMPONENTS} (a field of many parts belongs in a map file)",
            )

    @property
    def moving(self) -> bool:
        return any(f.moving for f in self.fields)

    def varies(self) -> bool:
        return any(f.varies() for f in self.fields)

    def source_track(self, times: NDArray) -> NDArray[np.float64]:
        if not self.moving:
            return self.source_position(float(times[0]) if len(times) else 0.0)
        return np.array([self.source_position(float(t)) for t in times])

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return np.vstack([f.candidates(t) for f in self.fields])

    def components(self) -> list[Component]:
        return [c for f in self.fields for c in f.components()]


class _WrappedField(Field):
    """A field made from another, ``self.field``: its source, its motion and whether it varies
    are the other's.
    """

    field: Field

    @property
    def moving(self) -> bool:
        return self.field.moving

    def varies(self) -> bool:
        return self.field.varies()

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.field.source_position(t)

    def source_track(self, times: NDArray) -> NDArray[np.float64]:
        return self.field.source_track(times)

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.field.candidates(t)


class ScaledField(_WrappedField):
    """``scale * f + offset``: units, gains and normalised intensity (scale must be > 0, so the
    source stays a maximum).
    """

    def __init__(self, field: Field, scale: float = 1.0, offset: float = 0.0) -> None:
        self.field = field
        self.scale = _positive("ScaledField", "scale", scale)
        self.offset = _level("ScaledField", "offset", offset)

    def components(self) -> list[Component]:
        comps = [
            Component(c.kind, c.params, c.scale * self.scale, c.schedule)
            for c in self.field.components()
        ]
        if self.offset:
            comps.append(Component(KIND_CONSTANT, [self.offset]))
        return comps


class MovingSource(Field):
    """A field carried along a schedule of positions: at ``times[k]`` the field's source is at
    ``positions[k]``; in between it stays put (``mode="jump"``, a source moved by hand) or moves
    in a straight line (``mode="linear"``). ``positions[0]`` is where ``field`` has its source.
    """

    def __init__(
        self, field: Field, times: Sequence[float], positions: ArrayLike, mode: str = "jump"
    ) -> None:
        t = np.asarray(times, dtype=float)
        pos = np.asarray(positions, dtype=float)
        if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(t < 0):
            raise ParameterError(
                "MovingSource", "times", times, "one or more finite times >= 0 (s)"
            )
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise ParameterError(
                "MovingSource",
                "times",
                times,
                f"strictly increasing times (entry {k + 1} = {t[k + 1]} does "
                f"not come after entry {k} = {t[k]})",
            )
        if pos.shape != (t.size, 2) or not np.all(np.isfinite(pos)) or np.any(abs(pos) > EXTENT):
            raise ParameterError(
                "MovingSource",
                "positions",
                positions,
                f"{t.size} finite (x, y) pairs within {EXTENT:g} m, one per time",
            )
        if mode not in ("jump", "linear"):
            raise ParameterError("MovingSource", "mode", mode, "'jump' or 'linear'")
        if field.moving:
            raise ParameterError(
                "MovingSource",
                "field",
                field,
                "a field that does not move already (give one schedule)",
            )
        self.field, self.times, self.positions, self.mode = field, t, pos, mode
        self._shift = np.column_stack([t, pos - pos[0]])

    @property
    def moving(self) -> bool:
        return True

    def varies(self) -> bool:
        return self.field.varies()

    def shift(self, t: float) -> NDArray[np.float64]:
        """How far the field has moved by time ``t`` (m)."""
        return np.array(
            _schedule_shift(
                self._shift.ravel(),
                0,
                len(self.times),
                MODE_JUMP if self.mode == "jump" else MODE_LINEAR,
                float(t),
            )
        )

    def source_position(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.field.source_position(t) + self.shift(t)

    def source_track(self, times: NDArray) -> NDArray[np.float64]:
        base = self.field.source_position(0.0)
        return np.array([base + self.shift(float(t)) for t in times])

    def candidates(self, t: float = 0.0) -> NDArray[np.float64]:
        return self.field.candidates(t) + self.shift(t)

    def components(self) -> list[Component]:
        mode = MODE_JUMP if self.mode == "jump" else MODE_LINEAR
        return [
            Component(c.kind, c.params, c.scale, (mode, self._shift))
            for c in self.field.components()
        ]


class ShadowedField(_WrappedField):
    """``field`` among ``obstacles``: each light's direct part is blocked where the line from
    the lamp to the floor point passes through an obstacle below its height (the occlusion of
    Webots' light sensor); ambient light, and every field that is not a light, is not blocked.
    The source is still the lamp's own floor point.
    """

    def __init__(self, field: Field, obstacles: Obstacles) -> None:
        self.field, self.obstacles = field, obstacles

    def shadows(self) -> NDArray[np.float64] | None:
        return self.obstacles.kernel_config() if len(self.obstacles) else None

    def components(self) -> list[Component]:
        return self.field.components()
