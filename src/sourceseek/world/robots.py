"""Robots: how the robot moves.

The plant state is ``[x, y, theta, path_length]`` (m, m, rad, m); the inputs are the forward speed
``v`` (m/s) and the turn rate ``omega`` (rad/s). ``path_length`` integrates ``|v|`` so that the path
length metric is exact at the plant's fine step rather than estimated from logged samples.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import inline_kernel, kernel
from ..errors import ParameterError
from ..layout import Layout
from .obstacles import NO_OBSTACLES, TOUCH, blocked_move, clearance

N_PLANT = 4
X, Y, THETA, PATH = range(N_PLANT)
# A robot's settings as the compiled loop reads them (``kernel_config()``).
ROBOT = Layout()
R_OFFSET = ROBOT.slot("sensor_offset")
R_DIFF = ROBOT.slot("differential")
R_RADIUS = ROBOT.slot("wheel_radius")
R_SEP = ROBOT.slot("wheel_separation")
R_VMAX = ROBOT.slot("max_linear")
R_WMAX = ROBOT.slot("max_angular")
R_QUANT = ROBOT.slot("quantisation")
R_LAG = ROBOT.slot("actuator_lag")
R_HEAD_STD = ROBOT.slot("heading_noise")
R_DRIFT = ROBOT.slot("odometry_drift")
R_FOOT = ROBOT.slot("footprint_radius")


@inline_kernel
def unicycle_rhs(theta: float, v: float, omega: float) -> tuple[float, float, float, float]:
    """Unicycle kinematics ``(x', y', θ', path')`` = ``(v cos θ, v sin θ, ω, |v|)``."""
    return v * math.cos(theta), v * math.sin(theta), omega, abs(v)


SMALL_ANGLE = 0.1  # rad: below this the series of sin, cos and the arc factors are exact


@kernel
def small_angle(d: float) -> tuple[float, float, float, float]:
    """``(sin d, cos d, sin d / d, (1 - cos d) / d)`` for a turn ``d`` of one plant step.

    A step turns the robot by a few mrad, so truncated Taylor series give all four to the last
    bit (the first omitted term is below 3e-18 of the value for |d| <= 0.1) with no library
    call: a step then costs a few multiplications, not the four sines and cosines of an RK4
    step, which were most of a run's time.
    """
    if abs(d) <= SMALL_ANGLE:
        z = d * d
        f1 = 1.0 - z / 6.0 * (1.0 - z / 20.0 * (1.0 - z / 42.0 * (1.0 - z / 72.0)))
        f2 = 0.5 * d * (1.0 - z / 12.0 * (1.0 - z / 30.0 * (1.0 - z / 56.0 * (1.0 - z / 90.0))))
        return d * f1, 1.0 - d * f2, f1, f2
    sd, half = math.sin(d), math.sin(0.5 * d)
    return sd, math.cos(d), sd / d, 2.0 * half * half / d


@kernel
def rotate(c: float, s: float, d: float) -> tuple[float, float]:
    """``(cos(θ + d), sin(θ + d))`` from ``(cos θ, sin θ)`` for a small turn ``d``."""
    sd, cd, _, _ = small_angle(d)
    return c * cd - s * sd, s * cd + c * sd


@inline_kernel
def unicycle_arc(
    x: float,
    y: float,
    theta: float,
    c: float,
    s: float,
    path: float,
    v: float,
    omega: float,
    h: float,
) -> tuple[float, float, float, float, float, float]:
    """One step of length ``h`` with ``v, omega`` held, solved exactly: the robot drives an arc.

    ``(c, s)`` is ``(cos θ, sin θ)``, carried from step to step by rotation; returns the new
    ``(x, y, θ, c, s, path)``. Scalars in, scalars out, so the compiled loops keep the state in
    registers.
    """
    d = omega * h
    sd, cd, f1, f2 = small_angle(d)
    vh = v * h
    return (
        x + vh * (c * f1 - s * f2),
        y + vh * (s * f1 + c * f2),
        theta + d,
        c * cd - s * sd,
        s * cd + c * sd,
        path + abs(vh),
    )


@kernel
def drive_command(
    v: float,
    omega: float,
    radius: float,
    separation: float,
    v_max: float,
    omega_max: float,
    quant: float,
):
    """What a differential-drive robot's driver does to a ``(v, omega)`` command.

    1. Clip ``|v| <= v_max`` and ``|omega| <= omega_max`` (the robot's rated limits).
    2. If a wheel would exceed the wheel speed ``v_max / radius``, scale ``v`` and ``omega``
       together so that the faster wheel is at its limit (the turning radius is kept).
    3. Truncate towards zero to multiples of ``quant`` (the TurtleBot3 driver sends
       ``int(v * 100)``).

    Returns ``(v, omega, speed clipped, turn clipped, wheel limited, truncated)``, the flags as
    0.0/1.0 for counting.
    """
    lv = lw = lwh = tr = 0.0
    if abs(v) > v_max:
        v = math.copysign(v_max, v)
        lv = 1.0
    if abs(omega) > omega_max:
        omega = math.copysign(omega_max, omega)
        lw = 1.0
    half = 0.5 * omega * separation
    fastest = max(abs(v + half), abs(v - half)) / radius
    wheel_max = v_max / radius
    if fastest > wheel_max * (1.0 + 1e-12):
        k = wheel_max / fastest
        v *= k
        omega *= k
        lwh = 1.0
    if quant > 0.0:
        vq = math.trunc(v / quant + math.copysign(1e-9, v)) * quant
        wq = math.trunc(omega / quant + math.copysign(1e-9, omega)) * quant
        if vq != v or wq != omega:
            tr = 1.0
        v, omega = vq, wq
    return v, omega, lv, lw, lwh, tr


# once a sample: a plain call, compiled once, not into every design's loop
@kernel
def advance_held(
    x: float,
    y: float,
    th: float,
    path: float,
    v_act: float,
    w_act: float,
    v: float,
    w: float,
    h: float,
    n: int,
    lag: float,
    lagged: bool,
    obs: NDArray,
    base: int,
    radius: float,
    touching: bool,
    gap0: float,
):
    """One controller sample of a robot whose command ``(v, w)`` is held: ``n`` exact arc steps
    of ``h``. With ``lagged`` the wheels' actual body speeds ``(v_act, w_act)`` follow the
    command through an exact first-order lag (factor ``lag = exp(-h / tau)`` per step) and the
    pose sees each step's mean speed. Among the obstacles at ``obs[base:]`` the robot, a disc of
    ``radius``, never moves into one: a step that would is cut where it touches (it can still
    turn, and back away); a sample whose whole travel stays inside the clearance at its start
    skips the steps' checks, and its least clearance is that of its two ends (``gap0``: the
    start's, from the previous sample; NaN: not known). Returns ``(x, y, θ, path, v_act, w_act,
    touching, contacts begun, the step the first of them began in (-1: none), the least
    clearance, the end's clearance (NaN: not known))``; the compiled loop
    and the stepwise plant (``plant.py``) both advance the robot through this one function.
    """
    c, s = math.cos(th), math.sin(th)  # once per sample; each step rotates them
    walls = obs[base] + obs[base + 1] > 0.0
    begun, first, least = 0, -1, math.inf
    free = math.inf  # clearance at the start when the whole sample's travel fits inside it
    if walls:
        # broad phase: the speeds move monotonically from the wheels' to the command's, so
        # no step of this sample travels farther than the larger of them for the whole sample
        gap = gap0 if gap0 == gap0 else clearance(obs, base, x, y) - radius
        if gap > n * h * max(abs(v), abs(v_act)) + TOUCH:
            walls, free, touching = False, gap, False
    for j in range(n):
        if lagged:
            v0, w0 = v_act, w_act
            v_act = v + (v_act - v) * lag
            w_act = w + (w_act - w) * lag
            vs, ws = 0.5 * (v0 + v_act), 0.5 * (w0 + w_act)
        else:
            vs, ws = v, w
        xn, yn, th, c, s, pn = unicycle_arc(x, y, th, c, s, path, vs, ws, h)
        if walls:
            xb, yb, blocked, gap = blocked_move(obs, base, radius, x, y, xn, yn)
            least = min(least, gap)
            now = gap <= TOUCH or blocked
            if now and not touching:
                begun += 1
                if first < 0:
                    first = j
            touching = now
            if blocked:
                pn = path + math.hypot(xb - x, yb - y)
            xn, yn = xb, yb
        x, y, path = xn, yn, pn
    end = math.nan
    if free < math.inf:  # the least between the ends is within half the travel of theirs
        end = clearance(obs, base, x, y) - radius
        least = min(free, end)
    return x, y, th, path, v_act, w_act, touching, begun, first, least, end


@kernel
def unicycle_hold(state: NDArray, v: float, omega: float, h: float, n: int) -> None:
    """Advance ``state = [x, y, θ, path]`` in place: ``n`` steps of ``h``, command held."""
    x, y, th, path = state[X], state[Y], state[THETA], state[PATH]
    x, y, th, path = advance_held(
        x, y, th, path, 0.0, 0.0, v, omega, h, n, 0.0, False, NO_OBSTACLES, 0, 0.0, False, math.nan
    )[:4]
    state[X], state[Y], state[THETA], state[PATH] = x, y, th, path


class Unicycle:
    """An ideal unicycle: no speed limits, no quantisation, no noise.

    Parameters
    ----------
    start
        Initial position ``(x, y)`` (m).
    heading
        Initial heading ``theta0`` (rad), measured from the x axis.
    sensor_offset
        Where the sensor sits, in m ahead of the wheel axle's centre along the heading (0: on
        the centre). Steering-based seekers (Cochran & Krstić) need it ahead.
    rated_speed
        A top speed (m/s) for the straight-line bound and for designs that take the robot's
        limits; not enforced (None: no top speed).
    radius
        The footprint, a disc about the axle's centre (m) that obstacles stop (0: a point).
    """

    def __init__(
        self,
        start: tuple[float, float] = (0.0, 0.0),
        heading: float = 0.0,
        sensor_offset: float = 0.0,
        rated_speed: float | None = None,
        radius: float = 0.0,
    ) -> None:
        s = np.asarray(start, dtype=float)
        if s.shape != (2,):
            raise ParameterError("Unicycle", "start", start, "two numbers (m)")
        for c in s:
            check_setting("Unicycle", "start", c)
        if not (math.isfinite(heading) and abs(heading) <= 1e3):
            raise ParameterError("Unicycle", "heading", heading, "a finite angle within 1000 rad")
        check_setting("Unicycle", "sensor_offset", sensor_offset)
        if rated_speed is not None:
            check_setting("Unicycle", "rated_speed", rated_speed)
        self.radius = check_setting(type(self).__name__, "radius", radius)
        self.start = s
        self.heading = float(heading)
        self.sensor_offset = float(sensor_offset)
        self.rated_speed = None if rated_speed is None else float(rated_speed)
        self.state = np.zeros(N_PLANT)
        self.reset()

    def reset(self) -> None:
        """Back to the start pose, with zero path length."""
        self.state[:] = (self.start[0], self.start[1], self.heading, 0.0)

    @property
    def pose(self) -> tuple[float, float, float]:
        """Current ``(x, y, theta)``."""
        return float(self.state[X]), float(self.state[Y]), float(self.state[THETA])

    def step(self, v: float, omega: float, duration: float, max_step: float = 1e-3) -> None:
        """Hold ``(v, omega)`` for ``duration`` seconds, integrated in RK4 steps <= ``max_step``."""
        n = max(1, math.ceil(duration / max_step - 1e-9))
        unicycle_hold(self.state, float(v), float(omega), duration / n, n)

    @property
    def ideal(self) -> bool:
        """No limits, no lag, no noise: fit for the continuous clock."""
        return True

    def kernel_config(self) -> NDArray[np.float64]:
        """The settings of ``ROBOT``, packed for the compiled loop."""
        return ROBOT.pack(
            sensor_offset=self.sensor_offset,
            differential=0.0,
            wheel_radius=1.0,
            wheel_separation=1.0,
            max_linear=np.inf,
            max_angular=np.inf,
            quantisation=0.0,
            actuator_lag=0.0,
            heading_noise=0.0,
            odometry_drift=0.0,
            footprint_radius=self.radius,
        )

    @property
    def top_speed(self) -> float | None:
        """The robot's top speed (m/s), if it has one: the straight-line bound's speed."""
        return self.rated_speed


# Every robot setting's physically meaningful range (inclusive, SI units), declared once: the
# scenario's [robot], the ROS node's robot section and its live parameters all check with it.
RANGES: dict[str, tuple[float, float, str]] = {
    "start": (-1e4, 1e4, "m, each coordinate"),
    "sensor_offset": (-2.0, 2.0, "m"),
    "wheel_radius": (0.005, 1.0, "m"),
    "wheel_separation": (0.02, 5.0, "m"),
    "max_linear": (0.001, 10.0, "m/s"),
    "max_angular": (0.01, 100.0, "rad/s"),
    "rated_speed": (0.001, 10.0, "m/s"),
    "quantisation": (0.0, 1.0, "m/s and rad/s"),
    "actuator_lag": (0.0, 10.0, "s"),
    "heading_noise": (0.0, 1.0, "rad"),
    "odometry_drift": (-1.0, 1.0, "rad/s"),
    "radius": (0.0, 2.0, "m"),
}


Ranges = dict[str, tuple[float, float, str]]


def allowed(name: str, ranges: Ranges | None = None) -> str:
    """The range of setting ``name`` (of ``ranges``: the robot's by default) as an error
    message says it.
    """
    low, high, unit = (RANGES if ranges is None else ranges)[name]
    return f"a finite number from {low:g} to {high:g} ({unit})"


def check_setting(owner: str, name: str, value: float, ranges: Ranges | None = None) -> float:
    """``value`` as a float when it lies in setting ``name``'s range (of ``ranges``: the robot's
    by default; the lidar's use the same rule); else a :class:`ParameterError` naming the setting
    and its range.
    """
    low, high, _ = (RANGES if ranges is None else ranges)[name]
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(owner, name, value, allowed(name, ranges)) from None
    if isinstance(value, bool) or not (math.isfinite(v) and low <= v <= high):
        raise ParameterError(owner, name, value, allowed(name, ranges))
    return v


def _circle_about_axle(side: float, behind: float) -> float:
    """The radius of the circle about ``base_link`` that holds a square collision box of
    ``side`` (m) centred ``behind`` m behind it: the distance to its farthest corners.
    """
    return math.hypot(behind + side / 2, side / 2)


# TurtleBot3 facts (ROBOTIS e-manual, turtlebot3_node parameters, the URDF collision boxes:
# Burger 0.140 m square 0.032 m behind base_link, Waffle Pi 0.266 m square 0.064 m behind).
PRESETS: dict[str, dict[str, float]] = {
    "burger": {
        "wheel_radius": 0.033,
        "wheel_separation": 0.160,
        "max_linear": 0.22,
        "max_angular": 2.84,
        "radius": _circle_about_axle(0.140, 0.032),
    },
    "waffle_pi": {
        "wheel_radius": 0.033,
        "wheel_separation": 0.287,
        "max_linear": 0.26,
        "max_angular": 1.82,
        "radius": _circle_about_axle(0.266, 0.064),
    },
}


class DifferentialDrive(Unicycle):
    """A differential-drive robot: unicycle kinematics behind a driver with limits.

    Parameters
    ----------
    start, heading, sensor_offset
        As :class:`Unicycle`.
    preset
        ``"burger"`` or ``"waffle_pi"`` (TurtleBot3) to fill in the geometry and limits; any of
        them can still be given explicitly.
    wheel_radius, wheel_separation
        m.
    max_linear, max_angular
        Rated limits of ``|v|`` (m/s) and ``|omega|`` (rad/s); each wheel is limited to
        ``max_linear / wheel_radius`` rad/s.
    quantisation
        The driver truncates ``v`` and ``omega`` towards zero to multiples of this (0.01 on a
        TurtleBot3); 0 for none.
    actuator_lag
        Time constant (s) of a first-order lag of the actual speeds behind the command (0: none).
    heading_noise, odometry_drift
        The heading the controller is given is the true one plus white noise of this standard
        deviation (rad) and a drift growing at this rate (rad/s).
    radius
        The footprint's radius about the axle's centre (m); default: the circle that holds the
        preset's collision box (Burger 0.124 m, Waffle Pi 0.238 m), else 0.
    """

    wheel_radius: float
    wheel_separation: float
    max_linear: float
    max_angular: float
    quantisation: float
    actuator_lag: float
    heading_noise: float
    odometry_drift: float

    def __init__(
        self,
        start: tuple[float, float] = (0.0, 0.0),
        heading: float = 0.0,
        sensor_offset: float = 0.0,
        preset: str | None = "burger",
        wheel_radius: float | None = None,
        wheel_separation: float | None = None,
        max_linear: float | None = None,
        max_angular: float | None = None,
        quantisation: float = 0.01,
        actuator_lag: float = 0.0,
        heading_noise: float = 0.0,
        odometry_drift: float = 0.0,
        radius: float | None = None,
    ) -> None:
        if preset is not None and preset not in PRESETS:
            raise ParameterError(
                "DifferentialDrive", "preset", preset, f"one of {', '.join(PRESETS)} or None"
            )
        base = PRESETS.get(preset or "", {})
        footprint = base.get("radius", 0.0) if radius is None else radius
        super().__init__(start, heading, sensor_offset, radius=footprint)
        given = {
            "wheel_radius": wheel_radius,
            "wheel_separation": wheel_separation,
            "max_linear": max_linear,
            "max_angular": max_angular,
        }
        for name, value in given.items():
            value = base.get(name) if value is None else value
            if value is None:
                raise ParameterError(
                    "DifferentialDrive", name, value, f"{allowed(name)}, or a preset"
                )
            setattr(self, name, check_setting("DifferentialDrive", name, value))
        for name, value in (
            ("quantisation", quantisation),
            ("actuator_lag", actuator_lag),
            ("heading_noise", heading_noise),
            ("odometry_drift", odometry_drift),
        ):
            setattr(self, name, check_setting("DifferentialDrive", name, value))
        self.preset = preset

    @property
    def ideal(self) -> bool:
        return False

    @property
    def top_speed(self) -> float:
        return self.max_linear

    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """Right and left wheel speeds (rad/s) for a body command."""
        half = 0.5 * omega * self.wheel_separation
        return (v + half) / self.wheel_radius, (v - half) / self.wheel_radius

    def body_speeds(self, right: float, left: float) -> tuple[float, float]:
        """``(v, omega)`` from right and left wheel speeds (rad/s)."""
        r = self.wheel_radius
        return 0.5 * r * (right + left), r * (right - left) / self.wheel_separation

    def drive(self, v: float, omega: float) -> tuple[float, float]:
        """The command the wheels actually get (see :func:`drive_command`)."""
        out = drive_command(
            float(v),
            float(omega),
            self.wheel_radius,
            self.wheel_separation,
            self.max_linear,
            self.max_angular,
            self.quantisation,
        )
        return out[0], out[1]

    def kernel_config(self) -> NDArray[np.float64]:
        return ROBOT.pack(
            sensor_offset=self.sensor_offset,
            differential=1.0,
            wheel_radius=self.wheel_radius,
            wheel_separation=self.wheel_separation,
            max_linear=self.max_linear,
            max_angular=self.max_angular,
            quantisation=self.quantisation,
            actuator_lag=self.actuator_lag,
            heading_noise=self.heading_noise,
            odometry_drift=self.odometry_drift,
            footprint_radius=self.radius,
        )
