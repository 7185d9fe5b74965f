"""The simulated world one controller sample at a time: what the ROS 2 simulated robot node runs.

:func:`sourceseek.sim.simulation.simulate` runs a whole closed loop inside one compiled
function. A robot behind ROS 2 topics needs the same world stepped from outside: read the sensor,
wait for a command, hold it for one sample. :class:`SteppedPlant` is that world for the sampled
clock, built from the kernels the compiled loop uses (``sensors.sense``, ``robots.drive_command``,
``robots.advance_held``) and the same up-front noise draws (``sim.draw_noise``), so a run through
it with ``Controller.step`` is the run ``simulate`` gives, bit for bit (a test holds this).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..kernels import SCAN_HEAD
from ..world.fields import Field
from ..world.lidar import LIDAR, Lidar, Scans, cast_scan, scan_buffer
from ..world.obstacles import Obstacles
from ..world.robots import (
    PATH,
    R_DRIFT,
    R_FOOT,
    R_HEAD_STD,
    R_LAG,
    R_OFFSET,
    R_QUANT,
    R_RADIUS,
    THETA,
    DifferentialDrive,
    Unicycle,
    X,
    Y,
    advance_held,
    drive_command,
)
from ..world.sensors import (
    S_DELAY,
    MeasurementNoise,
    SensorModel,
    respond,
    sense,
    sensor_value,
    sensor_work,
)
from .simulation import draw_noise, fine_substeps


@dataclass(frozen=True)
class Reading:
    """What the robot's instruments give at one sample.

    ``value`` is the sensor's reading (NaN: none this sample, dropped or still in the delay);
    ``pose`` the true ``(x, y, theta)``; ``heading`` the heading odometry reports (true heading
    plus the robot's heading noise and drift); ``scan`` the lidar's scan when one is taken at
    this sample (else None).
    """

    k: int
    t: float
    value: float
    pose: tuple[float, float, float]
    heading: float
    scan: Scans | None = None


class SteppedPlant:
    """Field, sensor and robot of a sampled-clock run, advanced one controller sample at a time.

    Parameters
    ----------
    field, robot, noise, sensor, seed
        As :func:`sourceseek.sim.simulation.simulate`.
    sample_time
        The controller's sample time (s): one :meth:`read` and one :meth:`apply` per sample.
    duration
        Run length (s): the noise of ``duration / sample_time + 1`` samples is drawn up front, as
        ``simulate`` draws it.
    plant_step
        Largest plant integration step (s).
    obstacles
        Walls and furniture the robot never moves into (its contacts are counted as
        ``simulate`` counts them).
    lidar
        A lidar on the robot: its scans, cast at the samples ``simulate`` casts them at, with
        the same draws.
    """

    def __init__(
        self,
        field: Field,
        robot: Unicycle,
        sample_time: float,
        duration: float,
        *,
        plant_step: float = 1e-3,
        noise: MeasurementNoise | None = None,
        sensor: SensorModel | None = None,
        seed: int = 0,
        obstacles: Obstacles | None = None,
        lidar: Lidar | None = None,
    ) -> None:
        if not (math.isfinite(sample_time) and sample_time > 0):
            raise ParameterError("SteppedPlant", "sample_time", sample_time, "a number > 0 (s)")
        if not (math.isfinite(duration) and duration > 0):
            raise ParameterError("SteppedPlant", "duration", duration, "a number > 0 (s)")
        self.field, self.robot = field, robot
        self.sensor = sensor or SensorModel()
        self.dt = float(sample_time)
        self.n_samples = int(round(duration / self.dt))
        self.n_sub = fine_substeps(self.dt, plant_step)
        self._spec = field.kernel_spec()
        self._cfg = robot.kernel_config()
        self.obstacles = obstacles or Obstacles()
        self._walls = self.obstacles.kernel_config()
        self.lidar = lidar
        if lidar is not None:
            self._lidar_cfg = np.concatenate([lidar.kernel_config(seed), self._walls])
            self._scan = scan_buffer(lidar.max_beams)
        self._sensor_cfg = self.sensor.kernel_config(self.dt)
        self._noise = draw_noise(
            noise or MeasurementNoise(), self.sensor, robot, self.n_samples + 1, seed
        )
        tau = self._cfg[R_LAG]
        self._lag = math.exp(-self.dt / self.n_sub / tau) if tau > 0 else 0.0
        self.reset()

    def reset(self) -> None:
        """Back to the robot's start pose at ``t = 0``, sensor delay line empty."""
        self.k = 0
        self.state = np.array([self.robot.start[0], self.robot.start[1], self.robot.heading, 0.0])
        self.wheels = (0.0, 0.0)  # actual body speeds behind the actuator lag
        self.applied = (0.0, 0.0)  # the command the driver let through, last sample
        self._ring = sensor_work(int(self._sensor_cfg[S_DELAY]))
        self._n_read = 0
        self._n_scans = 0
        self.touching = False
        self._gap = math.nan  # the clearance where the last sample ended, when it was found
        self.contacts = 0  # begun so far
        self.first_contact_t = math.nan
        self.min_clearance = math.inf

    @property
    def t(self) -> float:
        return self.k * self.dt

    @property
    def done(self) -> bool:
        """The drawn noise is used up: the run's duration is over."""
        return self.k >= self.n_samples

    @property
    def pose(self) -> tuple[float, float, float]:
        return float(self.state[X]), float(self.state[Y]), float(self.state[THETA])

    @property
    def path_length(self) -> float:
        return float(self.state[PATH])

    def read(self) -> Reading:
        """The instruments at the current sample (call once per sample, before :meth:`apply`)."""
        k, t, nz = self.k, self.t, self._noise[self.k]
        x, y, th = self.pose
        quant, lo, hi, _, period, pos_std, rise, decay = self._sensor_cfg
        value = math.nan
        lagging = rise > 0.0 or decay > 0.0
        if lagging or k % int(period) == 0:  # (the loop's order: the response every sample)
            u = sensor_value(self._spec, x, y, th, t, self._cfg[R_OFFSET], pos_std, nz[1], nz[2])
            if lagging:
                u = respond(self._ring, u, self.dt, rise, decay)
        if k % int(period) == 0:
            value = float(sense(u, nz[0], quant, lo, hi, self._ring, self._n_read))
            self._n_read += 1
        heading = th + self._cfg[R_HEAD_STD] * nz[3] + self._cfg[R_DRIFT] * t
        return Reading(k, t, value, (x, y, th), float(heading), self._take_scan(t, x, y, th))

    def _take_scan(self, t: float, x: float, y: float, th: float) -> Scans | None:
        """The scan due at this sample, as the compiled loop takes it (``loop.closed_loop``)."""
        if self.lidar is None:
            return None
        period = 1.0 / self.lidar.rate  # (the loop's expressions, so the same samples)
        if t < self._n_scans * period - 1e-9:
            return None
        n = cast_scan(self._lidar_cfg, 0, LIDAR.size, x, y, th, t, self._n_scans, self._scan)
        self._n_scans = int(math.floor(t / period + 1e-9)) + 1
        return Scans.from_rows(self._scan[None, : SCAN_HEAD + n])

    def moved_to(self, x: float, y: float, theta: float, path_length: float) -> None:
        """The robot was moved by another simulator over this sample (IR-SIM, in
        ``studies.irsim_world``): take its pose and go on to the next sample, so the next
        :meth:`read` is taken there, with this world's sensor and draws.
        """
        self.state[:] = (x, y, theta, path_length)
        self.k += 1

    def apply(self, v: float, omega: float) -> None:
        """Hold the command ``(v, omega)`` for one sample (through the robot's driver limits,
        quantisation and lag) and advance to the next sample. A non-finite command is a zero.
        """
        v = float(v) if math.isfinite(v) else 0.0
        omega = float(omega) if math.isfinite(omega) else 0.0
        if isinstance(self.robot, DifferentialDrive):
            r, sep, vmax, wmax, quant = self._cfg[R_RADIUS : R_QUANT + 1]
            v, omega = drive_command(v, omega, r, sep, vmax, wmax, quant)[:2]
        self.applied = (v, omega)
        x, y, th, path = self.state
        h = self.dt / self.n_sub
        x, y, th, path, va, wa, self.touching, begun, first, gap, self._gap = advance_held(
            x,
            y,
            th,
            path,
            self.wheels[0],
            self.wheels[1],
            v,
            omega,
            h,
            self.n_sub,
            self._lag,
            self._cfg[R_LAG] > 0.0,
            self._walls,
            0,
            self._cfg[R_FOOT],
            self.touching,
            self._gap,
        )
        if begun and not self.contacts:
            self.first_contact_t = self.t + (first + 1) * h
        self.contacts += begun
        self.min_clearance = min(self.min_clearance, gap)
        self.state[:] = (x, y, th, path)
        self.wheels = (va, wa)
        self.k += 1
