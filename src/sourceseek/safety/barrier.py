"""The safety layer: a discrete-time barrier-function filter on the lidar's latest scan.

Whatever a design asks, the command that reaches the driver keeps the robot's footprint (a disc
of radius ``R`` about the axle's centre) ``clearance`` beyond every return of the scan. It sees
only what the robot sees: the scan in the layout ``kernels.SCAN`` (from the compiled loop, or
filled from ``/scan`` by the ROS node) and the robot's pose from odometry. It changes the
command as little as possible: the least change of the squared wheel speeds,
``(v - v0)^2 + (b (omega - omega0))^2`` with ``b`` half the wheel separation, subject to one
half-plane in ``(v, omega)`` per nearby return, solved exactly (:mod:`sourceseek.safety.qp`).

**The barriers.** For each return ``o`` (in the world frame, from the pose the scan was taken
at), with ``k`` the keep distance ``R + clearance + margin + E`` (the lidar's accuracy and
half the gap between beams at that range; ``E`` below):

- on the axle's centre ``p`` (the guarantee): ``h = |p - o| - k``;
- on a point ``q`` a ``lookahead`` ahead of it (the steering: its velocity
  ``[[cos, -l sin], [sin, l cos]] [v, omega]`` involves the turn rate, so a blocked robot is
  turned along the obstacle rather than only slowed): ``h_q = |q - o| - k``. When these rows
  would stop a robot whose centre may still move (a turn in a corner), the centre's rows
  alone decide.

**Held commands, sampled in time.** The command is held for a sample ``T``; the condition is
the discrete-time barrier's ``h(k+1) >= (1 - gamma) h(k)`` (``gamma``: ``rate``), made linear
and sound. The distance to a point is convex, so ``|p + d - o| >= |p - o| + n . d`` with ``n``
the unit vector from ``o`` to ``p``: the first-order prediction of a straight step never
overestimates the distance. So each return gives the half-plane ``T (n . e) v >= -gamma
max(h, 0)``. The held arc departs from the straight step by at most ``E = T^2/2 |v| |omega|``
(3 mm on a Burger at full speed and full turn), and that loss cannot add up over samples: a
step that curved towards a return leaves the robot heading towards it, and the next sample's
half-plane forbids going on. ``E`` at the robot's limits is added to the keep distance. A
return already inside the keep distance asks only that the robot not close on it
(``max(h, 0)``), so ``u = 0`` meets every constraint and the program is always feasible: the
robot can stop, turn in place (the centre does not move, so turning is never restricted) and
back away.

**What the robot really has.**

- *The scan's age.* The returns are placed from the pose the scan was taken at and the
  obstacles stand still, so the age only matters for what the scan did not see: a point hidden
  behind a return, or within the lidar's minimum range. A hidden point lies behind a return
  on the ray from where the lidar was, so it is at least as far as that return from any point
  within ``d`` of the lidar, ``d`` the travel since the scan plus the mount's offset, as long as
  ``d`` is below the keep distance (10 Hz commands and 5 Hz scans: ``d <= 0.08 m`` for a
  Burger, against a keep distance of 0.19 m); and an obstacle at the keep distance must lie
  beyond the unit's minimum range (the settings refuse a clearance for which it would not). A
  scan older than ``scan_timeout`` stops the robot.
- *The driver.* The command is first limited as the driver would (speed, turn, and wheel
  speeds scaled together), so a command nothing is near passes as the driver would take it;
  the limits are then half-planes of the program, so the driver's scaling never acts on the
  answer; its truncation towards zero and any scaling only shrink ``|v|`` and
  ``|omega|``, which keeps every constraint on the centre (their right sides are <= 0).
- *Actuator lag* (``tau``). The wheels' speeds follow the command through a first-order lag,
  so the robot moves on ``alpha v_act + (1 - alpha) v`` over the sample and still carries
  speed after it; the centre's barrier becomes ``h - tau |v_act|`` (the distance a lagging
  robot coasts once told to stop) and its prediction uses that mean speed, which keeps
  ``u = 0`` feasible. (The heading's own lag within one sample is not in the margin.)
- *Noise.* ``margin`` (default the lidar's short-range accuracy) is added to the keep
  distance; neighbouring beams see the same surface, so one long reading does not open a gap.

The statuses: ``FREE`` (the command passed), ``CHANGED`` (slowed or turned), ``STOPPED`` (the
design asked to move and no motion is safe: boxed in), ``BLIND`` (no scan, or one older than
``scan_timeout``: a zero command until scans return).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import kernel
from ..errors import ParameterError
from ..kernels import (
    SC_ANGLE_MIN,
    SC_INC,
    SC_MX,
    SC_MY,
    SC_N,
    SC_RMAX,
    SC_RMIN,
    SC_T,
    SC_TH,
    SC_X,
    SC_Y,
    SCAN_HEAD,
)
from ..layout import Layout
from ..world.lidar import Lidar
from ..world.robots import R_DIFF, R_LAG, R_SEP, R_VMAX, R_WMAX, Unicycle, drive_command
from .qp import QP_OK, nearest_in_polygon

FREE, CHANGED, STOPPED, BLIND = 0, 1, 2, 3
STATUS = ("free", "changed", "stopped", "blind")

# The layer's settings as the kernels read them (``SafetyLayer.kernel_config()``).
SAFETY = Layout()
G_ON = SAFETY.slot("on")
G_KEEP = SAFETY.slot("keep")  # R + clearance + margin (m)
G_LOOK = SAFETY.slot("lookahead")
G_RATE = SAFETY.slot("rate")
G_DT = SAFETY.slot("sample_time")
G_VMAX = SAFETY.slot("max_linear")
G_WMAX = SAFETY.slot("max_angular")
G_HALF = SAFETY.slot("half_separation")  # 0: no wheel limits
G_WEIGHT = SAFETY.slot("turn_weight")  # b: the cost's length for the turn rate
G_LAG = SAFETY.slot("actuator_lag")
G_TIMEOUT = SAFETY.slot("scan_timeout")
NO_SAFETY = np.zeros(SAFETY.size)

# The layer's work array: the latest scan's returns in the world frame, then the program.
GUARD = Layout()
W_STAMP = GUARD.slot("stamp")  # of the scan the points are from
W_N = GUARD.slot("points")
W_HEAD = GUARD.size
ROWS_PER_POINT = 3  # the centre's two (one with no lag), the point ahead's one
LIMIT_ROWS = 8
STILL_V, STILL_W = 1e-3, 1e-2  # a command below both moves the robot by under a millimetre


def guard_buffer(beams: int) -> NDArray[np.float64]:
    """The layer's work array for scans of at most ``beams`` beams."""
    rows = ROWS_PER_POINT * beams + LIMIT_ROWS
    buf = np.zeros(W_HEAD + 3 * beams + 4 * rows)
    buf[W_STAMP] = math.nan
    return buf


