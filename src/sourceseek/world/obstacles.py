"""Obstacles on the floor: walls, boxes, circles and polygons, each with a height.

Each obstacle is validated with shapely (a polygon that crosses itself, a zero size, a NaN) and
becomes, for the compiled kernels, one flat array (:meth:`Obstacles.kernel_config`): its
outline as a closed polygon (a box, a polygon, a wall's rectangle) or a circle, and its height.
The kernels here answer the two questions the simulator asks: how far a point is from the
nearest obstacle (negative inside one), and where along a straight move a disc first touches one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from .._jit import kernel
from ..errors import ParameterError

KINDS = ("box", "circle", "polygon", "wall")
MAX_VERTICES = 256  # per polygon
EXTENT = 1e4  # m, as fields' positions

# the kernel array: [n_polygons, n_circles, then per polygon: n, height, its bounding circle
# (cx, cy, r: the kernels skip a polygon whose circle is out of reach), x0, y0, ..., then per
# circle: cx, cy, r, height]
POLY_HEAD = 5
NO_OBSTACLES = np.zeros(2)


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: its kind, its outline (``(n, 2)`` vertices, or centre and radius for a
    circle) and its height (m; ``inf``: floor to ceiling).
    """

    kind: str
    vertices: NDArray[np.float64] | None
    center: tuple[float, float] | None
    radius: float | None
    height: float

    @property
    def shape(self) -> shapely.Geometry:
        """The footprint as a shapely geometry (a circle as a 64-gon, for drawing and checks)."""
        if self.vertices is not None:
            return shapely.Polygon(self.vertices)
        assert self.center is not None and self.radius is not None
        return shapely.Point(self.center).buffer(self.radius, quad_segs=16)


def _finite(owner: str, name: str, value: object, n: int) -> NDArray[np.float64]:
    try:
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(owner, name, value, f"{n} numbers") from None
    if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(np.abs(a) > EXTENT):
        raise ParameterError(owner, name, value, f"{n} finite numbers within {EXTENT:g} m")
    return a


def _height(owner: str, height: float) -> float:
    if not (isinstance(height, int | float) and height > 0 and not math.isnan(height)):
        raise ParameterError(owner, "height", height, "a number > 0 (m), or inf: to the ceiling")
    return float(height)


def _polygon(owner: str, vertices: NDArray[np.float64], height: float, kind: str) -> Obstacle:
    outline = shapely.Polygon(vertices)
    if not outline.is_valid:
        raise ParameterError(
            owner,
            "points",
            vertices.tolist(),
            f"a simple polygon, its edges crossing nowhere ({shapely.is_valid_reason(outline)})",
        )
    if outline.area < 1e-8:
        raise ParameterError(owner, "points", vertices.tolist(), "a polygon with an area")
    if not outline.exterior.is_ccw:  # one winding for the kernels: counter-clockwise
        vertices = vertices[::-1].copy()
    return Obstacle(kind, vertices, None, None, _height(owner, height))


def box(
    center: Sequence[float], size: Sequence[float], yaw: float = 0.0, height: float = math.inf
) -> Obstacle:
    """A rectangle of ``size = (length, width)`` (m) about ``center``, turned by ``yaw`` (rad)."""
    c = _finite("box", "center", center, 2)
    sz = _finite("box", "size", size, 2)
    if np.any(sz <= 0):
        raise ParameterError("box", "size", list(size), "two lengths > 0 (m)")
    if not math.isfinite(yaw):
        raise ParameterError("box", "yaw", yaw, "a finite angle (rad)")
    hx, hy = sz / 2
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return _polygon("box", corners @ rot.T + c, height, "box")


def circle(center: Sequence[float], radius: float, height: float = math.inf) -> Obstacle:
    """A disc (a table leg, a bin) of ``radius`` (m)."""
    c = _finite("circle", "center", center, 2)
    if not (isinstance(radius, int | float) and math.isfinite(radius) and 0 < radius <= EXTENT):
        raise ParameterError("circle", "radius", radius, f"a number > 0 and <= {EXTENT:g} (m)")
    return Obstacle(
        "circle", None, (float(c[0]), float(c[1])), float(radius), _height("circle", height)
    )


