"""The closed loop: field -> sensor -> controller -> robot, integrated at a fine plant step.

Two clocks:

``continuous``
    The paper's Simulink runs: the ESC law, the HPF and the adaptation evolve with the plant, in
    one RK4 integration of ``[x, y, theta, path, e, a]`` at the fine step; the controller's
    sampled parts (the GEKF, the stop rule) run every ``sample_time``.
``sampled``
    A robot: the whole controller runs every ``sample_time`` and its command is held (zero-order
    hold) while the plant is integrated at the fine step.

Measurement noise is drawn up front from ``numpy.random.default_rng(seed)``, one sensor sample
per controller sample in either clock: in the continuous clock the law and the HPF see that noisy
sample held until the next one, as the GEKF does. So the noise power does not depend on the plant
step. Same seed, same inputs: bit-identical arrays.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..designs.base import Controller
from ..errors import ParameterError
from ..kernels import SCAN_HEAD
from ..safety.barrier import SafetyLayer
from ..world.fence import Fence
from ..world.fields import Field
from ..world.lidar import Lidar, Scans
from ..world.obstacles import Obstacles
from ..world.robots import R_HEAD_STD, R_OFFSET, Unicycle
from ..world.sensors import MeasurementNoise, SensorModel
from .loop import LOGGED, N_BASE, NO_SCANS, WHEELED_SIGNALS, loop_config, loop_work
from .results import RunResult
from .runners import runner_for

Clock = Literal["continuous", "sampled"]
MAX_MEMORY = 2 * 2**30  # bytes a run may hold (its noise draws and its log)
MAX_STEPS = 2e10  # plant steps a run may take (minutes of compiled loop)
CLOCKS = ("continuous", "sampled")


def fine_substeps(sample_time: float, plant_step: float) -> int:
    """Plant steps per controller sample: the smallest count whose step is <= ``plant_step``."""
    return max(1, math.ceil(sample_time / plant_step - 1e-9))


def draw_noise(
    noise: MeasurementNoise, sensor: SensorModel, robot: Unicycle, n: int, seed: int
) -> NDArray[np.float64]:
    """Every random draw of a run, up front, one row per controller sample: column 0 the
    measurement noise (NaN = dropout; drawn first, so the stream of a run without position or
    heading noise does not depend on them), 1-2 the sensor position's unit draws, 3 the
    heading's.
    """
    rng = np.random.default_rng(seed)
    out = np.zeros((n, 4))
    out[:, 0] = noise.draw(rng, n)
    if sensor.position_noise > 0:
        out[:, 1:3] = rng.standard_normal((n, 2))
    if robot.kernel_config()[R_HEAD_STD] > 0:
        out[:, 3] = rng.standard_normal(n)
    return out


def simulate(
    controller: Controller,
    field: Field,
    robot: Unicycle,
    duration: float,
    *,
    clock: Clock = "continuous",
    plant_step: float = 1e-3,
    noise: MeasurementNoise | None = None,
    sensor: SensorModel | None = None,
    seed: int = 0,
    log_every: int = 1,
    metric_radius: float = 0.05,
    scenario: str = "",
    controller_signals: bool = True,
    fence: Fence | None = None,
    obstacles: Obstacles | None = None,
    lidar: Lidar | None = None,
    safety: SafetyLayer | None = None,
) -> RunResult:
    """Simulate one closed-loop run and return every signal.

    Parameters
    ----------
    controller
        Any registered design; its ``sample_time`` sets the sample clock.
    field, robot
        The world and the robot (start pose taken from ``robot``; a
        :class:`~sourceseek.world.robots.DifferentialDrive` adds its driver's limits, lag and
        odometry errors). A design for a holonomic robot (``controller.robot_kind``) runs on an
        ideal point robot at the same start.
    duration
        Run length (s).
    clock
        ``"continuous"`` (the paper's simulations) or ``"sampled"`` (a robot's zero-order hold).
    plant_step
        Largest plant integration step (s); the step used divides the sample time exactly.
    noise, sensor, seed
        Measurement noise, what the sensor does to the value (saturation, quantisation, delay,
        its own rate, position noise), and the seed of the generator of every random draw.
    log_every
        Keep every n-th controller sample (the final sample is always kept).
    controller_signals
        Log the design's internal signals too (a batch that keeps only metrics turns it off).
    fence
        A workspace fence the held commands must respect (sampled clock, wheeled robots).
    obstacles
        Walls and furniture the robot (a disc of ``robot.radius``) never moves into (sampled
        clock, wheeled robots); every run then counts its contacts and its least clearance.
    lidar
        A 2-D lidar on the robot (sampled clock, wheeled robots), cast against ``obstacles``
        at its rate; with ``controller_signals`` its scans are kept (``RunResult.scans``).
    safety
        The safety layer between the design and the driver (it reads ``lidar``'s scans).
    """
    if clock not in CLOCKS:
        raise ParameterError("simulate", "clock", clock, "one of 'continuous', 'sampled'")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError("simulate", "duration", duration, "a number > 0 (s)")
    if not (math.isfinite(plant_step) and 1e-6 <= plant_step <= 1e-2):
        raise ParameterError("simulate", "plant_step", plant_step, "a number in [1e-6, 0.01] s")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**63:
        raise ParameterError("simulate", "seed", seed, "an integer in [0, 2**63)")
    if int(log_every) < 1:
        raise ParameterError("simulate", "log_every", log_every, "an integer >= 1")
    dt = controller.sample_time
    n_samples = int(round(duration / dt))
    if n_samples < 1:
        raise ParameterError(
            "simulate",
            "duration",
            duration,
            f"at least one sample time ({dt:g} s): a run with no samples measures nothing",
        )
    n_sub = fine_substeps(dt, plant_step)
    continuous = clock == "continuous"
    noise = noise or MeasurementNoise()
    sensor = sensor or SensorModel()
    holonomic = controller.robot_kind == "holonomic"
    if continuous and not (robot.ideal and sensor.ideal):
        raise ParameterError(
            "simulate",
            "clock",
            clock,
            "'sampled' with a robot that has "
            "limits or a sensor that is not ideal (they act on held commands "
            "and samples)",
        )
    if fence is not None and (continuous or holonomic):
        raise ParameterError(
            "simulate",
            "fence",
            "a fence",
            "the sampled clock and a unicycle or differential-drive design (a fence acts on "
            "held commands)",
        )
    obstacles = obstacles if obstacles is not None else Obstacles()
    walls = len(obstacles) > 0
    if walls and (continuous or holonomic):
        raise ParameterError(
            "simulate",
            "obstacles",
            f"{len(obstacles)} obstacles",
            "the sampled clock and a unicycle or differential-drive design (the robot is "
            "stopped where it touches one, between samples)",
        )
    if walls and obstacles.clearance(*robot.start) < robot.radius:
        raise ParameterError(
            "simulate",
            "robot.start",
            tuple(robot.start),
            f"a start clear of every obstacle by the robot's radius {robot.radius:g} m (it is "
            f"{obstacles.clearance(*robot.start):.3g} m from the nearest)",
        )
    if lidar is not None and (continuous or holonomic):
        raise ParameterError(
            "simulate",
            "lidar",
            lidar,
            "the sampled clock and a unicycle or differential-drive design (a lidar is read "
            "between held commands)",
        )
    if safety is not None and lidar is None:
        raise ParameterError(
            "simulate", "safety", safety, "a lidar on the robot: the safety layer reads its scans"
        )
    if holonomic and not robot.ideal:
        raise ParameterError(
            "simulate",
            "robot",
            type(robot).__name__,
            f"an ideal robot for {controller.name}, a holonomic design",
        )
    k = controller.kernels
    n_rows = n_samples // int(log_every) + 2
    n_log = k.n_log if controller_signals else 0
    n_scans = lidar.n_scans(n_samples * dt) if lidar is not None else 0
    beams = lidar.max_beams if lidar is not None else 0
    kept = -(-n_scans // lidar.log_every) if lidar is not None and controller_signals else 0
    need = 8 * (4 * (n_samples + 1) + n_rows * (N_BASE + n_log))
    need += 8 * kept * (beams + 16)
    if need > MAX_MEMORY:
        raise ParameterError(
            "simulate",
            "duration",
            duration,
            f"a run needing at most {MAX_MEMORY / 2**30:.0f} GiB; this one "
            f"needs {need / 2**30:.1f} GiB for {n_samples} samples (shorten "
            "it, or keep every n-th sample with log_every)",
        )
    if n_samples * n_sub > MAX_STEPS:
        raise ParameterError(
            "simulate",
            "plant_step",
            plant_step,
            f"at most {MAX_STEPS:.0e} plant steps per run; this one needs "
            f"{n_samples * n_sub:.2e} (a larger plant_step or a shorter run)",
        )
    if sensor.delay > n_samples:
        raise ParameterError(
            "simulate", "sensor.delay", sensor.delay, f"at most the run's {n_samples} samples"
        )
    noise_arr = draw_noise(noise, sensor, robot, n_samples + 1, seed)
    out = np.empty((n_rows, N_BASE + n_log))
    start = np.array([robot.start[0], robot.start[1], robot.heading, 0.0])
    robot_cfg = robot.kernel_config()
    if holonomic:
        robot_cfg[R_OFFSET] = 0.0  # a point has no "ahead"
    safety_cfg = None if safety is None or lidar is None else safety.config_for(robot, lidar, dt)
    cfg = loop_config(
        0.0,
        n_samples,
        dt,
        n_sub,
        continuous,
        int(log_every),
        robot_cfg,
        sensor.kernel_config(dt),
        holonomic,
        controller_signals,
        None if fence is None else fence.kernel_config(),
        obstacles.kernel_config() if walls else None,
        None if lidar is None else lidar.kernel_config(seed),
        safety_cfg,
    )
    run = runner_for(type(controller))
    work = loop_work(k.n_state, k.n_log, sensor.delay, beams)
    scans = NO_SCANS if lidar is None else np.full((kept, SCAN_HEAD + beams), np.nan)
    r = run(controller.p, field.kernel_spec(), start, cfg, noise_arr, out, scans, *work)
    data: NDArray = out[:r]
    signals = {name: data[:, i] for i, name in enumerate(LOGGED)}
    if holonomic:  # the command is a velocity; "v" is then the speed, as the metrics expect
        signals["vx"], signals["vy"] = signals.pop("v"), signals.pop("omega")
        signals["v"] = np.hypot(signals["vx"], signals["vy"])
        for name in WHEELED_SIGNALS:
            signals.pop(name)
    for i, name in enumerate(controller.signal_names[:n_log]):
        signals.setdefault(name, data[:, N_BASE + i])
    return RunResult(
        controller=controller.name,
        params=controller.params.model_dump(),
        scenario=scenario,
        seed=seed,
        clock=clock,
        signals=signals,
        source=field.source_track(signals["t"]),
        metric_radius=metric_radius,
        scans=Scans.from_rows(scans) if lidar is not None and controller_signals else None,
    )