@kernel
def _place_returns(scan, guard):
    """The scan's returns in the world frame into ``guard`` (x, y, and each one's extra margin:
    half the gap to the next beam); beams with no return (zero, NaN, inf, outside the message's
    range fields) are left out. Returns the count.
    """
    n = int(scan[SC_N])
    w = (guard.shape[0] - W_HEAD) // (3 + 4 * ROWS_PER_POINT)
    n = min(n, w)
    x, y, th = scan[SC_X], scan[SC_Y], scan[SC_TH]
    ct, st = math.cos(th), math.sin(th)
    ox = x + scan[SC_MX] * ct - scan[SC_MY] * st
    oy = y + scan[SC_MX] * st + scan[SC_MY] * ct
    a0, inc = scan[SC_ANGLE_MIN] + th, scan[SC_INC]
    rmin, rmax = scan[SC_RMIN], scan[SC_RMAX]
    half_gap = 0.5 * abs(inc)
    c, s = math.cos(a0), math.sin(a0)
    ci, si = math.cos(inc), math.sin(inc)
    k = 0
    for b in range(n):
        r = scan[SCAN_HEAD + b]
        if r == r and r > 0.0 and r >= rmin and r <= rmax and r < 1e3:
            guard[W_HEAD + k] = ox + r * c
            guard[W_HEAD + w + k] = oy + r * s
            guard[W_HEAD + 2 * w + k] = r * half_gap
            k += 1
        c, s = c * ci - s * si, s * ci + c * si
        if b % 64 == 63:
            norm = math.sqrt(c * c + s * s)
            c, s = c / norm, s / norm
    guard[W_N] = k
    guard[W_STAMP] = scan[SC_T]
    return k


