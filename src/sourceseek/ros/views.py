"""What the controller node shows live: markers and a path for RViz or Foxglove, and its health on
``/diagnostics``. Plain numbers in, messages out; the node decides when to publish (on the wall
clock, a few times a second, off the path from reading to Twist).

Markers, in the pose topic's frame (namespace ``sourceseek``): the path so far (``path``), the
design's gradient estimate as an arrow from the robot (``gradient``, for designs that estimate
one; its length grows with the estimate's size, up to ``ARROW_MAX``), the dither amplitude as a
ring around the robot (``dither``: its radius is the amplitude ``a`` numerically, and shrinks to
nothing as the design stops), the workspace fence (``fence``) and the state as text (``state``).

The simulated robot shows its world (namespace ``sourceseek_world``): each obstacle's outline at
the floor, a circle as a cylinder (:func:`obstacle_markers`), and the latest scan's returns as
points in the world frame (:func:`scan_points_marker`), which a viewer can draw without the
transforms to ``base_scan``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path as PathMsg
from numpy.typing import NDArray
from visualization_msgs.msg import Marker, MarkerArray

from ..world.obstacles import Obstacles
from .messages import set_pose

NAMESPACE = "sourceseek"
PATH_STEP = 0.01  # m the robot moves before the path gets a new point
PATH_MAX = 4000  # points kept; beyond, every other one is dropped (the shape stays)
ARROW_MAX = 0.5  # m: the longest gradient arrow
RING_POINTS = 48

MARKER_IDS = {"path": 0, "gradient": 1, "dither": 2, "fence": 3, "state": 4, "safety": 5}
# the safety layer's keep circle, by what it did at the last step (safety.barrier.STATUS)
LAYER_COLOURS = {
    "free": (0.3, 0.8, 0.3),
    "changed": (1.0, 0.8, 0.0),
    "stopped": (1.0, 0.2, 0.1),
    "blind": (0.6, 0.0, 0.8),
}


@dataclass
class Trail:
    """The robot's path so far, thinned to ``PATH_STEP`` and at most ``PATH_MAX`` points."""

    points: list[tuple[float, float, float]] = field(default_factory=list)  # x, y, heading

    def add(self, x: float, y: float, heading: float) -> None:
        if self.points:
            px, py, _ = self.points[-1]
            if math.hypot(x - px, y - py) < PATH_STEP:
                return
        self.points.append((x, y, heading))
        if len(self.points) > PATH_MAX:
            self.points = self.points[::2]

    def clear(self) -> None:
        self.points.clear()


def _color(marker: Marker, r: float, g: float, b: float, a: float = 1.0) -> None:
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = r, g, b, a


def _marker(kind: str, mtype: int, frame: str, stamp: Any) -> Marker:
    m = Marker()
    m.header.frame_id, m.header.stamp = frame, stamp
    m.ns, m.id, m.type, m.action = NAMESPACE, MARKER_IDS[kind], mtype, Marker.ADD
    m.pose.orientation.w = 1.0
    return m


def _deleted(kind: str, frame: str, stamp: Any) -> Marker:
    m = _marker(kind, Marker.ARROW, frame, stamp)
    m.action = Marker.DELETE
    return m


WORLD_NAMESPACE = "sourceseek_world"
SHOWN_HEIGHT = 0.5  # m: how tall a floor-to-ceiling obstacle is drawn


def obstacle_markers(obstacles: Obstacles, frame: str, stamp: Any) -> MarkerArray:
    """The obstacles as markers: outlines (``LINE_STRIP``) and circles (``CYLINDER``)."""
    out = MarkerArray()
    for i, o in enumerate(obstacles.items):
        m = Marker()
        m.header.frame_id, m.header.stamp = frame, stamp
        m.ns, m.id, m.action = WORLD_NAMESPACE, i, Marker.ADD
        m.pose.orientation.w = 1.0
        height = o.height if math.isfinite(o.height) else SHOWN_HEIGHT
        if o.vertices is None:
            assert o.center is not None and o.radius is not None
            m.type = Marker.CYLINDER
            m.pose.position.x, m.pose.position.y = o.center
            m.pose.position.z = height / 2
            m.scale.x = m.scale.y = 2 * o.radius
            m.scale.z = height
            _color(m, 0.6, 0.45, 0.3, 0.9)
        else:
            m.type = Marker.LINE_STRIP
            ring = [*o.vertices.tolist(), o.vertices[0].tolist()]
            m.points = [Point(x=float(x), y=float(y)) for x, y in ring]
            m.scale.x = 0.02
            _color(m, 0.6, 0.45, 0.3)
        out.markers.append(m)
    return out


