"""2-D lidars: the TurtleBot3's LDS-01 and LDS-02, cast against the world's obstacles.

A scan is what the real driver publishes as a ``sensor_msgs/LaserScan``: beam ``i`` at
``angle_min + i * angle_increment`` (rad, counter-clockwise, 0 = forward) in the frame
``base_scan``, mounted where the real unit is on each robot; ``range_min`` and ``range_max`` are
the message's fields, which a consumer uses to discard beams.

- **LDS-01** (``hls_lfcd_lds_driver``): 360 beams over ``0 .. 2 pi`` at 1 degree, 5 Hz,
  ``range_min`` 0.12 and ``range_max`` 3.5 m; a beam with no return reads 0.0.
- **LDS-02** (``ld08_driver``): ``range_min`` 0 and ``range_max`` 100 in the message although
  the unit sees 0.16-8 m; ``angle_increment`` follows the motor's speed (2300 points a second,
  about 460 a turn at 5 Hz) and ``angle_min`` is the first point's angle, so the beam count
  changes from scan to scan (the driver drops the last point of a turn); a beam no point fell
  in is NaN.

Noise: the datasheets' accuracy (LDS-01 +-15 mm to 0.5 m, then +-5 %; LDS-02 +-10 mm to 0.3 m,
then +-3 %) read as a two-sigma bound, so the standard deviation is half of it; ``noise_std``
sets one constant standard deviation instead (the Gazebo model's is 0.01 m). The draws are
``streams.coarse_normals`` (steps of 4e-5 of a standard deviation, far below the millimetre).
Ranges are reported in whole millimetres, as both units do. An obstacle lower than the lidar
(a low box below the Burger's 0.172 m mount) is not seen. A scan is taken at one instant (a
real unit turns for 0.2 s while the robot moves: that distortion is not modelled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    SC_X,
    SC_Y,
    SCAN_HEAD,
)
from ..kernels import SC_TH as SC_THETA
from ..layout import Layout
from .obstacles import POLY_HEAD, Obstacles
from .robots import check_setting
from .streams import coarse_normals, key_halves, key_of, normal, stream_key, uniform

NO_RETURN = {"zero": 0.0, "nan": math.nan, "inf": math.inf}

# The units' facts (ROBOTIS e-Manual appendices; their ROS 2 drivers' messages).
PRESETS: dict[str, dict[str, float | str | bool]] = {
    "lds-01": {
        "beams": 360,
        "rate": 5.0,
        "range_min": 0.12,
        "range_max": 3.5,
        "report_min": 0.12,
        "report_max": 3.5,
        "no_return": "zero",
        "near_limit": 0.5,
        "near_accuracy": 0.015,
        "far_accuracy": 0.05,
        "varying": False,
    },
    "lds-02": {
        "beams": 460,
        "rate": 5.0,
        "range_min": 0.16,
        "range_max": 8.0,
        "report_min": 0.0,
        "report_max": 100.0,
        "no_return": "nan",
        "near_limit": 0.3,
        "near_accuracy": 0.010,
        "far_accuracy": 0.03,
        "varying": True,
    },
}
# base_scan in base_link (the TurtleBot3 URDFs' scan_joint), m
MOUNTS: dict[str, tuple[float, float, float]] = {
    "burger": (-0.032, 0.0, 0.172),
    "waffle_pi": (-0.064, 0.0, 0.122),
}
RANGES: dict[str, tuple[float, float, str]] = {
    "rate": (0.5, 50.0, "Hz"),
    "beams": (3, 4096, "beams a turn"),
    "range_min": (0.0, 100.0, "m"),
    "range_max": (0.01, 100.0, "m"),
    "noise_std": (0.0, 1.0, "m"),
    "speed_jitter": (0.0, 0.1, "of the motor's speed, one standard deviation"),
    "mount": (-2.0, 2.0, "m, each of x, y, z from base_link"),
}
MAX_JITTER_SIGMAS = 4.0  # a speed draw is clipped here, so the longest scan is known

# The settings as the compiled loop reads them (``Lidar.kernel_config()``).
LIDAR = Layout()
L_ON = LIDAR.slot("on")
L_PERIOD = LIDAR.slot("period")
L_BEAMS = LIDAR.slot("beams")
L_MX = LIDAR.slot("mount_x")
L_MY = LIDAR.slot("mount_y")
L_MZ = LIDAR.slot("mount_z")
L_RMIN = LIDAR.slot("range_min")
L_RMAX = LIDAR.slot("range_max")
L_REPMIN = LIDAR.slot("report_min")
L_REPMAX = LIDAR.slot("report_max")
L_NORETURN = LIDAR.slot("no_return")
L_NEAR = LIDAR.slot("near_limit")
L_NEAR_STD = LIDAR.slot("near_std")
L_FAR_STD = LIDAR.slot("far_std")  # per metre of range
L_JITTER = LIDAR.slot("speed_jitter")
L_VARYING = LIDAR.slot("varying")
L_LOGEVERY = LIDAR.slot("log_every")
L_KEY = LIDAR.slots("key_hi", "key_lo")  # the run's stream of draws (world/streams.py)
NO_LIDAR = np.zeros(LIDAR.size)
WORK_HEAD = 3  # a scan buffer's work space starts with the key of the directions it holds
DRAWS_PER_SCAN = 2**20  # scan j's draws: the motor's speed, where its turn starts, its beams
LIDAR_STREAM = 0x11DA  # the lidar's stream of a run: its draws never touch the sensor's


@kernel
def ray_distance(
    obs: NDArray, base: int, z: float, ox: float, oy: float, c: float, s: float, reach: float
) -> float:
    """Distance along the ray from ``(ox, oy)`` in the direction ``(c, s)`` (a unit vector) to
    the first obstacle of ``obs[base:]`` taller than ``z``; inf when none is within ``reach``.
    """
    best = reach
    n_poly, n_circ = int(obs[base]), int(obs[base + 1])
    i = base + 2
    for _ in range(n_poly):
        n, h = int(obs[i]), obs[i + 1]
        v = i + POLY_HEAD
        wx, wy = obs[i + 2] - ox, obs[i + 3] - oy
        along, across, r = wx * c + wy * s, abs(wx * s - wy * c), obs[i + 4]
        if h > z and across <= r and along + r >= 0.0 and along - r < best:
            for k in range(n):
                j = (k + 1) % n
                ax, ay = obs[v + 2 * k] - ox, obs[v + 2 * k + 1] - oy
                ex, ey = obs[v + 2 * j] - ox - ax, obs[v + 2 * j + 1] - oy - ay
                den = c * ey - s * ex
                if den == 0.0:
                    continue  # parallel: the edges beside it are hit first
                t = (ax * ey - ay * ex) / den
                u = (ax * s - ay * c) / den
                if 0.0 <= u <= 1.0 and 0.0 <= t < best:
                    best = t
        i = v + 2 * n
    for _ in range(n_circ):
        cx, cy, r, h = obs[i] - ox, obs[i + 1] - oy, obs[i + 2], obs[i + 3]
        i += 4
        if h <= z:
            continue
        b = cx * c + cy * s
        disc = b * b - (cx * cx + cy * cy - r * r)
        if disc < 0.0:
            continue
        root = math.sqrt(disc)
        t = b - root if b - root >= 0.0 else b + root
        if 0.0 <= t < best:
            best = t
    return best if best < reach else math.inf


@kernel
def _beams_between(n, a0, inc, lo, width):
    """The beams (of ``n``, beam 0 at angle ``a0``, ``inc`` apart) inside the arc from angle
    ``lo`` counter-clockwise through ``width``: ``(first, last)`` of the part up to a full turn
    and of the part past it (which wraps to beam 0); empty when ``last < first``.
    """
    rel = (lo - a0) % (2.0 * math.pi)
    f1 = int(math.ceil((rel - 1e-12) / inc))
    l1 = min(n - 1, int(math.floor((rel + width + 1e-12) / inc)))
    l2 = min(n - 1, int(math.floor((rel + width - 2.0 * math.pi + 1e-12) / inc)))
    return f1, l1, 0, l2


@kernel
def _sweep_edge(scan, w, first, last, ax, ay, bx, by):
    """Lower the distances of beams ``first..last`` to where they meet the edge from ``a`` to
    ``b`` (in the lidar's frame).
    """
    ex, ey = bx - ax, by - ay
    across = ax * ey - ay * ex
    cos0, sin0 = SCAN_HEAD + w + WORK_HEAD, SCAN_HEAD + 2 * w + WORK_HEAD
    for b in range(first, last + 1):  # (branch-free, so that the compiler vectorises it)
        t = across / (scan[cos0 + b] * ey - scan[sin0 + b] * ex)  # a parallel beam: +-inf
        scan[SCAN_HEAD + b] = min(scan[SCAN_HEAD + b], t if t >= 0.0 else math.inf)


@kernel
def _sweep_circle(scan, w, first, last, cx, cy, r):
    """Lower the distances of beams ``first..last`` to where they meet the circle of radius
    ``r`` about ``(cx, cy)`` (in the lidar's frame, the lidar outside it).
    """
    reach = cx * cx + cy * cy - r * r
    cos0, sin0 = SCAN_HEAD + w + WORK_HEAD, SCAN_HEAD + 2 * w + WORK_HEAD
    for b in range(first, last + 1):
        along = cx * scan[cos0 + b] + cy * scan[sin0 + b]
        disc = along * along - reach
        if disc >= 0.0:
            t = along - math.sqrt(disc)
            if 0.0 <= t < scan[SCAN_HEAD + b]:
                scan[SCAN_HEAD + b] = t


@kernel
def cast_scan(
    cfg: NDArray,
    lo: int,
    ob: int,
    x: float,
    y: float,
    th: float,
    t: float,
    j: int,
    scan: NDArray,
) -> int:
    """Scan ``j`` of a run, from the robot at ``(x, y, th)`` at time ``t``, into ``scan`` (the
    layout ``kernels.SCAN``; past its ``w`` ranges, work space: the beams' directions in the
    lidar's frame, kept from scan to scan while the beams stay), with the lidar's settings at
    ``cfg[lo:]`` and the obstacles at ``cfg[ob:]``. Returns the beam count.

    The obstacles are turned into the lidar's frame, vertex by vertex; each edge facing the
    lidar is then swept over the beams its ends subtend (and each circle over its angular
    width), so a scan costs the beams plus the beams each obstacle covers, not beams times
    edges, and a few library calls per vertex, none per beam. The polygons are
    counter-clockwise (``obstacles._polygon``): an edge faces the lidar when the lidar is on
    its right.
    """
    w = (scan.shape[0] - SCAN_HEAD - WORK_HEAD) // 3
    ct, st = math.cos(th), math.sin(th)  # (world to the lidar's frame: turned by -th)
    mx, my, mz = cfg[lo + L_MX], cfg[lo + L_MY], cfg[lo + L_MZ]
    ox, oy = x + mx * ct - my * st, y + mx * st + my * ct
    inc = 2.0 * math.pi / cfg[lo + L_BEAMS]
    angle_min = 0.0
    n = int(cfg[lo + L_BEAMS])
    key = key_of(cfg[lo + L_KEY], cfg[lo + L_KEY + 1])
    first = j * DRAWS_PER_SCAN
    if cfg[lo + L_VARYING] > 0.0:  # the increment follows the motor's speed (ld08_driver)
        z = min(MAX_JITTER_SIGMAS, max(-MAX_JITTER_SIGMAS, normal(key, first)))
        inc *= 1.0 + cfg[lo + L_JITTER] * z
        angle_min = uniform(key, first + 1) * inc
        n = int(math.ceil((2.0 * math.pi - angle_min) / inc)) - 1  # points; the last dropped
    n = min(n, w)
    rmin, rmax = cfg[lo + L_RMIN], cfg[lo + L_RMAX]
    a0 = angle_min
    for b in range(n):
        scan[SCAN_HEAD + b] = math.inf
    work = SCAN_HEAD + w  # the directions' key (angle_min, increment, count), then cos, sin
    if scan[work] != angle_min or scan[work + 1] != inc or scan[work + 2] != n:
        c, s = math.cos(a0), math.sin(a0)
        ci, si = math.cos(inc), math.sin(inc)
        for b in range(n):  # each beam's the previous one's turned by the increment
            scan[work + WORK_HEAD + b] = c
            scan[work + WORK_HEAD + w + b] = s
            c, s = c * ci - s * si, s * ci + c * si
            if b % 64 == 63:  # renormalise: the rotation's rounding grows over 460 beams
                norm = math.sqrt(c * c + s * s)
                c, s = c / norm, s / norm
        scan[work], scan[work + 1], scan[work + 2] = angle_min, inc, n
    reach = rmax * 1.5 + 1.0  # farther than any return a noisy range can come from
    n_poly, n_circ = int(cfg[ob]), int(cfg[ob + 1])
    i = ob + 2
    for _ in range(n_poly):
        m, h = int(cfg[i]), cfg[i + 1]
        v = i + POLY_HEAD
        if h > mz and math.hypot(cfg[i + 2] - ox, cfg[i + 3] - oy) - cfg[i + 4] < reach:
            px, py = cfg[v] - ox, cfg[v + 1] - oy
            ax, ay = px * ct + py * st, py * ct - px * st
            a_angle = math.nan  # (a vertex's angle: found only for an edge that faces)
            for k in range(m):
                kn = (k + 1) % m
                px, py = cfg[v + 2 * kn] - ox, cfg[v + 2 * kn + 1] - oy
                bx, by = px * ct + py * st, py * ct - px * st
                b_angle = math.nan
                if ax * by - ay * bx < 0.0:  # the lidar on the edge's right: it faces
                    if a_angle != a_angle:
                        a_angle = math.atan2(ay, ax)
                    b_angle = math.atan2(by, bx)
                    f1, l1, f2, l2 = _beams_between(
                        n, a0, inc, b_angle, (a_angle - b_angle) % (2.0 * math.pi)
                    )
                    _sweep_edge(scan, w, f1, l1, ax, ay, bx, by)
                    _sweep_edge(scan, w, f2, l2, ax, ay, bx, by)
                ax, ay, a_angle = bx, by, b_angle
        i = v + 2 * m
    for _ in range(n_circ):
        px, py, r, h = cfg[i] - ox, cfg[i + 1] - oy, cfg[i + 2], cfg[i + 3]
        cx, cy = px * ct + py * st, py * ct - px * st
        i += 4
        d = math.hypot(cx, cy)
        if h > mz and d - r < reach:
            half = math.asin(min(1.0, r / d))
            f1, l1, f2, l2 = _beams_between(n, a0, inc, math.atan2(cy, cx) - half, 2.0 * half)
            _sweep_circle(scan, w, f1, l1, cx, cy, r)
            _sweep_circle(scan, w, f2, l2, cx, cy, r)
    near, near_std, far_std = cfg[lo + L_NEAR], cfg[lo + L_NEAR_STD], cfg[lo + L_FAR_STD]
    no_return = cfg[lo + L_NORETURN]
    z = (0.0, 0.0, 0.0, 0.0)
    drawn = -1  # beams 4k .. 4k + 3 share draw k (drawn: the last k)
    for b in range(n):
        d = scan[SCAN_HEAD + b]
        if rmin <= d <= rmax:
            std = near_std if d < near else far_std * d
            if std > 0.0:
                if drawn != b // 4:
                    drawn = b // 4
                    z = coarse_normals(key, first + 2 + drawn)
                d += std * z[b % 4]
            scan[SCAN_HEAD + b] = max(0.0, math.floor(d * 1000.0 + 0.5) / 1000.0)
        else:
            scan[SCAN_HEAD + b] = no_return
    scan[SC_T] = t
    scan[SC_X] = x
    scan[SC_Y] = y
    scan[SC_THETA] = th
    scan[SC_MX] = mx
    scan[SC_MY] = my
    scan[SC_ANGLE_MIN] = angle_min
    scan[SC_INC] = inc
    scan[SC_N] = n
    scan[SC_RMIN] = cfg[lo + L_REPMIN]
    scan[SC_RMAX] = cfg[lo + L_REPMAX]
    return n


def scan_buffer(beams: int) -> NDArray[np.float64]:
    """The work buffer :func:`cast_scan` fills for a lidar of at most ``beams`` beams."""
    return np.full(SCAN_HEAD + WORK_HEAD + 3 * beams, np.nan)


def _bounded(name: str, value: object) -> float:
    return check_setting("lidar", name, value, RANGES)  # type: ignore[arg-type]


class Lidar:
    """A 2-D lidar on the robot: a preset (``"lds-01"``, ``"lds-02"``) and any of its settings.

    Parameters
    ----------
    preset
        The unit whose ranges, beams, rate, accuracy and driver conventions it has.
    mount
        ``(x, y, z)`` of ``base_scan`` in ``base_link`` (m); default the Burger's.
    rate, beams, range_min, range_max
        Scans a second, beams a turn (the LDS-02's at its nominal speed), and the distances the
        unit sees (m; the message's ``range_min``/``range_max`` stay the driver's).
    noise_std
        One standard deviation for every range (m) in place of the datasheet's accuracy.
    no_return
        What a beam with no return reads: ``"zero"`` (LDS-01), ``"nan"`` (LDS-02) or ``"inf"``
        (as Gazebo's plugin reports it, which no real driver does).
    speed_jitter
        The LDS-02 motor's speed from scan to scan (relative standard deviation).
    log_every
        Keep every n-th scan in a run's result (``RunResult.scans``).
    """

    def __init__(
        self,
        preset: str = "lds-01",
        *,
        mount: tuple[float, float, float] | None = None,
        rate: float | None = None,
        beams: int | None = None,
        range_min: float | None = None,
        range_max: float | None = None,
        noise_std: float | None = None,
        no_return: str | None = None,
        speed_jitter: float = 0.01,
        log_every: int = 1,
    ) -> None:
        if preset not in PRESETS:
            raise ParameterError("lidar", "preset", preset, f"one of {', '.join(PRESETS)}")
        p = PRESETS[preset]
        self.preset = preset
        m = MOUNTS["burger"] if mount is None else mount
        if not isinstance(m, tuple | list) or len(m) != 3:
            raise ParameterError("lidar", "mount", mount, "[x, y, z] (m) from base_link")
        self.mount = tuple(_bounded("mount", a) for a in m)
        self.rate = _bounded("rate", p["rate"] if rate is None else rate)
        nb = p["beams"] if beams is None else beams
        if isinstance(nb, bool) or not isinstance(nb, int | np.integer):
            raise ParameterError("lidar", "beams", beams, "a whole number of beams in [3, 4096]")
        self.beams = int(_bounded("beams", nb))
        self.range_min = _bounded("range_min", p["range_min"] if range_min is None else range_min)
        self.range_max = _bounded("range_max", p["range_max"] if range_max is None else range_max)
        if self.range_min >= self.range_max:
            raise ParameterError(
                "lidar", "range_min", self.range_min, f"below range_max ({self.range_max:g} m)"
            )
        self.noise_std = None if noise_std is None else _bounded("noise_std", noise_std)
        mode = p["no_return"] if no_return is None else no_return
        if mode not in NO_RETURN:
            raise ParameterError("lidar", "no_return", no_return, "one of zero, nan, inf")
        self.no_return = str(mode)
        self.speed_jitter = _bounded("speed_jitter", speed_jitter)
        if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
            raise ParameterError("lidar", "log_every", log_every, "a whole number >= 1 (scans)")
        self.log_every = log_every
        self.varying = bool(p["varying"])
        # the message's range fields: the driver's, widened if the unit was told to see farther
        self.report_min = min(float(p["report_min"]), self.range_min)  # type: ignore[arg-type]
        self.report_max = max(float(p["report_max"]), self.range_max)  # type: ignore[arg-type]
        self._near = float(p["near_limit"])  # type: ignore[arg-type]
        self._near_std = float(p["near_accuracy"]) / 2  # type: ignore[arg-type]
        self._far_std = float(p["far_accuracy"]) / 2  # type: ignore[arg-type]

    def std(self, distance: float) -> float:
        """The standard deviation of a range at ``distance`` (m)."""
        if self.noise_std is not None:
            return self.noise_std
        return self._near_std if distance < self._near else self._far_std * distance

    @property
    def accuracy(self) -> float:
        """The range accuracy at short range (m): the datasheet's, or two ``noise_std``."""
        return 2.0 * (self.noise_std if self.noise_std is not None else self._near_std)

    @property
    def max_beams(self) -> int:
        """The most beams a scan can have (the LDS-02's at its fastest)."""
        if not self.varying:
            return self.beams
        fastest = 1.0 - self.speed_jitter * MAX_JITTER_SIGMAS
        return int(math.ceil(self.beams / fastest)) + 1

    def n_scans(self, duration: float) -> int:
        """Scans in a run of ``duration`` s (one at ``t = 0``)."""
        return int(math.floor(duration * self.rate + 1e-9)) + 1

    def kernel_config(self, seed: int = 0) -> NDArray[np.float64]:
        """The settings for the compiled loop (layout ``LIDAR``), drawing from run ``seed``'s
        lidar stream (its own: a lidar added to a world does not change the sensor's noise).
        """
        constant = self.noise_std is not None
        near_std = self.noise_std if self.noise_std is not None else self._near_std
        key_hi, key_lo = key_halves(stream_key(seed, LIDAR_STREAM))
        return LIDAR.pack(
            on=1.0,
            period=1.0 / self.rate,
            beams=self.beams,
            mount_x=self.mount[0],
            mount_y=self.mount[1],
            mount_z=self.mount[2],
            range_min=self.range_min,
            range_max=self.range_max,
            report_min=self.report_min,
            report_max=self.report_max,
            no_return=NO_RETURN[self.no_return],
            near_limit=math.inf if constant else self._near,
            near_std=near_std,
            far_std=0.0 if constant else self._far_std,
            speed_jitter=self.speed_jitter,
            varying=1.0 if self.varying else 0.0,
            log_every=self.log_every,
            key_hi=key_hi,
            key_lo=key_lo,
        )

    def scan_at(
        self,
        obstacles: Obstacles,
        pose: tuple[float, float, float],
        *,
        t: float = 0.0,
        index: int = 0,
        seed: int = 0,
    ) -> Scans:
        """Scan ``index`` of run ``seed``, taken from the robot at ``pose = (x, y, theta)``: the
        one a run's loop would give at that pose (one row of :class:`Scans`).
        """
        cfg = np.concatenate([self.kernel_config(seed), obstacles.kernel_config()])
        buf = scan_buffer(self.max_beams)
        cast_scan(cfg, 0, LIDAR.size, *map(float, pose), float(t), int(index), buf)
        return Scans.from_rows(buf[None, : SCAN_HEAD + self.max_beams])

    def __repr__(self) -> str:
        return f"Lidar({self.preset!r}, rate={self.rate:g}, beams={self.beams})"


@dataclass(frozen=True)
class Scans:
    """The scans of a run (every ``log_every``-th), as the driver would have published them.

    ``t`` (s), ``pose`` (the robot's ``x, y, theta`` when each was taken), each scan's
    ``angle_min``, ``increment`` and beam ``count``; ``ranges`` is ``(scans, most beams)``, NaN
    past each scan's count; ``range_min``/``range_max`` are the message's; ``mount`` is
    ``base_scan``'s ``(x, y)`` in ``base_link``.
    """

    t: NDArray[np.float64]
    pose: NDArray[np.float64]
    angle_min: NDArray[np.float64]
    increment: NDArray[np.float64]
    count: NDArray[np.int64]
    ranges: NDArray[np.float64]
    range_min: float
    range_max: float
    mount: tuple[float, float]

    @classmethod
    def from_rows(cls, rows: NDArray[np.float64]) -> Scans:
        """From scan buffers (the layout ``kernels.SCAN``) one per row; unused rows (their time
        NaN) are dropped.
        """
        rows = rows[np.isfinite(rows[:, SC_T])]
        count = rows[:, SC_N].astype(np.int64)
        ranges = rows[:, SCAN_HEAD:].copy()
        width = int(count.max()) if len(count) else 0
        ranges = ranges[:, :width]
        ranges[np.arange(width)[None, :] >= count[:, None]] = np.nan
        first = rows[0] if len(rows) else np.zeros(SCAN_HEAD)
        return cls(
            t=rows[:, SC_T].copy(),
            pose=rows[:, [SC_X, SC_Y, SC_THETA]].copy(),
            angle_min=rows[:, SC_ANGLE_MIN].copy(),
            increment=rows[:, SC_INC].copy(),
            count=count,
            ranges=ranges,
            range_min=float(first[SC_RMIN]),
            range_max=float(first[SC_RMAX]),
            mount=(float(first[SC_MX]), float(first[SC_MY])),
        )

    def __len__(self) -> int:
        return len(self.t)

    def angles(self, i: int) -> NDArray[np.float64]:
        """Scan ``i``'s beam angles in ``base_scan`` (rad)."""
        return self.angle_min[i] + np.arange(self.count[i]) * self.increment[i]

    def points(self, i: int) -> NDArray[np.float64]:
        """Scan ``i``'s returns as world points ``(m, 2)``: the beams a consumer keeps (finite and
        within ``[range_min, range_max]``, not zero), from where the lidar was.
        """
        r = self.ranges[i, : self.count[i]]
        keep = np.isfinite(r) & (r > 0) & (r >= self.range_min) & (r <= self.range_max)
        x, y, th = self.pose[i]
        ox = x + self.mount[0] * math.cos(th) - self.mount[1] * math.sin(th)
        oy = y + self.mount[0] * math.sin(th) + self.mount[1] * math.cos(th)
        a = th + self.angles(i)[keep]
        return np.column_stack([ox + r[keep] * np.cos(a), oy + r[keep] * np.sin(a)])