@kernel
def _row(guard, base, w_rows, m, a1, a2, c):
    """Append the half-plane ``a1 v + a2 z >= c`` (``z = b omega``) as row ``m``."""
    guard[base + m] = a1
    guard[base + w_rows + m] = a2
    guard[base + 2 * w_rows + m] = c
    guard[base + 3 * w_rows + m] = math.sqrt(a1 * a1 + a2 * a2)
    return m + 1


@kernel
def safe_command(cfg, o, scan, guard, t, x, y, th, v_act, w_act, v, w):
    """``(v, omega, status, gap, bearing)``: the command the layer lets through (settings at
    ``cfg[o:]``, the latest scan in ``scan``, the robot at ``(x, y, th)`` moving at ``(v_act,
    w_act)``, the design's command ``(v, w)``), and the nearest return: how far the footprint
    is from keeping clear of it (m, < 0 inside the keep distance; inf: none) and its bearing
    from the heading (rad; NaN: none). A disabled layer passes every command.
    """
    if cfg[o + G_ON] == 0.0:
        return v, w, FREE, math.inf, math.nan
    stamp = scan[SC_T]
    # (a scan exactly scan_timeout old is still in time: stamps are rounded to the nanosecond)
    if not (stamp == stamp) or t - stamp > cfg[o + G_TIMEOUT] + 1e-6 or stamp - t > 1e-6:
        return 0.0, 0.0, BLIND, math.inf, math.nan
    if not (v == v and w == w and abs(v) < 1e6 and abs(w) < 1e6):
        v, w = 0.0, 0.0
    keep, look, gamma, dt = cfg[o + G_KEEP], cfg[o + G_LOOK], cfg[o + G_RATE], cfg[o + G_DT]
    vmax, wmax, half, b = cfg[o + G_VMAX], cfg[o + G_WMAX], cfg[o + G_HALF], cfg[o + G_WEIGHT]
    tau = cfg[o + G_LAG]
    if guard[W_STAMP] != stamp:
        _place_returns(scan, guard)
    n = int(guard[W_N])
    w_pts = (guard.shape[0] - W_HEAD) // (3 + 4 * ROWS_PER_POINT)
    w_rows = ROWS_PER_POINT * w_pts + LIMIT_ROWS
    base = W_HEAD + 3 * w_pts
    m = 0
    m = _row(guard, base, w_rows, m, -1.0, 0.0, -vmax)  # the box, in (v, z = b omega)
    m = _row(guard, base, w_rows, m, 1.0, 0.0, -vmax)
    m = _row(guard, base, w_rows, m, 0.0, -1.0, -b * wmax)
    m = _row(guard, base, w_rows, m, 0.0, 1.0, -b * wmax)
    if half > 0.0:  # each wheel's speed v +- half omega within the top speed
        k = half / b
        m = _row(guard, base, w_rows, m, -1.0, -k, -vmax)
        m = _row(guard, base, w_rows, m, 1.0, k, -vmax)
        m = _row(guard, base, w_rows, m, -1.0, k, -vmax)
        m = _row(guard, base, w_rows, m, 1.0, -k, -vmax)
    c, s = math.cos(th), math.sin(th)
    qx, qy = x + look * c, y + look * s
    if tau > 0.0:
        beta = math.exp(-dt / tau)
        alpha = tau / dt * (1.0 - beta)
    else:
        beta, alpha = 0.0, 0.0
    coast = tau * abs(v_act)
    reach = dt * (vmax + look * wmax) + 3.0 * coast  # no row binds beyond it
    gap, near_x, near_y = math.inf, 0.0, 0.0
    # the centre's rows first: the fallback keeps only them
    for i in range(n):
        px, py = guard[W_HEAD + i], guard[W_HEAD + w_pts + i]
        dx, dy = x - px, y - py
        d = math.sqrt(dx * dx + dy * dy)
        h = d - keep - guard[W_HEAD + 2 * w_pts + i]
        if h < gap:
            gap, near_x, near_y = h, -dx, -dy
        if gamma * max(h - coast, 0.0) > reach or d == 0.0:
            continue
        ne = (dx * c + dy * s) / d
        rhs = -gamma * max(h - coast, 0.0)
        if tau > 0.0:  # h - tau |v_act|, over the sample's mean speed
            for sgn in (-1.0, 1.0):
                a1 = dt * ne * (1.0 - alpha) - tau * sgn * (1.0 - beta)
                c0 = rhs - dt * ne * alpha * v_act + tau * sgn * beta * v_act - coast
                m = _row(guard, base, w_rows, m, a1, 0.0, c0)
        else:
            m = _row(guard, base, w_rows, m, dt * ne, 0.0, rhs)
    m_centre = m
    if look > 0.0:
        for i in range(n):
            px, py = guard[W_HEAD + i], guard[W_HEAD + w_pts + i]
            dx, dy = qx - px, qy - py
            d = math.sqrt(dx * dx + dy * dy)
            h = d - keep - guard[W_HEAD + 2 * w_pts + i]
            if gamma * max(h, 0.0) > reach or d == 0.0:
                continue
            a1 = dt * (dx * c + dy * s) / d
            a2 = dt * look * (dx * -s + dy * c) / d / b
            m = _row(guard, base, w_rows, m, a1, a2, -gamma * max(h, 0.0))
    ax = guard[base : base + w_rows]
    ay = guard[base + w_rows : base + 2 * w_rows]
    cc = guard[base + 2 * w_rows : base + 3 * w_rows]
    nn = guard[base + 3 * w_rows : base + 4 * w_rows]
    # what the driver would make of the command anyway (its limits keep the turning radius):
    # where nothing is near, that passes unchanged
    vr, wr = drive_command(v, w, 1.0, 2.0 * half, vmax, wmax, 0.0)[:2]
    z = b * wr
    u1, u2, status, _ = nearest_in_polygon(ax, ay, cc, nn, m, vr, z)
    moving = abs(v) > STILL_V or abs(w) > STILL_W
    if status == QP_OK and abs(u1) <= STILL_V and abs(u2 / b) <= STILL_W and moving:
        # the point ahead wedged it: the centre alone (the guarantee) may still let it turn
        u1, u2, status, _ = nearest_in_polygon(ax, ay, cc, nn, m_centre, vr, z)
    bearing = math.nan
    if gap < math.inf:
        bearing = math.atan2(near_y * c - near_x * s, near_x * c + near_y * s)
    if status != QP_OK:
        return 0.0, 0.0, STOPPED, gap, bearing
    u1 = max(-vmax, min(vmax, u1))
    wq = max(-wmax, min(wmax, u2 / b))
    if abs(u1) <= STILL_V and abs(wq) <= STILL_W and moving:
        return 0.0, 0.0, STOPPED, gap, bearing
    if abs(u1 - vr) <= 1e-12 and abs(wq - wr) <= 1e-12:
        return v, w, FREE, gap, bearing
    return u1, wq, CHANGED, gap, bearing


