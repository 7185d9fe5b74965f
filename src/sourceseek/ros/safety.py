"""What keeps the controller node's robot safe, apart from the timing of its steps: the wall-clock
watchdog, the workspace fence, the clamp to the robot's limits, and the safety stop's state.
No ROS 2 here; the node (:mod:`sourceseek.ros.seek_node`) publishes the zero Twist they ask for.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..world.robots import drive_command

WARN_EVERY = 5.0  # s between repeats of the same safety warning


class Watchdog:
    """No tick (the node's clock stood still) for ``timeout`` s of wall time trips it; the next
    tick lifts it. Checked every ``period`` s of wall time: a check that itself comes late (the
    process was starved, so the ticks were held up too) watches afresh instead of tripping.
    """

    def __init__(self, timeout: float, period: float) -> None:
        self.timeout = timeout
        self.period = period
        self.tick_wall: float | None = None  # armed by the first tick
        self.tripped = False
        self._last_check: float | None = None

    def ticked(self, wall: float) -> bool:
        """A tick at ``wall``; True if it lifts a trip (the clock moves again)."""
        self.tick_wall = wall
        lifted, self.tripped = self.tripped, False
        return lifted

    def check(self, wall: float, enabled: bool) -> float | None:
        """The idle wall time if the watchdog trips now (stop the robot), else None."""
        late = self._last_check is not None and wall - self._last_check > 3 * self.period
        self._last_check = wall
        if self.tick_wall is None:
            return None
        if late:
            self.tick_wall = max(self.tick_wall, wall)
            return None
        idle = wall - self.tick_wall
        if enabled and idle > self.timeout and not self.tripped:
            self.tripped = True
            return idle
        return None


def clamp(v: float, omega: float, limits: tuple[float, float, float, float]) -> tuple[float, float]:
    """The command within the robot's limits ``(wheel radius, separation, max |v|, max |omega|)``
    (wheel speeds that keep the turning radius: ``robots.drive_command`` without the driver's
    truncation); a non-finite command is a zero.
    """
    if not (math.isfinite(v) and math.isfinite(omega)):
        return 0.0, 0.0
    r, sep, vmax, wmax = limits
    if sep > 0.0:
        v2, w2 = drive_command(v, omega, r, sep, vmax, wmax, 0.0)[:2]
        return v2, w2
    return max(-vmax, min(vmax, v)), max(-wmax, min(wmax, omega))


def fenced(
    fence: Any,
    position: tuple[float, float] | None,
    heading: float | None,
    v: float,
    omega: float,
    dt: float,
) -> tuple[float, float, bool]:
    """The command the workspace fence lets through, and whether it changed it (all of it
    without a fence, a pose, or a finite command: the clamp replaces a non-finite one).
    """
    if fence is None or position is None or heading is None:
        return v, omega, False
    if not (math.isfinite(v) and math.isfinite(omega)):
        return v, omega, False
    x, y = position
    return fence.command(x, y, heading, v, omega, dt)


# the numbers of a stop's reason (0.51, 1e308, nan, -inf): "no valid measurement for 0.51 s"
# and "... 0.62 s" are one kind of stop, and so are a NaN and an inf reading
_NUMBER = re.compile(r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?|nan|inf)", re.IGNORECASE)


class SafetyStop:
    """Whether the robot is held stopped, and why; each kind of stop (its reason, numbers
    aside) is said once, then as a reminder every ``WARN_EVERY`` s, however often the data
    comes and goes (a sensor that sends NaN between good readings is said once, not per
    reading).
    """

    def __init__(self) -> None:
        self.reason: str | None = None
        self._said: dict[str, float] = {}  # kind -> node time it was last said

    def stop(self, reason: str, now: float) -> bool:
        """Hold the robot stopped for ``reason`` at node time ``now``; True if it is to be said."""
        kind = _NUMBER.sub("#", reason)
        say = now - self._said.get(kind, -math.inf) >= WARN_EVERY
        if say:
            self._said[kind] = now
        self.reason = reason
        return say

    def clear(self) -> bool:
        """Valid data again; True if the robot was held stopped."""
        was = self.reason is not None
        self.reason = None
        return was