def scan_points_marker(points: NDArray[np.float64], frame: str, stamp: Any) -> Marker:
    """A scan's returns (world points) as one ``POINTS`` marker (an id no obstacle has)."""
    m = Marker()
    m.header.frame_id, m.header.stamp = frame, stamp
    m.ns, m.id, m.type, m.action = WORLD_NAMESPACE, 1_000_000, Marker.POINTS, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = 0.02
    m.points = [Point(x=float(x), y=float(y)) for x, y in points]
    _color(m, 1.0, 0.1, 0.1)
    return m


def path_message(trail: Trail, frame: str, stamp: Any) -> PathMsg:
    """The path so far as ``nav_msgs/Path``."""
    msg = PathMsg()
    msg.header.frame_id, msg.header.stamp = frame, stamp
    for x, y, th in trail.points:
        p = PoseStamped()
        p.header.frame_id, p.header.stamp = frame, stamp
        set_pose(p.pose, x, y, th)
        msg.poses.append(p)
    return msg


def markers(
    *,
    frame: str,
    stamp: Any,
    trail: Trail,
    position: tuple[float, float] | None,
    gradient: tuple[float, float] | None,
    amplitude: float | None,
    fence: Sequence[Sequence[float]] | None,
    state: str,
    layer: tuple[str, float] | None = None,
) -> MarkerArray:
    """Every marker (see the module docstring); one without data is deleted."""
    shown: dict[str, Marker | None] = dict.fromkeys(MARKER_IDS)
    if len(trail.points) >= 2:
        path = shown["path"] = _marker("path", Marker.LINE_STRIP, frame, stamp)
        path.scale.x = 0.01
        _color(path, 0.2, 0.5, 1.0)
        path.points = [Point(x=x, y=y) for x, y, _ in trail.points]
    if position is not None and gradient is not None and all(map(math.isfinite, gradient)):
        gx, gy = gradient
        norm = math.hypot(gx, gy)
        arrow = shown["gradient"] = _marker("gradient", Marker.ARROW, frame, stamp)
        length = ARROW_MAX * math.tanh(norm)  # longer for a stronger estimate, bounded
        ux, uy = (gx / norm, gy / norm) if norm > 0 else (0.0, 0.0)
        x, y = position
        arrow.points = [Point(x=x, y=y), Point(x=x + length * ux, y=y + length * uy)]
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.015, 0.04, 0.05
        _color(arrow, 1.0, 0.4, 0.0)
    if position is not None and amplitude is not None and math.isfinite(amplitude):
        ring = shown["dither"] = _marker("dither", Marker.LINE_STRIP, frame, stamp)
        x, y = position
        r = max(0.0, amplitude)
        ring.points = [
            Point(x=x + r * math.cos(a), y=y + r * math.sin(a))
            for a in (2 * math.pi * k / RING_POINTS for k in range(RING_POINTS + 1))
        ]
        ring.scale.x = 0.008
        _color(ring, 0.1, 0.8, 0.3)
    if fence is not None:
        wall = shown["fence"] = _marker("fence", Marker.LINE_STRIP, frame, stamp)
        wall.points = [Point(x=float(x), y=float(y)) for x, y in [*fence, fence[0]]]
        wall.scale.x = 0.02
        _color(wall, 0.9, 0.1, 0.1)
    if position is not None and layer is not None:  # the keep distance, coloured by what it did
        keep = shown["safety"] = _marker("safety", Marker.LINE_STRIP, frame, stamp)
        x, y = position
        done, r = layer
        keep.points = [
            Point(x=x + r * math.cos(a), y=y + r * math.sin(a))
            for a in (2 * math.pi * k / RING_POINTS for k in range(RING_POINTS + 1))
        ]
        keep.scale.x = 0.01
        _color(keep, *LAYER_COLOURS.get(done, (1.0, 1.0, 1.0)))
    if position is not None:
        text = shown["state"] = _marker("state", Marker.TEXT_VIEW_FACING, frame, stamp)
        text.pose.position.x, text.pose.position.y, text.pose.position.z = (*position, 0.3)
        text.scale.z = 0.08
        text.text = state
        _color(text, 1.0, 1.0, 1.0)
    out = MarkerArray()
    out.markers = [m if m is not None else _deleted(k, frame, stamp) for k, m in shown.items()]
    return out


LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR}


def diagnostics(
    name: str, level: str, message: str, values: dict[str, Any], stamp: Any
) -> DiagnosticArray:
    """One status (``name``: the node's) with its numbers as key/value pairs."""
    status = DiagnosticStatus(
        level=LEVELS[level], name=name, message=message, hardware_id="sourceseek"
    )
    status.values = [KeyValue(key=k, value=_text(v)) for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [status]
    return msg


def _text(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else f"{value:.6g}"
    return str(value)