RANGES: dict[str, tuple[float, float, str]] = {
    "clearance": (0.0, 1.0, "m beyond the footprint"),
    "lookahead": (0.0, 1.0, "m ahead of the axle"),
    "rate": (0.01, 1.0, "of the barrier's value a sample may close (the discrete gamma)"),
    "margin": (0.0, 0.2, "m added for the lidar's accuracy"),
    "scan_timeout": (0.01, 10.0, "s"),
}
DEFAULT_CLEARANCE = 0.05  # m: "a few cm beyond the footprint"
DEFAULT_LOOKAHEAD = 0.03  # m: on the clutter suite robust reaches most often with 0-3 cm
BLIND_SPARE = 0.01  # m beyond the lidar's minimum range, for an automatic clearance


def _setting(name: str, value: object) -> float:
    lo, hi, unit = RANGES[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError("safety", name, value, f"a number in [{lo:g}, {hi:g}] ({unit})")
    f = float(value)
    if not (math.isfinite(f) and lo <= f <= hi):
        raise ParameterError("safety", name, value, f"a number in [{lo:g}, {hi:g}] ({unit})")
    return f


class SafetyLayer:
    """The safety layer's settings (``[safety]`` in a scenario, ``safety.*`` on the ROS node).

    Parameters
    ----------
    clearance
        What the footprint keeps beyond every return (m). None: 0.05 m, or more where the
        lidar could not see an obstacle that close (its minimum range).
    lookahead
        How far ahead of the axle the steering barrier's point is (m). The point's keep
        distance is the footprint's, so a longer one holds the robot's front farther off (and
        makes it turn sooner); 3 cm steers without that cost.
    rate
        The discrete barrier's ``gamma``: the share of the remaining distance one sample may
        close (1: all of it).
    margin
        Added to the keep distance for the lidar's range noise (m). None: the unit's accuracy
        at short range (the datasheet's, which the simulator reads as two standard deviations).
    scan_timeout
        A scan older than this (s) stops the robot until scans return (Nav2's
        ``source_timeout``).
    """

    def __init__(
        self,
        clearance: float | None = None,
        lookahead: float = DEFAULT_LOOKAHEAD,
        rate: float = 0.5,
        margin: float | None = None,
        scan_timeout: float = 0.2,
    ) -> None:
        self.clearance = None if clearance is None else _setting("clearance", clearance)
        self.lookahead = _setting("lookahead", lookahead)
        self.rate = _setting("rate", rate)
        self.margin = None if margin is None else _setting("margin", margin)
        self.scan_timeout = _setting("scan_timeout", scan_timeout)

    @staticmethod
    def least_clearance(radius: float, mount: tuple[float, ...], range_min: float) -> float:
        """The least clearance at which an obstacle the footprint keeps clear of is still
        beyond the lidar's minimum range, seen from ``base_scan`` at ``mount``.
        """
        offset = math.hypot(mount[0], mount[1])
        return max(0.0, range_min + offset - radius)

    def resolved(
        self, radius: float, mount: tuple[float, ...], range_min: float, accuracy: float
    ) -> tuple[float, float, float]:
        """``(clearance, lookahead, margin)`` with the defaults filled in for this robot and
        lidar; a clearance the lidar cannot hold is an error naming the least one.
        """
        least = self.least_clearance(radius, mount, range_min)
        if self.clearance is None:
            clearance = max(DEFAULT_CLEARANCE, least + BLIND_SPARE)
        else:
            clearance = self.clearance
            if clearance < least:
                raise ParameterError(
                    "safety",
                    "clearance",
                    clearance,
                    f"at least {least:.3f} m with this robot and lidar: an obstacle that close "
                    f"to the {radius:.3f} m footprint would be within the lidar's "
                    f"{range_min:g} m minimum range, where it sees nothing",
                )
        lookahead = self.lookahead
        margin = accuracy if self.margin is None else self.margin
        return clearance, lookahead, margin

    def kernel_config(
        self,
        *,
        radius: float,
        mount: tuple[float, ...],
        range_min: float,
        accuracy: float,
        scan_period: float,
        sample_time: float,
        max_linear: float,
        max_angular: float,
        half_separation: float,
        actuator_lag: float = 0.0,
    ) -> NDArray[np.float64]:
        """The settings for :func:`safe_command` (layout ``SAFETY``) for this robot and lidar.
        A scan period longer than ``scan_timeout`` would stop the robot between every two scans:
        an error naming both.
        """
        if scan_period > self.scan_timeout + 1e-9:
            raise ParameterError(
                "safety",
                "scan_timeout",
                self.scan_timeout,
                f"at least the lidar's period ({scan_period:g} s), or every sample between "
                "two scans would stop the robot",
            )
        if not (math.isfinite(max_linear) and math.isfinite(max_angular)):
            raise ParameterError(
                "safety", "robot", (max_linear, max_angular), "a robot with a top speed and turn"
            )
        clearance, lookahead, margin = self.resolved(radius, mount, range_min, accuracy)
        weight = half_separation if half_separation > 0.0 else max(radius, 0.05)
        arc = 0.5 * sample_time**2 * max_linear * max_angular  # a held arc's departure
        return SAFETY.pack(
            on=1.0,
            keep=radius + clearance + margin + arc,
            lookahead=lookahead,
            rate=self.rate,
            sample_time=sample_time,
            max_linear=max_linear,
            max_angular=max_angular,
            half_separation=half_separation,
            turn_weight=weight,
            actuator_lag=actuator_lag,
            scan_timeout=self.scan_timeout,
        )

    def config_for(self, robot: Unicycle, lidar: Lidar, sample_time: float) -> NDArray[np.float64]:
        """:meth:`kernel_config` for this robot (its footprint, limits, lag) and lidar."""
        r = robot.kernel_config()
        return self.kernel_config(
            radius=robot.radius,
            mount=lidar.mount,
            range_min=lidar.range_min,
            accuracy=lidar.accuracy,
            scan_period=1.0 / lidar.rate,
            sample_time=sample_time,
            max_linear=float(r[R_VMAX]),
            max_angular=float(r[R_WMAX]),
            half_separation=0.5 * float(r[R_SEP]) if r[R_DIFF] > 0 else 0.0,
            actuator_lag=float(r[R_LAG]),
        )

    def __repr__(self) -> str:
        return (
            f"SafetyLayer(clearance={self.clearance}, lookahead={self.lookahead}, "
            f"rate={self.rate:g}, margin={self.margin}, scan_timeout={self.scan_timeout:g})"
        )


MAX_BEAMS = 8192  # a scan with more beams than this is not a 2-D lidar's
MAX_INCREMENT = math.radians(3.0)  # beams farther apart than this miss a table leg at 1 m


class SafetyFilter:
    """The layer for one robot, stepped from Python (the ROS node; checks against other
    simulators): give it each scan (:meth:`take_scan`), then filter each command
    (:meth:`command`). ``config`` is :meth:`SafetyLayer.kernel_config`'s.
    """

    def __init__(self, config: NDArray[np.float64], beams: int = 512) -> None:
        self.config = np.ascontiguousarray(config, dtype=float)
        if self.config.shape != (SAFETY.size,):
            raise ParameterError("SafetyFilter", "config", config, "SafetyLayer.kernel_config()")
        self._allocate(beams)
        self.status = BLIND
        self.nearest = (math.inf, math.nan)  # the nearest return: (gap, bearing), as reported

    def _allocate(self, beams: int) -> None:
        self.scan = np.full(SCAN_HEAD + beams, math.nan)
        self.guard = guard_buffer(beams)
        self.beams = beams

    def take_scan(
        self,
        *,
        stamp: float,
        pose: tuple[float, float, float],
        mount: tuple[float, float],
        angle_min: float,
        increment: float,
        ranges: NDArray[np.float64] | list[float],
        range_min: float,
        range_max: float,
    ) -> str | None:
        """Take a scan (as a ``LaserScan`` gives it: beam ``i`` at ``angle_min + i *
        increment`` in the lidar's frame, at ``mount`` in ``base_link``) taken when the robot
        was at ``pose``. Zeros, NaN, inf and ranges outside ``[range_min, range_max]`` are no
        return. Returns None, or why the scan was refused (the layer then keeps the last one,
        which ages until the robot stops).
        """
        r = np.asarray(ranges, dtype=float).ravel()
        head = (stamp, *pose, *mount, angle_min, increment, range_min, range_max)
        if not all(math.isfinite(float(v)) for v in head):
            return "a non-finite stamp, pose, mount, angle or range field"
        if not 0.0 < abs(increment) <= MAX_INCREMENT:
            return (
                f"its beams are {abs(increment):.3g} rad apart (at most {MAX_INCREMENT:.3g}: "
                "sparser beams miss a table leg)"
            )
        if r.size < 2 or r.size > MAX_BEAMS or r.size * abs(increment) > 2 * math.pi + 1e-6:
            return f"{r.size} beams {abs(increment):.3g} rad apart is not one turn of a lidar"
        if not np.any(np.isfinite(r) & (r > 0) & (r >= range_min) & (r <= range_max)):
            return "no beam has a return (a blind or covered lidar looks the same as open floor)"
        if r.size > self.beams:
            self._allocate(r.size)
        s = self.scan
        s[SC_T], (s[SC_X], s[SC_Y], s[SC_TH]) = stamp, pose
        s[SC_MX], s[SC_MY] = mount
        s[SC_ANGLE_MIN], s[SC_INC], s[SC_N] = angle_min, increment, r.size
        s[SC_RMIN], s[SC_RMAX] = range_min, range_max
        s[SCAN_HEAD : SCAN_HEAD + r.size] = r
        self.guard[W_STAMP] = math.nan  # the returns are placed again
        return None

    def command(
        self,
        t: float,
        pose: tuple[float, float, float],
        v: float,
        omega: float,
        moving: tuple[float, float] = (0.0, 0.0),
    ) -> tuple[float, float, int]:
        """``(v, omega, status)`` the layer lets through at time ``t`` from ``pose``, the robot
        moving at ``moving = (v, omega)`` (odometry's; it matters with actuator lag).
        """
        vals = (t, *pose, *moving)
        if not all(math.isfinite(float(a)) for a in vals):
            self.status = BLIND
            return 0.0, 0.0, BLIND
        v2, w2, status, gap, bearing = safe_command(
            self.config,
            0,
            self.scan,
            self.guard,
            float(t),
            *map(float, pose),
            float(moving[0]),
            float(moving[1]),
            float(v),
            float(omega),
        )
        self.status = int(status)
        self.nearest = (float(gap), float(bearing))
        return float(v2), float(w2), int(status)
