"""A workspace fence: a polygon (or box) the robot must not leave, whatever the design asks.

A command that would take the robot outside within one sample is replaced: with ``action =
"turn"`` by a turn towards the inside (in place, or driving inwards once the robot faces the
inside), with ``action = "stop"`` by a zero. The same kernel acts in the compiled simulator
(sampled clock) and in the ROS controller node, on the pose the robot reports, and every
replaced command is counted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from .._jit import inline_kernel, kernel
from ..errors import ParameterError
from ..layout import Layout

FENCE_MAX = 16  # vertices
ACTIONS = ("turn", "stop")
# The fence's block in a kernel config (``Fence.kernel_config()``).
FENCE = Layout()
F_ON = FENCE.slot("on")
F_ACTION = FENCE.slot("action")  # an index into ACTIONS
F_TURN = FENCE.slot("turn_rate")
F_N = FENCE.slot("vertices")
F_CX, F_CY = FENCE.slot("centroid_x"), FENCE.slot("centroid_y")
F_XY = FENCE.block("xy", 2 * FENCE_MAX)  # x0, y0, x1, y1, ...
FENCE_CONFIG = FENCE.size
FACING = math.pi / 4  # within this of the inside, a robot outside (or reversing out) drives in


@inline_kernel
def inside(cfg, o, x, y):
    """Whether ``(x, y)`` lies inside the polygon of the block at ``cfg[o:]`` (even-odd rule)."""
    n = int(cfg[o + F_N])
    c = False
    j = n - 1
    for i in range(n):
        xi, yi = cfg[o + F_XY + 2 * i], cfg[o + F_XY + 2 * i + 1]
        xj, yj = cfg[o + F_XY + 2 * j], cfg[o + F_XY + 2 * j + 1]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            c = not c
        j = i
    return c


# once a sample: a plain call, compiled once, not into every design's loop
@kernel
def fence_command(cfg, o, x, y, th, v, w, dt):
    """``(v, w, replaced)``: the command, or its replacement if it would leave the fence within
    ``dt`` (the block at ``cfg[o:]``; a disabled block passes every command).
    """
    if cfg[o + F_ON] == 0.0:
        return v, w, 0.0
    c, s = math.cos(th), math.sin(th)
    if inside(cfg, o, x + v * c * dt, y + v * s * dt):
        return v, w, 0.0
    if cfg[o + F_ACTION] != 0.0:  # stop
        return 0.0, 0.0, 1.0
    err = math.atan2(cfg[o + F_CY] - y, cfg[o + F_CX] - x) - th
    err = math.atan2(math.sin(err), math.cos(err))
    rate = cfg[o + F_TURN]
    w_in = max(-rate, min(rate, 2.0 * err))
    v_in = abs(v) if abs(err) < FACING else 0.0
    return v_in, w_in, 1.0


@kernel
def _fence_command(cfg, x, y, th, v, w, dt):
    return fence_command(cfg, 0, x, y, th, v, w, dt)


class Fence:
    """A polygon of 3 to 16 vertices ``[(x, y), ...]`` (m), or ``box = (xmin, ymin, xmax,
    ymax)``; ``action`` ``"turn"`` (back inside at up to ``turn_rate`` rad/s) or ``"stop"``.
    """

    def __init__(
        self,
        polygon: Sequence[Sequence[float]] | None = None,
        *,
        box: Sequence[float] | None = None,
        action: Literal["turn", "stop"] = "turn",
        turn_rate: float = 1.0,
    ) -> None:
        if (polygon is None) == (box is None):
            raise ParameterError("Fence", "polygon", polygon, "either a polygon or a box")
        if box is not None:
            b = np.asarray(box, dtype=float)
            if (
                b.shape != (4,)
                or not np.all(np.isfinite(b))
                or np.any(np.abs(b) > 1e4)
                or not (b[0] < b[2] and b[1] < b[3])
            ):
                raise ParameterError(
                    "Fence",
                    "box",
                    box,
                    "[xmin, ymin, xmax, ymax] within 1e4 m, with xmin < xmax, ymin < ymax",
                )
            polygon = [(b[0], b[1]), (b[2], b[1]), (b[2], b[3]), (b[0], b[3])]
        p = np.asarray(polygon, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or not 3 <= p.shape[0] <= FENCE_MAX:
            raise ParameterError(
                "Fence", "polygon", polygon, f"3 to {FENCE_MAX} vertices [[x, y], ...]"
            )
        if not np.all(np.isfinite(p)):
            raise ParameterError("Fence", "polygon", polygon, "finite vertices")
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if abs(area) < 1e-6:
            raise ParameterError("Fence", "polygon", polygon, "a polygon with an area (m^2)")
        if np.any(np.abs(p) > 1e4):
            raise ParameterError("Fence", "polygon", polygon, "vertices within 1e4 m")
        outline = shapely.Polygon(p)
        if not outline.is_valid:  # a pentagram, a crossed quadrilateral: no inside to keep to
            why = shapely.is_valid_reason(outline)
            raise ParameterError(
                "Fence", "polygon", polygon, f"a simple polygon, its edges crossing nowhere ({why})"
            )
        if action not in ACTIONS:
            raise ParameterError("Fence", "action", action, "one of 'turn', 'stop'")
        if not (math.isfinite(turn_rate) and turn_rate > 0):
            raise ParameterError("Fence", "turn_rate", turn_rate, "a number > 0 (rad/s)")
        self.polygon = p
        self.action = action
        self.turn_rate = float(turn_rate)
        self._cfg = self.kernel_config()  # built once: the node asks every sample

    def kernel_config(self) -> NDArray[np.float64]:
        """The fence's block for the compiled kernels (``F_*`` offsets)."""
        n = self.polygon.shape[0]
        xy = np.zeros(2 * FENCE_MAX)
        xy[: 2 * n] = self.polygon.ravel()
        cx, cy = self.polygon.mean(axis=0)
        return FENCE.pack(
            on=1.0,
            action=float(ACTIONS.index(self.action)),
            turn_rate=self.turn_rate,
            vertices=n,
            centroid_x=cx,
            centroid_y=cy,
            xy=xy.tolist(),
        )

    def contains(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` is inside the fence."""
        return bool(inside(self._cfg, 0, float(x), float(y)))

    def command(
        self, x: float, y: float, heading: float, v: float, omega: float, dt: float
    ) -> tuple[float, float, bool]:
        """The command the fence lets through from pose ``(x, y, heading)`` over ``dt``, and
        whether it replaced the one asked for.
        """
        v2, w2, hit = _fence_command(
            self._cfg, float(x), float(y), float(heading), float(v), float(omega), dt
        )
        return float(v2), float(w2), hit > 0.0


NO_FENCE = np.zeros(FENCE_CONFIG)  # a disabled block: every command passes