def polygon(
    points: Sequence[Sequence[float]] | NDArray[np.float64],
    height: float = math.inf,
    max_vertices: int = MAX_VERTICES,
) -> Obstacle:
    """A simple polygon of 3 to ``max_vertices`` vertices (either winding)."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("polygon", "points", points, "[[x, y], ...] numbers") from None
    if p.ndim != 2 or p.shape[1] != 2 or not 3 <= len(p) <= max_vertices:
        raise ParameterError("polygon", "points", points, f"3 to {max_vertices} [x, y] pairs")
    if not np.all(np.isfinite(p)) or np.any(np.abs(p) > EXTENT):
        raise ParameterError("polygon", "points", points, f"finite vertices within {EXTENT:g} m")
    return _polygon("polygon", p, height, "polygon")


def wall(
    start: Sequence[float], end: Sequence[float], thickness: float = 0.05, height: float = math.inf
) -> Obstacle:
    """A straight wall from ``start`` to ``end`` (its centre line), ``thickness`` m thick."""
    a = _finite("wall", "from", start, 2)
    b = _finite("wall", "to", end, 2)
    length = float(np.hypot(*(b - a)))
    if length <= 0:
        raise ParameterError("wall", "to", list(end), "a point other than its start")
    if not (isinstance(thickness, int | float) and math.isfinite(thickness) and thickness > 0):
        raise ParameterError("wall", "thickness", thickness, "a number > 0 (m)")
    d = (b - a) / length
    n = np.array([-d[1], d[0]]) * thickness / 2
    return _polygon("wall", np.array([a - n, b - n, b + n, a + n]), height, "wall")


class Obstacles:
    """The obstacles of a world, and their array for the kernels."""

    def __init__(self, items: Sequence[Obstacle] = ()) -> None:
        self.items = list(items)
        self._cfg = self._pack()

    def __len__(self) -> int:
        return len(self.items)

    def union(self) -> shapely.Geometry:
        """Every footprint together (for drawing, and for what is free)."""
        return shapely.union_all([o.shape for o in self.items])

    def _pack(self) -> NDArray[np.float64]:
        polys = [o for o in self.items if o.vertices is not None]
        circles = [o for o in self.items if o.vertices is None]
        parts: list[float] = [float(len(polys)), float(len(circles))]
        for o in polys:
            assert o.vertices is not None
            centre = o.vertices.mean(axis=0)
            reach = float(np.max(np.hypot(*(o.vertices - centre).T)))
            parts += [float(len(o.vertices)), o.height, *centre.tolist(), reach]
            parts += o.vertices.reshape(-1).tolist()
        for o in circles:
            assert o.center is not None and o.radius is not None
            parts += [*o.center, o.radius, o.height]
        return np.asarray(parts, dtype=float)

    def kernel_config(self) -> NDArray[np.float64]:
        """The flat array the kernels read (``NO_OBSTACLES`` for none)."""
        return self._cfg

    def clearance(self, x: float, y: float) -> float:
        """Distance from ``(x, y)`` to the nearest obstacle (m): negative inside one, inf with
        none.
        """
        return float(clearance(self._cfg, 0, x, y))


@kernel
def _inside(obs: NDArray, v: int, n: int, x: float, y: float) -> bool:
    inside = False
    for k in range(n):
        ax, ay = obs[v + 2 * k], obs[v + 2 * k + 1]
        j = (k + 1) % n
        bx, by = obs[v + 2 * j], obs[v + 2 * j + 1]
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


@kernel
def _cross(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@kernel
def _segments_meet(
    px: float, py: float, qx: float, qy: float, ax: float, ay: float, bx: float, by: float
) -> bool:
    d1, d2 = _cross(ax, ay, bx, by, px, py), _cross(ax, ay, bx, by, qx, qy)
    d3, d4 = _cross(px, py, qx, qy, ax, ay), _cross(px, py, qx, qy, bx, by)
    return ((d1 > 0.0) != (d2 > 0.0)) and ((d3 > 0.0) != (d4 > 0.0))


@kernel
def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / den if den > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    ex, ey = ax + t * dx - px, ay + t * dy - py
    return math.sqrt(ex * ex + ey * ey)


@kernel
def clearance(obs: NDArray, base: int, x: float, y: float) -> float:
    """Signed distance from ``(x, y)`` to the nearest obstacle of the array at ``obs[base:]``
    (m): negative inside one; inf when there are none.
    """
    n_poly, n_circ = int(obs[base]), int(obs[base + 1])
    best = math.inf
    i = base + 2
    for _ in range(n_poly):
        n = int(obs[i])
        v = i + POLY_HEAD
        if math.hypot(x - obs[i + 2], y - obs[i + 3]) - obs[i + 4] > best:
            i = v + 2 * n  # its bounding circle is farther than the nearest so far
            continue
        d = math.inf
        for k in range(n):
            j = (k + 1) % n
            d = min(
                d,
                _segment_distance(
                    x, y, obs[v + 2 * k], obs[v + 2 * k + 1], obs[v + 2 * j], obs[v + 2 * j + 1]
                ),
            )
        best = min(best, -d if _inside(obs, v, n, x, y) else d)
        i = v + 2 * n
    for _ in range(n_circ):
        cx, cy, r = obs[i], obs[i + 1], obs[i + 2]
        best = min(best, math.hypot(x - cx, y - cy) - r)
        i += 4
    return best


@kernel
def blocked_move(
    obs: NDArray, base: int, radius: float, x0: float, y0: float, x1: float, y1: float
) -> tuple[float, float, bool, float]:
    """Where a disc of ``radius`` moving straight from ``(x0, y0)`` to ``(x1, y1)`` ends: the
    whole move when its swept path keeps clear, else the point where it first touches an
    obstacle (conservative advancement: each step is the clearance itself, so it never enters
    one; to within 1e-9 m). A disc that starts touching may move only away. Returns
    ``(x, y, blocked, clearance at the start)``.
    """
    dx, dy = x1 - x0, y1 - y0
    length = math.sqrt(dx * dx + dy * dy)
    c0 = clearance(obs, base, x0, y0) - radius
    if length == 0.0 or c0 >= length:
        return x1, y1, False, c0
    if c0 <= CONTACT:  # touching: away (the far end clearer) or not at all
        if clearance(obs, base, x1, y1) - radius > c0:
            return x1, y1, False, c0
        return x0, y0, True, c0
    t = 0.0
    for _ in range(200):
        c = clearance(obs, base, x0 + t * dx, y0 + t * dy) - radius
        if c >= (1.0 - t) * length:
            return x1, y1, False, c0
        if c <= CONTACT:
            break
        t += c / length
    return x0 + t * dx, y0 + t * dy, True, c0


CONTACT = 1e-9  # m: a disc this close to an obstacle is stopped against it
TOUCH = 1e-6  # m: a disc this close touches it (a contact begins when it comes this close)


@kernel
def occluded(
    obs: NDArray, base: int, lx: float, ly: float, lh: float, px: float, py: float
) -> bool:
    """Whether the straight line from a lamp at ``(lx, ly)``, ``lh`` m up, to the floor point
    ``(px, py)`` passes through an obstacle of ``obs[base:]`` below the obstacle's height: the
    part of the line that is lower than an obstacle of height ``h`` is the floor segment from
    ``p`` to ``p + min(1, h / lh) (l - p)``, blocked where it meets the footprint.
    """
    n_poly, n_circ = int(obs[base]), int(obs[base + 1])
    i = base + 2
    for _ in range(n_poly):
        n, h = int(obs[i]), obs[i + 1]
        v = i + POLY_HEAD
        s = 1.0 if h >= lh else h / lh
        qx, qy = px + s * (lx - px), py + s * (ly - py)
        if _segment_distance(obs[i + 2], obs[i + 3], px, py, qx, qy) > obs[i + 4]:
            i = v + 2 * n  # the segment misses its bounding circle
            continue
        if _inside(obs, v, n, px, py) or _inside(obs, v, n, qx, qy):
            return True
        for k in range(n):
            j = (k + 1) % n
            if _segments_meet(
                px,
                py,
                qx,
                qy,
                obs[v + 2 * k],
                obs[v + 2 * k + 1],
                obs[v + 2 * j],
                obs[v + 2 * j + 1],
            ):
                return True
        i = v + 2 * n
    for _ in range(n_circ):
        cx, cy, r, h = obs[i], obs[i + 1], obs[i + 2], obs[i + 3]
        s = 1.0 if h >= lh else h / lh
        if _segment_distance(cx, cy, px, py, px + s * (lx - px), py + s * (ly - py)) < r:
            return True
        i += 4
    return False
